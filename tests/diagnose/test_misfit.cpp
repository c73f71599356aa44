#include <gtest/gtest.h>

#include <cmath>

#include "grainlab/diagnose/misfit.h"

using namespace grainlab::diagnose;

namespace {
Observable line(const std::string& name, int n, double bumpLo, double bumpHi, double bump) {
  Observable o;
  o.name = name;
  for (int i = 0; i < n; ++i) {
    double e = 0.001 * (i + 1);
    o.x.push_back(e), o.strain.push_back(e), o.region.push_back("top platen");
    o.y.push_back(1e6 * e + (e >= bumpLo && e <= bumpHi ? bump : 0.0));
  }
  return o;
}
}  // namespace

TEST(Misfit, PerfectModelScoresZeroAndScaleHasFloor) {
  ObservableSet rec{{"axial_stress", line("axial_stress", 80, 0, 0, 0)}};
  MisfitOptions mo;
  auto sc = observableScales(rec, mo);
  double rms = 0;
  for (double v : rec["axial_stress"].y) rms += v * v;
  rms = std::sqrt(rms / 80);
  EXPECT_NEAR(sc["axial_stress"], 0.03 * rms, 1e-9 * rms);  // a straight line has no second-difference noise
  auto m = computeMisfit(rec, rec, sc, {"axial_stress"}, mo);
  EXPECT_DOUBLE_EQ(m.total, 0.0);
  EXPECT_TRUE(locateMismatches(m, 3.0).empty());
}

TEST(Misfit, LocatesABumpInItsStrainWindow) {
  ObservableSet rec{{"axial_stress", line("axial_stress", 80, 0.061, 0.08, 8e3)}};
  ObservableSet sim{{"axial_stress", line("axial_stress", 80, 0, 0, 0)}};
  MisfitOptions mo;
  auto sc = observableScales(sim, mo);
  auto m = computeMisfit(rec, sim, sc, {"axial_stress"}, mo);
  auto mm = locateMismatches(m, 3.0);
  ASSERT_EQ(mm.size(), 1u);
  EXPECT_EQ(mm[0].observable, "axial_stress");
  EXPECT_GE(mm[0].strainLo, 0.06 - 1e-9);
  EXPECT_LE(mm[0].strainHi, 0.08 + 1e-9);
  EXPECT_LT(mm[0].meanResidual, 0);  // model lower than recorded
}

TEST(Misfit, TrainingAndHeldOutSubsetsPartitionThePoints) {
  ObservableSet rec{{"axial_stress", line("axial_stress", 80, 0, 0, 0)}};
  ObservableSet sim{{"axial_stress", line("axial_stress", 80, 0, 1, 1e4)}};
  MisfitOptions tr, ho, all;
  tr.strainMax = 0.05;
  ho.strainMin = 0.05;
  auto sc = observableScales(rec, all);
  auto a = computeMisfit(rec, sim, sc, {"axial_stress"}, tr);
  auto b = computeMisfit(rec, sim, sc, {"axial_stress"}, ho);
  auto c = computeMisfit(rec, sim, sc, {"axial_stress"}, all);
  EXPECT_EQ(a.per["axial_stress"].n + b.per["axial_stress"].n, 80);
  EXPECT_NEAR(a.per["axial_stress"].rss + b.per["axial_stress"].rss, c.per["axial_stress"].rss, 1e-9 * c.per["axial_stress"].rss);
}
