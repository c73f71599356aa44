/// @file commands.h
/// @brief Registration of the `grainlab` subcommands. Each module's commands live in cmd_<module>.cpp
/// and are added to the app by one call in main.cpp.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace grainlab::cli {

/// Global options shared by every subcommand.
struct GlobalOptions {
  bool quiet = false;
  bool verbose = false;
  double maxMemoryGiB = 16.0;  ///< --max-memory: refuse volumes/allocations beyond this
};
GlobalOptions& globals();

/// Each register function adds its subcommands; the callback runs when the subcommand is chosen.
void registerDemo(CLI::App& app);
void registerIo(CLI::App& app);
void registerImaging(CLI::App& app);
void registerPacking(CLI::App& app);
void registerDem(CLI::App& app);
void registerBench(CLI::App& app);
void registerXrd(CLI::App& app);
void registerFusion(CLI::App& app);
void registerDiagnose(CLI::App& app);

}  // namespace grainlab::cli
