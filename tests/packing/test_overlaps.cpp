#include <gtest/gtest.h>

#include "grainlab/packing/bonds.h"
#include "grainlab/packing/hcp.h"
#include "grainlab/packing/shape.h"
#include "grainlab/packing/specimen.h"

using namespace grainlab;
using namespace grainlab::packing;

namespace {
double maxCrossOverlap(const std::vector<Agglomerate>& a) {
  double m = 0;
  for (std::size_t g = 0; g < a.size(); ++g)
    for (std::size_t h = g + 1; h < a.size(); ++h)
      for (std::size_t i = 0; i < a[g].size(); ++i)
        for (std::size_t j = 0; j < a[h].size(); ++j) {
          double ri = a[g].radii[i], rj = a[h].radii[j];
          m = std::max(m, (ri + rj - (a[g].centers[i] - a[h].centers[j]).norm()) / std::min(ri, rj));
        }
  return m;
}
}  // namespace

TEST(ResolveOverlaps, TouchingGrainsEndWithoutOverlapAndConnected) {
  HcpOptions o;
  o.radius = 0.1;
  // two unit spheres whose surfaces touch: their hcp fills overlap at the contact
  std::vector<Agglomerate> aggs = {packHcp(sphereShape(1.0, Vec3(0, 0, 0)), o), packHcp(sphereShape(1.0, Vec3(1.98, 0, 0)), o)};
  const std::size_t before = aggs[0].size() + aggs[1].size();
  ASSERT_GT(maxCrossOverlap(aggs), 0.1);
  OverlapReport rep = resolveOverlaps(aggs, 0.01);
  EXPECT_GT(rep.spheresRemoved, 0u);
  EXPECT_LT(rep.spheresRemoved, before / 10);  // only boundary spheres at the contact go
  EXPECT_LE(maxCrossOverlap(aggs), 0.01 + 1e-12);
  EXPECT_NEAR(rep.maxOverlapAfter, maxCrossOverlap(aggs), 1e-12);
  EXPECT_GT(rep.maxOverlapBefore, 0.1);
  for (auto& a : aggs) {
    std::vector<int> comp;
    EXPECT_EQ(bondComponents(a.size(), a.bonds, comp), 1);
    for (const auto& b : a.bonds) {
      EXPECT_LT(static_cast<std::size_t>(b.i), a.size());
      EXPECT_LT(static_cast<std::size_t>(b.j), a.size());
    }
    EXPECT_EQ(a.fidelity.sphereCount, a.size());
  }
}

TEST(ResolveOverlaps, SeparatedGrainsUntouchedAndBadToleranceRejected) {
  HcpOptions o;
  o.radius = 0.1;
  std::vector<Agglomerate> aggs = {packHcp(sphereShape(1.0, Vec3(0, 0, 0)), o), packHcp(sphereShape(1.0, Vec3(3, 0, 0)), o)};
  auto n0 = aggs[0].size();
  OverlapReport rep = resolveOverlaps(aggs, 0.01);
  EXPECT_EQ(rep.spheresRemoved, 0u);
  EXPECT_EQ(aggs[0].size(), n0);
  EXPECT_THROW(resolveOverlaps(aggs, -1.0), Error);
  std::vector<Agglomerate> none;
  EXPECT_EQ(resolveOverlaps(none).spheresRemoved, 0u);
}
