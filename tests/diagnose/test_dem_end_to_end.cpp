// End-to-end diagnoses of small recordings made by grainlab's DEM (dem::runExperiment): the public
// P1 specimen (200 settled grains) compressed fast (25 /s) to 4 % strain, a few thousand steps. Column-model screening +
// DEM re-fit, as `grainlab diagnose --forward dem` does.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <utility>

#include "grainlab/diagnose/diagnosis.h"
#include "grainlab/diagnose/forward_model.h"
#include "grainlab/diagnose/observables.h"

#if __has_include("grainlab/dem/scenario.h")
#include "grainlab/dem/scenario.h"
#define GRAINLAB_TEST_HAVE_DEM 1
#endif

using namespace grainlab::diagnose;
namespace fs = std::filesystem;

namespace {

#ifdef GRAINLAB_TEST_HAVE_DEM
/// Writes a tiny bundle made by the DEM with the given hidden wall friction (0 = control).
std::string makeTinyBundle(const std::string& name, double muWall) {
  std::string p1 = std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public";
  Recording src = readRecording(p1);
  Recording t;
  t.setup = src.setup;
  Scan s0 = src.scans[0];
  s0.hasOrientation = false;
  t.setup.axialStrainRate = 10.0;
  t.scans = {s0};
  for (double e : {0.02, 0.04}) {
    Scan s = s0;
    s.axialStrain = e;
    t.scans.push_back(s);
  }
  t.load = grainlab::Table({"axial_strain"});
  for (int i = 1; i <= 40; ++i) t.load.addRow({0.001 * i});
  fs::path dir = fs::temp_directory_path() / ("grainlab_diag_dem_" + name);
  fs::remove_all(dir);
  writeRecording(t, (dir / "template").string());
  grainlab::dem::Experiment e = grainlab::dem::readExperiment((dir / "template").string());
  grainlab::dem::Model m;
  m.set("contact.normal_stiffness", 5e4);
  m.set("time.strain_rate", 25.0);
  if (muWall > 0) {
    m.enableEffect("wall_friction");
    m.set("effects.wall_friction.mu_wall", muWall);
  }
  auto r = grainlab::dem::runExperiment(e, m);
  Recording rec = t;
  rec.load = r.curves;
  for (std::size_t k = 1; k < rec.scans.size(); ++k) {
    Scan& s = rec.scans[k];
    s.hasOrientation = r.scans[k].hasOrientation;
    for (std::size_t i = 0; i < s.grains.size(); ++i) {
      auto idx = r.scans[k].find(s.grains[i].id);
      if (idx < 0) throw std::runtime_error("grain lost by the DEM tracking");
      s.grains[i].x = r.scans[k].positions[idx].x(), s.grains[i].y = r.scans[k].positions[idx].y(), s.grains[i].z = r.scans[k].positions[idx].z();
      if (s.hasOrientation) {
        const auto& q = r.scans[k].orientations[idx];
        s.grains[i].qw = q.w(), s.grains[i].qx = q.x(), s.grains[i].qy = q.y(), s.grains[i].qz = q.z();
      }
    }
  }
  writeRecording(rec, (dir / "bundle").string());
  return (dir / "bundle").string();
}

std::vector<double> strainSteps(double from, double to, double h) {
  std::vector<double> v;
  const int n = static_cast<int>(std::lround(std::abs(to - from) / h));
  for (int i = 1; i <= n; ++i) v.push_back(from + (to > from ? 1 : -1) * h * i);
  return v;
}

/// The same specimen on an unload–reload path (0.1 % rows to 1.5 %, a 0.15 %-deep loop in 0.025 % rows,
/// on to 3.5 %, the same loop, on to 4 %), made by the DEM with Hertz–Mindlin contacts (G = 3e8 Pa) or
/// with linear ones (kn = 5e4 N/m, the control). No scans beyond scan 0: the loops are the evidence.
std::string makeTinyLoopBundle(const std::string& name, bool hertz) {
  std::string p1 = std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public";
  Recording src = readRecording(p1);
  Recording t;
  t.setup = src.setup;
  t.setup.axialStrainRate = 10.0;
  Scan s0 = src.scans[0];
  s0.hasOrientation = false;
  t.scans = {s0};
  std::vector<double> path;
  double at = 0;
  for (auto [top, depth] : {std::pair{0.015, 0.0015}, std::pair{0.035, 0.0015}, std::pair{0.04, 0.0}}) {
    for (double v : strainSteps(at, top, 1e-3)) path.push_back(v);
    at = top;
    if (depth > 0) {
      for (double v : strainSteps(top, top - depth, 2.5e-4)) path.push_back(v);
      for (double v : strainSteps(top - depth, top, 2.5e-4)) path.push_back(v);
    }
  }
  t.load = grainlab::Table({"axial_strain"});
  for (double v : path) t.load.addRow({v});
  fs::path dir = fs::temp_directory_path() / ("grainlab_diag_dem_loop_" + name);
  fs::remove_all(dir);
  writeRecording(t, (dir / "template").string());
  grainlab::dem::Experiment e = grainlab::dem::readExperiment((dir / "template").string());
  grainlab::dem::Model m;
  if (hertz) {
    m.setContactLaw("hertz");
    m.set("contact.shear_modulus", 3e8);
    m.set("contact.poisson", 0.2);
  } else {
    m.set("contact.normal_stiffness", 5e4);
  }
  m.set("time.strain_rate", 25.0);
  auto r = grainlab::dem::runExperiment(e, m);
  Recording rec = t;
  rec.load = r.curves;
  writeRecording(rec, (dir / "bundle").string());
  return (dir / "bundle").string();
}
#endif

Diagnosis run(const std::string& bundle) {
  Recording rec = readRecording(bundle);
  UserModel um = baselineModel();
  ForwardModels fm = makeForwardModels("dem", rec, um);
  DiagnoseOptions o;
  o.threads = 2;
  o.budgetMinutes = 30;  // work is bounded by refineIterations; the budget only guards against a hang
  o.refineIterations = 2;
  return diagnose(rec, *fm.screening, um, o, fm.refine.get());
}

}  // namespace

