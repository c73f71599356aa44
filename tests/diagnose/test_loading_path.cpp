// Non-monotonic loading paths in dem::runExperiment (docs/dem-scenarios.md, "Loading path"): load.csv's
// axial_strain rows in row order, the platen reversing at each turning point. diagnose needs them for
// unload–reload loops (the Hertz signature, docs/diagnose.md). The public P1 specimen (200 settled grains)
// compressed fast (25 /s) with a soft linear law, a few thousand steps per run.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "grainlab/core/error.h"
#include "grainlab/diagnose/recording.h"

#if __has_include("grainlab/dem/scenario.h")
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/scenario.h"
#define GRAINLAB_TEST_HAVE_DEM 1
#endif

namespace fs = std::filesystem;

#ifdef GRAINLAB_TEST_HAVE_DEM
namespace {

const std::string kP1 = std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public";

/// P1's specimen as an oedometer bundle with the given scan strains and axial-strain rows.
grainlab::dem::Experiment bundle(const std::vector<double>& strains, std::vector<double> scans = {0.02, 0.04}) {
  using namespace grainlab::diagnose;
  Recording src = readRecording(kP1);
  Recording t;
  t.setup = src.setup;
  t.setup.axialStrainRate = 25.0;
  Scan s0 = src.scans[0];
  s0.hasOrientation = false;
  t.scans = {s0};
  for (double e : scans) {
    Scan s = s0;
    s.axialStrain = e;
    t.scans.push_back(s);
  }
  t.load = grainlab::Table({"axial_strain"});
  for (int i = 1; i <= 40; ++i) t.load.addRow({0.001 * i});
  fs::path dir = fs::temp_directory_path() / "grainlab_loading_path";
  fs::remove_all(dir);
  writeRecording(t, dir.string());
  grainlab::dem::Experiment e = grainlab::dem::readExperiment(dir.string());
  e.curves = grainlab::Table({"axial_strain"});
  for (double v : strains) e.curves.addRow({v});
  return e;
}

grainlab::dem::Model softLinear() {
  grainlab::dem::Model m;
  m.set("contact.normal_stiffness", 5e4);
  return m;
}

std::vector<double> steps(double from, double to, double h = 1e-3) {
  std::vector<double> v;
  const int n = static_cast<int>(std::lround(std::abs(to - from) / h));
  for (int i = 1; i <= n; ++i) v.push_back(from + (to > from ? 1 : -1) * h * i);
  return v;
}

}  // namespace
#endif

TEST(LoadingPath, UnloadReloadLoopIsReplayedInRowOrder) {
#ifndef GRAINLAB_TEST_HAVE_DEM
  GTEST_SKIP() << "this build has no DEM scenario runner";
#else
  if (!fs::exists(kP1 + "/scan_000.csv")) GTEST_SKIP() << "shared P1 specimen absent";
  // load to 3 % (0.1 % rows), unload to 2.8 % (0.05 % rows), reload to 4 % (0.1 % rows)
  std::vector<double> path = steps(0.0, 0.03);
  const std::size_t turnRow = path.size() - 1;  // 0.03
  for (double v : steps(0.03, 0.028, 5e-4)) path.push_back(v);
  const std::size_t valleyRow = path.size() - 1;  // 0.028
  for (double v : steps(0.028, 0.04)) path.push_back(v);
  auto r = grainlab::dem::runExperiment(bundle(path), softLinear());
  ASSERT_TRUE(r.completed);
  const auto& eps = r.curves.col("axial_strain");
  const auto& sig = r.curves.col("axial_stress");
  ASSERT_EQ(eps.size(), path.size());
  for (std::size_t i = 0; i < path.size(); ++i) EXPECT_DOUBLE_EQ(eps[i], path[i]) << "row " << i;
  // the platen really went back and on: final strain is the last row's (4 %), scans at their first crossing
  EXPECT_NEAR(r.finalStrain, 0.04, 3e-4);  // the last row's window ends half a window (<= 2.5e-4) beyond it
  ASSERT_EQ(r.scans.size(), 3u);
  EXPECT_DOUBLE_EQ(r.scans[1].axialStrain, 0.02);
  EXPECT_DOUBLE_EQ(r.scans[2].axialStrain, 0.04);
  const double sTurn = sig[turnRow];
  ASSERT_GT(sTurn, 0);
  // unloading is stiffer than loading: over the same 0.2 % below the reversal the stress falls by more
  // than it rose on the way up (measured: 69 kPa vs 17 kPa of 224 kPa)
  const double loadRise = sTurn - sig[turnRow - 2];
  const double unloadDrop = sTurn - sig[valleyRow];
  EXPECT_GT(unloadDrop, 2.0 * loadRise) << "loading +" << loadRise << " Pa, unloading -" << unloadDrop << " Pa";
  // and below the loading curve at the same strain (0.029 and 0.028)
  EXPECT_LT(sig[turnRow + 2], sig[turnRow - 1]);
  EXPECT_LT(sig[valleyRow], sig[turnRow - 2]);
  EXPECT_LT(sig[valleyRow], 0.85 * sTurn);
  // reloading returns along the path: back at the reversal strain near the reversal stress (measured
  // 211 vs 224 kPa), then on above it (the virgin curve continues)
  const std::size_t back = valleyRow + 2;  // 0.03 on the way up
  ASSERT_NEAR(eps[back], 0.03, 1e-12);
  EXPECT_NEAR(sig[back], sTurn, 0.2 * sTurn);
  EXPECT_GT(sig.back(), 1.3 * sTurn);
#endif
}

