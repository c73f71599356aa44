// Per-agglomerate bond strengths for the seed's Table 6.1 study: correlateShearStrengths (one draw for
// the tensile and the shear strength of an agglomerate, seed ch. 6 "both values were assumed equal").
#include <gtest/gtest.h>

#include <cmath>

#include "grainlab/dem/bonds.h"
#include "grainlab/dem/particles.h"
#include "grainlab/dem/single_particle.h"

using namespace grainlab;
using namespace grainlab::dem;

namespace {
Bonds chainOfAgglomerates(Particles& p, int aggs, int perAgg) {
  Bonds b;
  for (int a = 0; a < aggs; ++a)
    for (int k = 0; k < perAgg; ++k) {
      SphereSpec s;
      s.position = Vec3(2.0 * (a * perAgg + k), 0, 0);
      s.radius = 1.0;
      s.agglomerate = a;
      p.add(s);
    }
  for (int a = 0; a < aggs; ++a)
    for (int k = 0; k + 1 < perAgg; ++k) {
      BondSpec s;
      s.i = a * perAgg + k;
      s.j = s.i + 1;
      s.agglomerate = a;
      b.add(s, p);
    }
  return b;
}
}  // namespace

TEST(SeedStrengths, CorrelatedShearStrengthUsesTheTensileDraw) {
  Particles p;
  Bonds b = chainOfAgglomerates(p, 200, 3);
  assignAgglomerateStrengths(b, 475e6, 150e6, 475e6, 150e6, 7);
  // independent draws: tensile and shear strengths of an agglomerate differ
  int differ = 0;
  for (std::size_t k = 0; k < b.size(); ++k) differ += std::abs(b.sigmaC[k] - b.tauC[k]) > 1e3;
  EXPECT_GT(differ, static_cast<int>(b.size()) / 2);
  correlateShearStrengths(b, 475e6, 150e6, 475e6, 150e6);
  for (std::size_t k = 0; k < b.size(); ++k) EXPECT_NEAR(b.tauC[k], b.sigmaC[k], 1e-3) << k;
  // other means and spreads: the same z
  correlateShearStrengths(b, 475e6, 150e6, 300e6, 50e6);
  double sum = 0;
  for (std::size_t k = 0; k < b.size(); ++k) {
    const double z = (b.sigmaC[k] - 475e6) / 150e6;
    EXPECT_NEAR(b.tauC[k], 300e6 + 50e6 * z, 1e-3);
    sum += z;
  }
  EXPECT_LT(std::abs(sum / b.size()), 0.2);  // the draws are standard normal (200 agglomerates)
  // one strength per agglomerate
  for (std::size_t k = 0; k + 1 < b.size(); ++k)
    if (b.agglomerate[k] == b.agglomerate[k + 1]) {
      EXPECT_EQ(b.tauC[k], b.tauC[k + 1]);
    }
}
