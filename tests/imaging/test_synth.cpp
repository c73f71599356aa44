// Tests for grainlab/imaging/synth.h: phantom geometry, determinism, truth consistency, speed.
#include <gtest/gtest.h>

#include <ctime>
#include <cmath>
#include <map>

#include "grainlab/core/error.h"
#include "grainlab/imaging/synth.h"

using namespace grainlab;
using namespace grainlab::imaging;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(Synth, DemoSizeIsFastAndConsistent) {
  SynthOptions o;  // demo defaults: 30 grains, radius 8..12 voxels, cylinder
  o.shape = GrainShape::Mixed;
  // CPU time (all threads): the shared test machine's load must not decide the result
  std::clock_t c0 = std::clock();
  SynthResult r = synthesizePacking(o);
  double secs = double(std::clock() - c0) / CLOCKS_PER_SEC;
  EXPECT_LT(secs, 2.0);
  ASSERT_EQ(r.scan0.grains.size(), 30u);
  EXPECT_GT(r.solidFraction, 0.35);
  EXPECT_LT(r.solidFraction, 0.75);
  const double h = o.voxelSize, h3 = h * h * h;
  std::map<int, std::int64_t> counts;
  for (auto l : r.scan0.labels.values()) if (l) counts[l]++;
  for (const auto& g : r.scan0.grains) {
    EXPECT_GE(g.equivalentRadius, 8.0 * h * 0.999);
    EXPECT_LE(g.equivalentRadius, 12.0 * h * 1.001);
    // rasterised partial-volume sum matches the analytic volume (grains are inside the volume)
    if (!g.touchesBoundary) {
      EXPECT_NEAR(g.voxelVolume / g.volume, 1.0, 0.01) << "grain " << g.id;
      EXPECT_NEAR(counts[g.id] * h3 / g.volume, 1.0, 0.05) << "grain " << g.id;
      EXPECT_LT((g.centroid - g.centre).norm(), 0.15 * h) << "grain " << g.id;
    }
    // inside the cylinder
    Vec3 d = g.centre - r.cylinderAxisPoint;
    EXPECT_LT(std::hypot(d.x(), d.y()), r.cylinderRadius);
  }
  // packed touching: most grains have a neighbour within 0.5 voxel
  std::map<int, int> coord;
  for (const auto& c : r.contacts) {
    if (c.gap <= 0.5 * h) { coord[c.a]++; coord[c.b]++; }
    EXPECT_GT(c.gap, -0.5 * h) << "overlap " << c.a << "-" << c.b;
    EXPECT_NEAR(c.normal.norm(), 1.0, 1e-9);
  }
  EXPECT_GE(coord.size(), 27u);
  // grey contrast
  double gsum = 0, bsum = 0;
  std::int64_t gn = 0, bn = 0;
  for (std::size_t n = 0; n < r.scan0.grey.size(); ++n) {
    if (r.scan0.labels[n]) { gsum += r.scan0.grey[n]; ++gn; } else { bsum += r.scan0.grey[n]; ++bn; }
  }
  EXPECT_GT(gsum / gn - bsum / bn, 0.7);
}

TEST(Synth, SphereVolumeAndInscribedRadiusClosedForm) {
  SynthOptions o;
  o.grainCount = 6;
  o.radiusMin = 9.0;
  o.radiusMax = 11.0;
  o.snr = 0;
  o.blurSigma = 0;
  o.secondScan = false;
  SynthResult r = synthesizePacking(o);
  for (const auto& g : r.scan0.grains) {
    double rr = g.radii.x();
    EXPECT_NEAR(g.volume, 4.0 / 3.0 * kPi * rr * rr * rr, 1e-12 * g.volume);
    EXPECT_DOUBLE_EQ(g.inscribedRadius, rr);
    EXPECT_NEAR(g.equivalentRadius, rr, 1e-12);
  }
  // no noise, no blur: grey = partial volume in [0,1]
  for (float v : r.scan0.grey.values()) { EXPECT_GE(v, 0.f); EXPECT_LE(v, 1.0f + 1e-6f); }
}

TEST(Synth, DeterministicWithSeed) {
  SynthOptions o;
  o.grainCount = 8;
  o.shape = GrainShape::Blob;
  SynthResult a = synthesizePacking(o), b = synthesizePacking(o);
  ASSERT_EQ(a.scan0.grey.size(), b.scan0.grey.size());
  EXPECT_EQ(a.scan0.grey.values(), b.scan0.grey.values());
  EXPECT_EQ(a.scan1.labels.values(), b.scan1.labels.values());
  o.seed = 2;
  SynthResult c = synthesizePacking(o);
  EXPECT_NE(a.scan0.grains[0].centre, c.scan0.grains[0].centre);
}

TEST(Synth, SecondScanMotionsAndSplit) {
  SynthOptions o;
  o.grainCount = 12;
  o.shape = GrainShape::Ellipsoid;
  o.fragments = 3;
  SynthResult r = synthesizePacking(o);
  const double h = o.voxelSize;
  ASSERT_EQ(r.motions.size(), r.scan0.grains.size());
  int fractured = 0;
  std::map<int, const SynthGrain*> g1;
  for (const auto& g : r.scan1.grains) g1[g.id] = &g;
  for (std::size_t n = 0; n < r.motions.size(); ++n) {
    const auto& m = r.motions[n];
    EXPECT_LE(m.rotationDeg, o.maxRotationDeg + 1e-9);
    EXPECT_LE(m.translation.norm(), (o.commonTranslation + o.maxTranslation) * h * (1 + 1e-9));
    if (m.fractured) {
      ++fractured;
      ASSERT_EQ(m.fragmentIds.size(), 3u);
      double sum = 0;
      for (double v : m.fragmentVolumes) { EXPECT_GT(v, 0.2 * r.scan0.grains[n].volume); sum += v; }
      EXPECT_NEAR(sum / r.scan0.grains[n].volume, 1.0, 0.02);
      EXPECT_EQ(g1.count(m.id), 0u);
    } else {
      ASSERT_EQ(g1.count(m.id), 1u);
      EXPECT_LT((g1[m.id]->centre - (r.scan0.grains[n].centre + m.translation)).norm(), 1e-9);
    }
  }
  EXPECT_EQ(fractured, 1);
}

TEST(Synth, RejectsBadOptions) {
  SynthOptions o;
  o.radiusMin = 12;
  o.radiusMax = 8;
  EXPECT_THROW(synthesizePacking(o), Error);
  o = SynthOptions();
  o.fragments = 1;
  EXPECT_THROW(synthesizePacking(o), Error);
  o = SynthOptions();
  o.nx = o.ny = 10;
  try {
    synthesizePacking(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Value);
    EXPECT_EQ(e.field(), "dims");
  }
  EXPECT_THROW(parseGrainShape("cube"), Error);
}

TEST(Synth, TruthTableColumns) {
  SynthOptions o;
  o.grainCount = 5;
  o.secondScan = false;
  SynthResult r = synthesizePacking(o);
  Table t = truthTable(r.scan0, r.contacts, 0.5 * o.voxelSize);
  const std::vector<std::string> head{"id", "volume", "equivalent_radius", "x", "y", "z", "inscribed_radius", "coordination_number"};
  for (std::size_t c = 0; c < head.size(); ++c) EXPECT_EQ(t.columns()[c], head[c]);
  EXPECT_EQ(t.rows(), 5u);
}
