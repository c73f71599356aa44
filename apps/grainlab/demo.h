/// @file demo.h
/// @brief The thin end-to-end pipeline behind `grainlab demo`.
#pragma once
#include <cstdint>
#include <string>

namespace grainlab::cli {

struct DemoOptions {
  std::string outDir;
  int grains = 30;
  std::uint64_t seed = 1;  // a packing dense enough to crush agglomerates by 10 % strain (seeds are hashed since session 6)
  double finalStrain = 0.10;
  int threads = 1;
};

/// Runs every stage for real and writes the outputs listed in README.md ("grainlab demo").
void runDemo(const DemoOptions& options);

}  // namespace grainlab::cli
