// `grainlab demo` (the end-to-end pipeline on an embedded synthetic sample) and `grainlab report`.
#include <fmt/format.h>

#include "commands.h"
#include "demo.h"
#include "grainlab/core/progress.h"
#include "grainlab/core/report.h"

namespace grainlab::cli {

void registerDemo(CLI::App& app) {
  auto* report = app.add_subcommand("report", "Build RUN_DIR/report.html from a grainlab run folder (summary.json + plots)");
  auto runDir = std::make_shared<std::string>();
  report->add_option("RUN_DIR", *runDir, "folder written by a grainlab command (demo, simulate, diagnose, ...)")->required();
  report->callback([runDir] {
    std::string out = buildRunReport(*runDir);
    fmt::print("{}\n", out);
  });

  auto* demo = app.add_subcommand(
      "demo",
      "End-to-end pipeline on an embedded synthetic sample: voxel stack of ~30 grains -> threshold -> label -> grain "
      "table -> HCP agglomerates -> bonded DEM 1D compression in a cylinder -> VTK + HDF5 + CSV + plots + report");
  auto opts = std::make_shared<DemoOptions>();
  demo->add_option("--out", opts->outDir, "output folder (created)")->required();
  demo->add_option("--grains", opts->grains, "number of synthetic grains")->check(CLI::Range(2, 500));
  demo->add_option("--seed", opts->seed, "random seed of the synthetic sample");
  demo->add_option("--strain", opts->finalStrain, "final axial strain of the compression")->check(CLI::Range(0.001, 0.3));
  demo->add_option("--threads", opts->threads, "threads for the DEM (0 = all cores; default 1: 2 threads only pay on an otherwise idle machine, see bench/RESULTS.md)")->check(CLI::NonNegativeNumber);
  demo->callback([opts] {
    if (globals().quiet) setVerbosity(Verbosity::Quiet);
    if (globals().verbose) setVerbosity(Verbosity::Verbose);
    runDemo(*opts);
  });
}

}  // namespace grainlab::cli