TEST(LoadingPath, BranchBeforeTheFirstReversalIsTheMonotonicRunBitwise) {
#ifndef GRAINLAB_TEST_HAVE_DEM
  GTEST_SKIP() << "this build has no DEM scenario runner";
#else
  if (!fs::exists(kP1 + "/scan_000.csv")) GTEST_SKIP() << "shared P1 specimen absent";
  // same row spacing (hence the same averaging window): the rows up to the reversal are the steps of
  // the monotonic run, summed the same way
  std::vector<double> mono = steps(0.0, 0.02);
  std::vector<double> path = mono;
  for (double v : steps(0.02, 0.017)) path.push_back(v);
  auto a = grainlab::dem::runExperiment(bundle(mono, {0.01, 0.02}), softLinear());
  auto b = grainlab::dem::runExperiment(bundle(path, {0.01, 0.02}), softLinear());
  ASSERT_EQ(a.curves.rows(), mono.size());
  ASSERT_EQ(b.curves.rows(), path.size());
  for (const auto& c : a.curves.columns())
    for (std::size_t i = 0; i + 1 < mono.size(); ++i)  // the turning row is one-sided (the approach only)
      EXPECT_EQ(a.curves.col(c)[i], b.curves.col(c)[i]) << c << " row " << i;
  // a non-decreasing column with a repeated row is monotonic: sampled once per distinct strain, as before
  std::vector<double> dup = mono;
  dup.insert(dup.begin() + 5, dup[5]);
  auto d = grainlab::dem::runExperiment(bundle(dup, {0.01, 0.02}), softLinear());
  ASSERT_EQ(d.curves.rows(), mono.size());
  for (std::size_t i = 0; i < mono.size(); ++i) EXPECT_EQ(d.curves.col("axial_stress")[i], a.curves.col("axial_stress")[i]);
#endif
}

TEST(LoadingPath, PathThePlatenCannotFollowIsOneValueError) {
#ifndef GRAINLAB_TEST_HAVE_DEM
  GTEST_SKIP() << "this build has no DEM scenario runner";
#else
  if (!fs::exists(kP1 + "/scan_000.csv")) GTEST_SKIP() << "shared P1 specimen absent";
  auto expectValue = [](const std::vector<double>& p, const std::string& what) {
    try {
      grainlab::dem::runExperiment(bundle(p), softLinear());
      ADD_FAILURE() << "no error for " << what;
    } catch (const grainlab::Error& err) {
      EXPECT_EQ(err.kind(), grainlab::ErrorKind::Value) << err.what();
      EXPECT_NE(std::string(err.what()).find("axial_strain (row"), std::string::npos) << err.what();
    }
  };
  expectValue({0.001, 0.002, 0.002, 0.001}, "a repeated strain on a non-monotonic path");
  expectValue({0.001, 0.002, -0.001, 0.001}, "extension below the initial height");
#endif
}
