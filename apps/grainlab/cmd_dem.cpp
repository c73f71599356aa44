// grainlab simulate / grainlab weibull: the DEM scenario commands (dem/scenario.h, dem/weibull.h).
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <memory>
#include <unistd.h>

#include "commands.h"
#include "grainlab/core/atomic_file.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/scenario.h"
#include "grainlab/dem/single_particle.h"
#include "grainlab/dem/weibull.h"

namespace grainlab::cli {

namespace {

struct SimulateArgs {
  std::string experiment;
  std::string model;
  std::string out;
  double timestep = 0;
  long long steps = -1;
  int threads = 1;
  int vtkFrames = 10;
  bool noVtk = false;
  bool noHdf5 = false;
  bool quasiStatic = false;
};

void runSimulate(const SimulateArgs& a) {
  dem::ExperimentReadOptions ro;  // simulate needs scan_000 and the later scans' strains only
  ro.loadLaterScans = false;
  ro.requireLaterScans = false;
  dem::Experiment e = dem::readExperiment(a.experiment, ro);
  dem::Model m = a.model.empty() ? dem::Model() : dem::readModel(a.model);
  dem::RunOptions o;
  o.timestep = a.timestep;
  o.maxSteps = a.steps;
  o.threads = a.threads;
  o.outDir = a.out;
  o.writeVtk = !a.noVtk;
  o.writeHdf5 = !a.noHdf5;
  o.vtkFrames = a.vtkFrames;
  o.enforceQuasiStatic = a.quasiStatic;
  const bool quiet = globals().quiet;
  if (!quiet && isatty(fileno(stderr)))
    o.progress = [](double eps, double target) {
      std::fprintf(stderr, "\rgrainlab simulate: axial strain %.4f / %.4f", eps, target);
      std::fflush(stderr);
    };
  dem::SimulationResult r = dem::runExperiment(e, m, o);
  if (!quiet) {
    if (isatty(fileno(stderr))) std::fprintf(stderr, "\n");
    std::printf("%s: %zu particles, %zu bonds, %lld steps of %.3g s (critical %.3g s), strain rate %.3g 1/s, "
                "max inertial number %.3g, final strain %.4f%s, %.1f s\n",
                dem::testKindName(r.test), r.particles, r.bonds, static_cast<long long>(r.steps), r.timestep,
                r.criticalTimestep, r.appliedStrainRate, r.maxInertialNumber, r.finalStrain,
                r.completed ? "" : " (stopped by --steps)", r.wallSeconds);
    if (r.test == dem::TestKind::SingleParticle)
      std::printf("failure force %.4g N, tensile strength F/d^2 = %.4g Pa\n", r.failureForce, r.tensileStrength);
    std::printf("wrote %s/{load.csv, scan_NNN.csv, summary.json%s%s}\n", a.out.c_str(), a.noHdf5 ? "" : ", history.h5",
                a.noVtk ? "" : ", *.pvd + vtk/");
  }
}

struct WeibullArgs {
  std::string input;
  std::string model;
  std::string out;
  int crush = 0;
  double dMin = 0.6e-3, dMax = 0.8e-3;
  double subRadius = 0;
  double platenVelocity = 0.02;
  int threads = 1;
  unsigned seed = 1;
};

void runWeibull(const WeibullArgs& a) {
  std::vector<double> strengths;
  Table samples;
  if (!a.input.empty()) {
    Table t = readCsv(a.input);
    if (t.has("strength")) {
      strengths = t.col("strength");
    } else {
      t.requireColumns({"failure_force", "diameter"}, a.input);
      for (std::size_t r = 0; r < t.rows(); ++r)
        strengths.push_back(dem::tensileStrength(t.at(r, "failure_force"), t.at(r, "diameter")));
    }
    samples = t;
  } else {
    if (a.crush < 3) throwValue("--crush", "crush", std::to_string(a.crush), "need at least 3 agglomerates or --input", ">= 3");
    dem::Model m = a.model.empty() ? dem::Model() : dem::readModel(a.model);
    dem::CrushStudyOptions co;
    co.count = a.crush;
    co.diameterMin = a.dMin;
    co.diameterMax = a.dMax;
    co.subRadius = a.subRadius;
    co.platenVelocity = a.platenVelocity;
    co.threads = a.threads;
    co.seed = a.seed;
    if (!globals().quiet && isatty(fileno(stderr)))
      co.progress = [](int done, int total) {
        std::fprintf(stderr, "\rgrainlab weibull: crushed %d / %d", done, total);
        std::fflush(stderr);
      };
    auto study = dem::crushStudy(m, co);
    if (!globals().quiet && isatty(fileno(stderr))) std::fprintf(stderr, "\n");
    samples = Table({"diameter", "failure_force", "strength", "spheres", "bonds", "broken_bonds"});
    for (const auto& c : study) {
      samples.addRow({c.diameter, c.failureForce, c.tensileStrength, static_cast<double>(c.spheres),
                      static_cast<double>(c.bonds), static_cast<double>(c.brokenBonds)});
      strengths.push_back(c.tensileStrength);
    }
  }
  dem::WeibullFit f = dem::fitWeibull(strengths);
  std::printf("Weibull fit of %zu strengths: sigma0 = %.4g Pa (%.2f MPa), m = %.3f, R^2 = %.4f\n", f.n, f.sigma0,
              f.sigma0 / 1e6, f.modulus, f.r2);
  if (!a.out.empty()) {
    ensureDirectory(a.out);
    writeCsv(a.out + "/strengths.csv", samples);
    Table fit({"strength", "survival"});
    for (std::size_t i = 0; i < f.n; ++i) fit.addRow({f.sortedStrength[i], f.survival[i]});
    writeCsv(a.out + "/survival.csv", fit);
    Json j{{"sigma0", f.sigma0}, {"modulus", f.modulus}, {"r2", f.r2}, {"n", f.n},
           {"survival_rule", "median ranks Ps = 1 - (i - 0.3)/(n + 0.4)"}};
    writeJsonAtomic(a.out + "/weibull.json", j);
  }
}

}  // namespace

void registerDem(CLI::App& app) {
  auto sa = std::make_shared<SimulateArgs>();
  auto* sim = app.add_subcommand(
      "simulate",
      "Run an experiment bundle's test (oedometer, triaxial, single_particle) from its scan_000 with a "
      "grainlab-model/1 file; writes OUT/load.csv and OUT/scan_NNN.csv at the bundle's strains, summary.json, "
      "history.h5 and VTK series (particles.pvd, contacts.pvd, broken_bonds.pvd, walls.pvd)");
  sim->add_option("--from-experiment", sa->experiment, "grainlab-experiment/1 bundle folder")->required();
  sim->add_option("--model", sa->model, "grainlab-model/1 TOML file (default: the baseline model)");
  sim->add_option("--out", sa->out, "output folder")->required();
  sim->add_option("--timestep", sa->timestep, "time step in s (default: model time.safety x critical)")
      ->check(CLI::PositiveNumber);
  sim->add_option("--steps", sa->steps, "stop after N steps (benchmarks)")->check(CLI::NonNegativeNumber);
  sim->add_option("--threads", sa->threads, "worker threads")->check(CLI::PositiveNumber);
  sim->add_option("--vtk-frames", sa->vtkFrames, "VTK frames at equal strain steps besides one per scan (default 10)")
      ->check(CLI::NonNegativeNumber);
  sim->add_flag("--no-vtk", sa->noVtk, "do not write VTK files");
  sim->add_flag("--no-hdf5", sa->noHdf5, "do not write history.h5");
  sim->add_flag("--quasi-static", sa->quasiStatic,
                "fail (Unstable) when the inertial number exceeds the model's time.max_inertial_number");
  sim->callback([sa] { runSimulate(*sa); });

  auto wa = std::make_shared<WeibullArgs>();
  auto* wb = app.add_subcommand(
      "weibull",
      "Weibull fit of single-particle strengths sigma = F/d^2 (median ranks): from a CSV (column strength, or "
      "failure_force + diameter) or by crushing N random hcp agglomerates between platens with a model file");
  wb->add_option("--input", wa->input, "CSV with column 'strength' (Pa) or 'failure_force' (N) and 'diameter' (m)");
  wb->add_option("--crush", wa->crush, "number of agglomerates to crush (instead of --input)");
  wb->add_option("--model", wa->model, "grainlab-model/1 file ([contact], [bond], [specimen] sub_radius)");
  wb->add_option("--d-min", wa->dMin, "smallest agglomerate diameter (m, default 0.6e-3)")->check(CLI::PositiveNumber);
  wb->add_option("--d-max", wa->dMax, "largest agglomerate diameter (m, default 0.8e-3)")->check(CLI::PositiveNumber);
  wb->add_option("--sub-radius", wa->subRadius, "sub-sphere radius (m; default: model specimen.sub_radius or d/10)");
  wb->add_option("--platen-velocity", wa->platenVelocity, "platen velocity (m/s, default 0.02 as seed Table 6.1)")
      ->check(CLI::PositiveNumber);
  wb->add_option("--threads", wa->threads, "worker threads")->check(CLI::PositiveNumber);
  wb->add_option("--seed", wa->seed, "random seed (diameters, lattice orientations, strengths)");
  wb->add_option("--out", wa->out, "output folder: strengths.csv, survival.csv, weibull.json");
  wb->callback([wa] { runWeibull(*wa); });
}

}  // namespace grainlab::cli
