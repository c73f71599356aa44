/// @file progress.h
/// @brief Progress display for long work: percentage, rate and ETA on stderr when it is a terminal.
/// Quiet when stderr is not a terminal (CI, pipes) or when disabled; never affects results.
#pragma once
#include <chrono>
#include <cstdint>
#include <string>

namespace grainlab {

enum class Verbosity { Quiet = 0, Normal = 1, Verbose = 2 };
/// Process-wide verbosity (set by the CLI from --quiet / --verbose).
Verbosity verbosity();
void setVerbosity(Verbosity v);
/// Prints a line to stderr when verbosity >= level.
void logInfo(const std::string& line, Verbosity level = Verbosity::Normal);

class Progress {
 public:
  /// `total` units of work named `what` ("DEM steps"); `unit` is shown in the rate ("steps/s").
  Progress(std::string what, std::uint64_t total, std::string unit = "it");
  ~Progress();
  /// Sets the amount of work done; redraws at most ~5 times a second.
  void update(std::uint64_t done);
  /// Same, with a note appended to the line ("123 simulations, 0.4/s").
  void update(std::uint64_t done, const std::string& note);
  /// Hide the rate (when the unit of work is time itself, e.g. a wall-clock budget).
  Progress& showRate(bool v) { mShowRate = v; return *this; }
  /// Forces the display on or off (tests; the default follows verbosity and isatty(stderr)).
  void setEnabled(bool v) { mEnabled = v; }
  void finish();
  bool enabled() const { return mEnabled; }
  /// Text of the current status line (for tests): "DEM steps  42.0%  1.2e+04 steps/s  ETA 0:13".
  std::string line(std::uint64_t done, double elapsedSeconds) const;

 private:
  std::string mWhat, mUnit;
  std::uint64_t mTotal;
  bool mEnabled;
  bool mFinished = false;
  bool mShowRate = true;
  std::string mNote;
  std::chrono::steady_clock::time_point mStart, mLastDraw;
};

}  // namespace grainlab
