// removeSubSphereOverlaps (overlap_removal.h): the one overlap policy (per sphere) and the uniform
// scaling kept for comparison.
#include <gtest/gtest.h>

#include <cmath>

#include "grainlab/packing/overlap_removal.h"
#include "grainlab/packing/random_packing.h"
#include "grainlab/packing/shape.h"

using namespace grainlab;
using namespace grainlab::packing;

namespace {
/// Spheres 0-1 overlap by 10 % of their radius sum, 1-2 just touch, 3 is apart.
Agglomerate chain() {
  Agglomerate a;
  a.centers = {Vec3(0, 0, 0), Vec3(1.8, 0, 0), Vec3(3.8, 0, 0), Vec3(10, 0, 0)};
  a.radii = {1.0, 1.0, 1.0, 1.0};
  return a;
}
double minGapOverSum(const Agglomerate& a) {
  double g = 1e300;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      const double s = a.radii[i] + a.radii[j];
      g = std::min(g, ((a.centers[i] - a.centers[j]).norm() - s) / s);
    }
  return g;
}
}  // namespace

TEST(OverlapRemoval, PerSphereTouchesTheWorstPairAndKeepsTheOthers) {
  Agglomerate a = chain();
  const double worst = removeSubSphereOverlaps(a);  // PerSphere is the default
  EXPECT_NEAR(worst, 0.1, 1e-12);
  EXPECT_NEAR(a.radii[0], 0.9, 1e-12);
  EXPECT_NEAR(a.radii[1], 0.9, 1e-12);
  EXPECT_NEAR(a.radii[2], 1.0, 1e-12);  // touching, not overlapping: unchanged
  EXPECT_NEAR(a.radii[3], 1.0, 1e-12);
  EXPECT_NEAR((a.centers[1] - a.centers[0]).norm(), a.radii[0] + a.radii[1], 1e-12);
  EXPECT_GE(minGapOverSum(a), -1e-12);
}

TEST(OverlapRemoval, UniformScalesEverySphere) {
  Agglomerate a = chain();
  const double worst = removeSubSphereOverlaps(a, OverlapRemoval::Uniform);
  EXPECT_NEAR(worst, 0.1, 1e-8);
  for (double r : a.radii) EXPECT_NEAR(r, 0.9, 1e-8);
  EXPECT_GE(minGapOverSum(a), -1e-12);
}

TEST(OverlapRemoval, RandomPackingEndsOverlapFreeWithFewerGapsThanUniform) {
  RandomPackingOptions o;
  o.rmin = 0.045e-3;
  o.rmax = 1.2 * o.rmin;
  o.seed = 5;
  const Agglomerate a0 = packRandom(sphereShape(0.3e-3), o);
  ASSERT_GT(a0.size(), 50u);
  ASSERT_LT(minGapOverSum(a0), 0.0) << "the packing should leave residual overlaps to remove";
  Agglomerate ps = a0, un = a0;
  removeSubSphereOverlaps(ps);
  removeSubSphereOverlaps(un, OverlapRemoval::Uniform);
  EXPECT_GE(minGapOverSum(ps), -1e-12);
  EXPECT_GE(minGapOverSum(un), -1e-12);
  // bonded pairs left within 0.1 % of touching: per sphere keeps many more in contact
  auto touching = [&](const Agglomerate& a) {
    int n = 0;
    for (const Bond& b : a.bonds) {
      const double s = a.radii[b.i] + a.radii[b.j];
      if ((a.centers[b.i] - a.centers[b.j]).norm() - s <= 1e-3 * s) ++n;
    }
    return n;
  };
  EXPECT_GT(touching(ps), 2 * touching(un)) << "per sphere " << touching(ps) << " uniform " << touching(un);
  EXPECT_EQ(ps.bonds.size(), a0.bonds.size());
}
