// `grainlab diagnose`: locate the mismatch between a recording and a model, name the missing physics,
// fit it and report before/after (diagnose/, docs/diagnose.md).
#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include "grainlab/core/error.h"
#include "grainlab/diagnose/column_model.h"
#include "grainlab/diagnose/diagnosis.h"
#include "grainlab/diagnose/forward_model.h"
#include "grainlab/diagnose/report.h"

namespace grainlab::cli {

namespace {
struct DiagnoseCli {
  std::string experiment;
  std::string model;
  std::string out;
  double budgetMinutes = 15.0;
  int threads = 0;
  std::string forward = "auto";
  double bicThreshold = 10.0;
  bool noPlots = false;
};
}  // namespace

void registerDiagnose(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "diagnose",
      "Compare a recording (grainlab-experiment/1 folder) with a model: calibrate the model, locate where they disagree "
      "(observable, strain range, region), rank the candidate missing physics by the misfit each would remove, add and fit "
      "the best jointly, keep it only if it earns it (ΔBIC > threshold and a held-out improvement). Writes "
      "OUT_DIR/diagnosis.json (grainlab-diagnosis/1), OUT_DIR/report.html and OUT_DIR/plots/*.png");
  auto o = std::make_shared<DiagnoseCli>();
  cmd->add_option("EXPERIMENT_DIR", o->experiment, "recording folder (experiment.json, load.csv, scan_NNN.csv)")->required();
  cmd->add_option("--model", o->model, "the user's model (grainlab-model/1 TOML); default: grainlab's baseline");
  cmd->add_option("--out", o->out, "output folder (created)")->required();
  cmd->add_option("--budget-minutes", o->budgetMinutes, "wall-clock budget for the whole diagnosis (minutes)")
      ->check(CLI::Range(0.05, 1e4));
  cmd->add_option("--threads", o->threads, "parallel simulations (0 = all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--forward", o->forward,
                  "forward model: 'column' (reduced-order Janssen column, oedometer only, milliseconds per run), 'dem' "
                  "(grainlab's DEM through runExperiment), 'dem' = column screening + DEM re-fit for a cylindrical oedometer, DEM alone otherwise; 'auto' (dem when built in, else column)")
      ->check(CLI::IsMember({"auto", "column", "dem"}));
  cmd->add_option("--bic-threshold", o->bicThreshold, "ΔBIC an effect must earn to be kept")->check(CLI::PositiveNumber);
  cmd->add_flag("--no-plots", o->noPlots, "skip gnuplot (diagnosis.json and report.html are still written)");
  cmd->callback([o] {
    using namespace grainlab::diagnose;
    Recording rec = readRecording(o->experiment);
    UserModel model = o->model.empty() ? baselineModel() : readModelFile(o->model);
    DiagnoseOptions opt;
    opt.budgetMinutes = o->budgetMinutes;
    opt.threads = o->threads;
    opt.bicThreshold = o->bicThreshold;
    ForwardModels fm = makeForwardModels(o->forward, rec, model);
    Diagnosis d = grainlab::diagnose::diagnose(rec, *fm.screening, model, opt, fm.refine.get());
    ReportOptions ro;
    ro.plots = !o->noPlots;
    int plots = writeDiagnosisOutputs(d, o->out, ro);
    if (!globals().quiet) {
      fmt::print("{}\n", d.summary);
      if (d.missing.empty()) fmt::print("missing_physics: []\n");
      for (const auto& m : d.missing) {
        fmt::print("missing: {}", m.name);
        for (auto& [n, v] : m.parameters) fmt::print(" {}={:.4g}", n, v);
        fmt::print(" (misfit {:.4g} -> {:.4g})\n", m.misfitBefore, m.misfitAfter);
      }
      fmt::print("wrote {}/diagnosis.json, report.html, {} plots ({} simulations, {:.1f} s)\n", o->out, plots, d.simulations,
                 d.runtimeSeconds);
    }
  });
}

}  // namespace grainlab::cli
