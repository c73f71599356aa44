// closeBondGaps (bond_closure.h): every bonded pair ends touching, no unbonded overlap, radii unchanged;
// on a random BPM packing the per-sphere overlap removal alone leaves gaps at most bonds, the closure does not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "grainlab/core/error.h"
#include "grainlab/packing/bond_closure.h"
#include "grainlab/packing/overlap_removal.h"
#include "grainlab/packing/random_packing.h"
#include "grainlab/packing/shape.h"

using namespace grainlab;
using namespace grainlab::packing;

namespace {
double gapOverMinR(const Agglomerate& a, int i, int j) {
  return ((a.centers[i] - a.centers[j]).norm() - a.radii[i] - a.radii[j]) / std::min(a.radii[i], a.radii[j]);
}
double medianBondGap(const Agglomerate& a) {
  std::vector<double> g;
  for (const Bond& b : a.bonds) g.push_back(gapOverMinR(a, b.i, b.j));
  std::nth_element(g.begin(), g.begin() + g.size() / 2, g.end());
  return g[g.size() / 2];
}
}  // namespace

TEST(BondClosure, BondedPairsTouchUnbondedPairsDoNotOverlap) {
  Agglomerate a;
  // 0-1 bonded with a gap of 0.05, 1-2 bonded overlapping by 0.04, 3 unbonded and overlapping 2 by 0.02,
  // 4 bonded to 0 across a gap of 0.5 (> maxGap: a connectivity bridge, left alone)
  a.centers = {Vec3(0, 0, 0), Vec3(2.05, 0, 0), Vec3(4.01, 0, 0), Vec3(4.01, 1.98, 0), Vec3(-2.5, 0, 0)};
  a.radii = {1.0, 1.0, 1.0, 1.0, 1.0};
  a.bonds = {{0, 1, 1.0}, {1, 2, 1.0}, {0, 4, 1.0}};
  const std::vector<double> r0 = a.radii;
  const BondClosureReport rep = closeBondGaps(a);
  EXPECT_TRUE(rep.converged);
  EXPECT_EQ(rep.bondsClosed, 2u);
  EXPECT_GT(rep.sweeps, 0);
  EXPECT_LT(std::abs(gapOverMinR(a, 0, 1)), 1e-4);
  EXPECT_LT(std::abs(gapOverMinR(a, 1, 2)), 1e-4);
  EXPECT_GT(gapOverMinR(a, 2, 3), -1e-4);
  EXPECT_GT(gapOverMinR(a, 0, 4), 0.3);  // the bridge keeps (most of) its gap
  EXPECT_EQ(a.radii, r0);
  EXPECT_LT(rep.maxDisplacement, 0.1);
  EXPECT_LT(rep.maxBondError, 1e-4);
  EXPECT_LT(rep.maxOverlap, 1e-4);

  Agglomerate bad = a;
  BondClosureOptions o;
  o.tolerance = 0;
  EXPECT_THROW(closeBondGaps(bad, o), Error);
  o = {};
  o.maxSweeps = 0;
  EXPECT_THROW(closeBondGaps(bad, o), Error);
  o = {};
  o.maxGap = -1;
  EXPECT_THROW(closeBondGaps(bad, o), Error);
}

TEST(BondClosure, RandomPackingBondsEndAtContacts) {
  RandomPackingOptions ro;
  ro.rmin = 0.04e-3;
  ro.rmax = 1.2 * ro.rmin;
  ro.countRule = RandomCountRule::MinRadius;
  ro.seed = 3;
  const Agglomerate a0 = packRandom(sphereShape(0.15e-3), ro);
  ASSERT_GT(a0.bonds.size(), 30u);
  // the overlap removal alone: most bonded pairs end with a gap (no contact under compression)
  Agglomerate b = a0;
  removeSubSphereOverlaps(b);
  EXPECT_GT(medianBondGap(b), 2e-3);
  // closure, then the same overlap removal: the bonded pairs touch
  Agglomerate c = a0;
  const BondClosureReport rep = closeBondGaps(c);
  EXPECT_TRUE(rep.converged);
  EXPECT_LT(rep.maxDisplacement, 0.2);
  removeSubSphereOverlaps(c);
  std::size_t open = 0, closed = 0;
  for (const Bond& bd : c.bonds) {
    const double g0 = gapOverMinR(a0, bd.i, bd.j);
    if (g0 > BondClosureOptions{}.maxGap) continue;
    ++closed;
    const double g = gapOverMinR(c, bd.i, bd.j);
    EXPECT_GT(g, -1e-9);  // no overlap left
    open += g > 1e-3;
  }
  EXPECT_EQ(closed, rep.bondsClosed);
  EXPECT_EQ(open, 0u);
  EXPECT_EQ(c.radii.size(), a0.radii.size());
}
