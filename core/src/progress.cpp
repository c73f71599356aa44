#include "grainlab/core/progress.h"

#include <atomic>
#include <cstdio>
#include <fmt/format.h>
#include <unistd.h>

namespace grainlab {

namespace {
std::atomic<int> gVerbosity{static_cast<int>(Verbosity::Normal)};
}

Verbosity verbosity() { return static_cast<Verbosity>(gVerbosity.load()); }
void setVerbosity(Verbosity v) { gVerbosity = static_cast<int>(v); }

void logInfo(const std::string& line, Verbosity level) {
  if (static_cast<int>(verbosity()) >= static_cast<int>(level)) std::fprintf(stderr, "%s\n", line.c_str());
}

Progress::Progress(std::string what, std::uint64_t total, std::string unit)
    : mWhat(std::move(what)), mUnit(std::move(unit)), mTotal(total),
      mEnabled(verbosity() != Verbosity::Quiet && ::isatty(STDERR_FILENO) == 1),
      mStart(std::chrono::steady_clock::now()), mLastDraw(mStart) {}

Progress::~Progress() { finish(); }

std::string Progress::line(std::uint64_t done, double elapsed) const {
  double frac = mTotal ? static_cast<double>(done) / static_cast<double>(mTotal) : 1.0;
  double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string eta = "--:--";
  if (rate > 0 && done <= mTotal) {
    auto left = static_cast<long>((static_cast<double>(mTotal - done)) / rate + 0.5);
    eta = fmt::format("{}:{:02d}", left / 60, static_cast<int>(left % 60));
  }
  std::string out = mShowRate ? fmt::format("{}  {:5.1f}%  {:.3g} {}/s  ETA {}", mWhat, 100.0 * frac, rate, mUnit, eta)
                              : fmt::format("{}  {:5.1f}%  ETA {}", mWhat, 100.0 * frac, eta);
  if (!mNote.empty()) out += "  " + mNote;
  return out;
}

void Progress::update(std::uint64_t done, const std::string& note) {
  mNote = note;
  update(done);
}

void Progress::update(std::uint64_t done) {
  if (!mEnabled || mFinished) return;
  auto now = std::chrono::steady_clock::now();
  if (now - mLastDraw < std::chrono::milliseconds(200) && done < mTotal) return;
  mLastDraw = now;
  double el = std::chrono::duration<double>(now - mStart).count();
  std::fprintf(stderr, "\r%s\033[K", line(done, el).c_str());
  std::fflush(stderr);
}

void Progress::finish() {
  if (!mEnabled || mFinished) return;
  mFinished = true;
  double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
  std::fprintf(stderr, "\r%s\033[K\n", line(mTotal, el).c_str());
}

}  // namespace grainlab
