/// @file fuzz_common.h
/// @brief Helpers shared by the libFuzzer targets (fuzz/README in docs/reliability.md): a private
/// scratch folder per process, writing the fuzz input to a file for the path-based readers, and the
/// verdict on an exception: grainlab::Error of a user class is the expected answer to bad input;
/// an Internal error or any other exception escapes and libFuzzer records the input as a crash.
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "grainlab/core/error.h"

namespace grainlab::fuzz {

/// Inputs may ask for at most this many voxel bytes (4 MiB: keeps each run fast and far below -rss_limit_mb).
inline constexpr std::uint64_t kMaxBytes = 4ull << 20;

inline const std::filesystem::path& scratch() {
  static const std::filesystem::path p = [] {
    auto d = std::filesystem::temp_directory_path() / ("grainlab_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return p;
}

inline std::string writeInput(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = (scratch() / name).string();
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

inline std::string writeText(const std::string& name, const std::string& text) {
  return writeInput(name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

/// Runs f; a user-class grainlab::Error is fine, an Internal one is a finding (abort).
template <typename F>
int guarded(F&& f) {
  try {
    f();
  } catch (const grainlab::Error& e) {
    if (e.kind() == grainlab::ErrorKind::Internal) {
      std::fprintf(stderr, "internal error on fuzz input: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}

}  // namespace grainlab::fuzz
