#include <gtest/gtest.h>

#include <cmath>

#include "grainlab/diagnose/observables.h"
#include "synthetic.h"

using namespace grainlab::diagnose;

TEST(Observables, AffineDisplacementGivesMinusHeightFraction) {
  Recording t = synth::oedometerTemplate(400);
  t.load = grainlab::Table({"axial_strain", "top_force", "bottom_force"});
  for (int i = 1; i <= 10; ++i) t.load.addRow({0.008 * i, 1.0 * i, 0.8 * i});
  for (std::size_t k = 1; k < t.scans.size(); ++k)
    for (std::size_t g = 0; g < t.scans[k].grains.size(); ++g)
      t.scans[k].grains[g].z = t.scans[0].grains[g].z * (1 - t.scans[k].axialStrain);
  ObservableSet o = extractObservables(t);
  ASSERT_TRUE(o.count("uz_by_height"));
  const Observable& u = o["uz_by_height"];
  // the bin mean of -z0/H equals minus the mean height fraction of its grains (≈ bin centre)
  for (std::size_t i = 0; i < u.y.size(); ++i) EXPECT_NEAR(u.y[i], -u.x[i], 0.05);
  ASSERT_TRUE(o.count("force_ratio"));
  for (double r : o["force_ratio"].y) EXPECT_NEAR(r, 0.8, 1e-12);
  EXPECT_FALSE(o.count("rotation_mean"));  // no orientations in the scans
}

TEST(Observables, RotationAngleOfQuaternion) {
  EXPECT_NEAR(rotationAngle(1, 0, 0, 0), 0.0, 1e-12);
  double a = 0.3;
  EXPECT_NEAR(rotationAngle(std::cos(a / 2), std::sin(a / 2), 0, 0), a, 1e-9);
  EXPECT_NEAR(rotationAngle(-std::cos(a / 2), -std::sin(a / 2), 0, 0), a, 1e-9);  // q and -q
}

TEST(Observables, SimulationAlignedOnTheRecordingMask) {
  Recording t = synth::oedometerTemplate();
  Recording rec = synth::makeRecording(t, synth::baselineTruth(), 0.01);
  Recording sim = synth::makeRecording(t, synth::baselineTruth(4e4), 0.0);
  ObservableSet a = extractObservables(rec), b = extractObservables(sim, {}, &rec);
  for (auto& [n, o] : a) {
    ASSERT_TRUE(b.count(n)) << n;
    EXPECT_EQ(o.y.size(), b[n].y.size()) << n;
  }
}
