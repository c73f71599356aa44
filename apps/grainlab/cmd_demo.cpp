// `grainlab demo` (the end-to-end pipeline on an embedded synthetic sample) and `grainlab report`.
#include <fmt/format.h>

#include "commands.h"
#include "demo.h"
#include "outputs.h"
#include "grainlab/core/progress.h"
#include "grainlab/core/report.h"

namespace grainlab::cli {

void registerDemo(CLI::App& app) {
  auto* report = app.add_subcommand(
      "report",
      "Build RUN_DIR/report.html from any grainlab run folder (demo, simulate, weibull, track, xrd load-series, diagnose, "
      "pack, imaging outputs): gnuplot figures in RUN_DIR/figures/ (stress-strain, load-displacement top vs bottom, "
      "fracture vs strain, residual maps, Weibull plot, rotation/translation histograms, eps_zz vs load), ParaView "
      "renders of the view scripts, and the key numbers (a diagnose folder keeps its report.html: run_report.html)");
  auto runDir = std::make_shared<std::string>();
  auto ropt = std::make_shared<RunReportOptions>();
  report->add_option("RUN_DIR", *runDir, "folder written by a grainlab command")->required();
  report->add_flag("!--no-plots", ropt->plots, "no gnuplot figures");
  report->add_flag("!--no-renders", ropt->renders, "no ParaView renders of the view scripts");
  report->callback([runDir, ropt] {
    std::string out = buildAnyRunReport(*runDir, *ropt);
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