TEST(DemEndToEnd, TinyWallFrictionRecordingNamesWallFriction) {
#ifndef GRAINLAB_TEST_HAVE_DEM
  GTEST_SKIP() << "this build has no DEM scenario runner";
#else
  if (!fs::exists(std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public/scan_000.csv"))
    GTEST_SKIP() << "shared P1 specimen absent";
  std::string b = makeTinyBundle("wall", 0.3);
  Diagnosis d = run(b);
  ASSERT_TRUE(d.refinement.attempted);
  EXPECT_TRUE(d.refinement.completed) << d.refinement.note;
  ASSERT_EQ(d.missing.size(), 1u) << d.summary;
  EXPECT_EQ(d.missing[0].name, "wall_friction");
  EXPECT_NEAR(d.missing[0].parameters.at("mu_wall"), 0.3, 0.3 * 0.35) << d.summary;
  EXPECT_LT(d.final.misfit.total, d.baseline.misfit.total);
#endif
}

TEST(DemEndToEnd, TinyControlRecordingGivesEmptyList) {
#ifndef GRAINLAB_TEST_HAVE_DEM
  GTEST_SKIP() << "this build has no DEM scenario runner";
#else
  if (!fs::exists(std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public/scan_000.csv"))
    GTEST_SKIP() << "shared P1 specimen absent";
  std::string b = makeTinyBundle("control", 0.0);
  Diagnosis d = run(b);
  EXPECT_TRUE(d.missing.empty()) << d.summary;
#endif
}

// Hertz vs linear contacts from unload–reload loops (session 5): the monotonic curve cannot tell them
// apart on this loose packing (docs/diagnose.md, "Known limits"); the loops' unloading modulus grows
// with the reversal stress for Hertz (σ^{1/3} and the fabric) and hardly for linear springs.
TEST(DemEndToEnd, TinyHertzLoopRecordingNamesHertzContact) {
#ifndef GRAINLAB_TEST_HAVE_DEM
  GTEST_SKIP() << "this build has no DEM scenario runner";
#else
  if (!fs::exists(std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public/scan_000.csv"))
    GTEST_SKIP() << "shared P1 specimen absent";
  std::string b = makeTinyLoopBundle("hertz", true);
  Recording rec = readRecording(b);
  ObservableSet obs = extractObservables(rec);
  ASSERT_TRUE(obs.count("loop_modulus"));
  ASSERT_EQ(obs.at("loop_modulus").y.size(), 2u);
  ASSERT_TRUE(obs.count("axial_stress_loop"));
  EXPECT_EQ(obs.at("axial_stress_loop").y.size(), 24u);  // 2 loops × (6 down + 6 up)
  Diagnosis d = run(b);
  ASSERT_EQ(d.missing.size(), 1u) << d.summary;
  EXPECT_EQ(d.missing[0].name, "hertz_contact");
  EXPECT_LT(d.final.misfit.total, d.baseline.misfit.total);
#endif
}

TEST(DemEndToEnd, TinyLinearLoopControlGivesEmptyList) {
#ifndef GRAINLAB_TEST_HAVE_DEM
  GTEST_SKIP() << "this build has no DEM scenario runner";
#else
  if (!fs::exists(std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public/scan_000.csv"))
    GTEST_SKIP() << "shared P1 specimen absent";
  Diagnosis d = run(makeTinyLoopBundle("linear", false));
  EXPECT_TRUE(d.missing.empty()) << d.summary;
#endif
}
