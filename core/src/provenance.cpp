#include "grainlab/core/provenance.h"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <fmt/format.h>
#include <fstream>
#include <mutex>

#include "grainlab/core/json.h"
#include "grainlab_version.h"

namespace grainlab {

const char* version() { return GRAINLAB_VERSION_STRING; }

namespace {
std::mutex gMutex;
Provenance& global() {
  static Provenance p{GRAINLAB_VERSION_STRING, {}, {}, {}};
  return p;
}
std::uint64_t fnvUpdate(std::uint64_t h, const unsigned char* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}
}  // namespace

std::string hashBytes(const void* data, std::size_t n) {
  return fmt::format("{:016x}", fnvUpdate(1469598103934665603ull, static_cast<const unsigned char*>(data), n));
}

std::string hashFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "unreadable";
  std::uint64_t h = 1469598103934665603ull;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    h = fnvUpdate(h, reinterpret_cast<unsigned char*>(buf), static_cast<std::size_t>(in.gcount()));
  }
  return fmt::format("{:016x}", h);
}

Provenance Provenance::current() {
  std::lock_guard lock(gMutex);
  Provenance p = global();
  std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  p.created = buf;
  return p;
}

void Provenance::setCommandLine(int argc, char** argv) {
  std::lock_guard lock(gMutex);
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  global().commandLine = s;
}

void Provenance::addInput(const std::string& path) {
  std::string h = hashFile(path);
  std::lock_guard lock(gMutex);
  for (auto& [p, hh] : global().inputs)
    if (p == path) { hh = h; return; }
  global().inputs.emplace_back(path, h);
}

std::string Provenance::toJsonString() const {
  Json j;
  j["grainlab_version"] = version;
  j["command_line"] = commandLine;
  j["created"] = created;
  Json in = Json::array();
  for (const auto& [p, h] : inputs) in.push_back({{"path", p}, {"fnv1a64", h}});
  j["inputs"] = in;
  return j.dump();
}

}  // namespace grainlab
