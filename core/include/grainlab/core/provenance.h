/// @file provenance.h
/// @brief Provenance recorded in every output: grainlab version, command line, input hashes.
#pragma once
#include <string>
#include <utility>
#include <vector>

namespace grainlab {

/// grainlab version string ("0.1.0").
const char* version();

struct Provenance {
  std::string version;                                   ///< grainlab version
  std::string commandLine;                               ///< as typed
  std::string created;                                   ///< UTC ISO-8601 time
  std::vector<std::pair<std::string, std::string>> inputs;  ///< (path, fnv1a64 hex hash)

  /// The process-wide provenance (set once by the CLI from argv; empty command line otherwise).
  static Provenance current();
  static void setCommandLine(int argc, char** argv);
  /// Adds an input file (hashing its content) to the process-wide record.
  static void addInput(const std::string& path);
  std::string toJsonString() const;
};

/// 64-bit FNV-1a hash of a file's bytes as 16 hex digits; "unreadable" if it cannot be read.
std::string hashFile(const std::string& path);
std::string hashBytes(const void* data, std::size_t n);

}  // namespace grainlab
