// Tests of σ = F/d² and the Weibull fit (dem/weibull.h).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grainlab/core/error.h"
#include "grainlab/dem/weibull.h"

using namespace grainlab;
using namespace grainlab::dem;

TEST(Weibull, TensileStrength) {
  EXPECT_DOUBLE_EQ(tensileStrength(49.0, 0.7e-3), 49.0 / (0.49e-6));
  EXPECT_THROW(tensileStrength(1.0, 0.0), Error);
  EXPECT_THROW(tensileStrength(-1.0, 1e-3), Error);
  EXPECT_THROW(tensileStrength(NAN, 1e-3), Error);
}

TEST(Weibull, ExactQuantilesGivePerfectFit) {
  // strengths placed exactly at the median-rank quantiles of Ps = exp(-(σ/σ0)^m)
  const double s0 = 131.5e6, m = 3.2;
  const int n = 40;
  std::vector<double> s;
  for (int i = 1; i <= n; ++i) {
    double ps = 1.0 - (i - 0.3) / (n + 0.4);
    s.push_back(s0 * std::pow(std::log(1.0 / ps), 1.0 / m));
  }
  std::shuffle(s.begin(), s.end(), std::mt19937(3));
  WeibullFit f = fitWeibull(s);
  EXPECT_NEAR(f.sigma0 / s0, 1.0, 1e-10);
  EXPECT_NEAR(f.modulus, m, 1e-10);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
  EXPECT_EQ(f.n, 40u);
  EXPECT_TRUE(std::is_sorted(f.sortedStrength.begin(), f.sortedStrength.end()));
  EXPECT_NEAR(weibullSurvival(s0, s0, m), std::exp(-1.0), 1e-15);
}

TEST(Weibull, RandomSamplesRecoverParameters) {
  // 2000 draws from a Weibull distribution: estimates within a few percent
  std::mt19937_64 rng(42);
  std::weibull_distribution<double> dist(5.0, 100e6);  // shape m, scale σ0
  std::vector<double> s(2000);
  for (auto& v : s) v = dist(rng);
  WeibullFit f = fitWeibull(s);
  EXPECT_NEAR(f.sigma0 / 100e6, 1.0, 0.02);
  EXPECT_NEAR(f.modulus / 5.0, 1.0, 0.08);
  EXPECT_GT(f.r2, 0.97);
}

TEST(Weibull, BadInput) {
  EXPECT_THROW(fitWeibull({1.0, 2.0}), Error);
  EXPECT_THROW(fitWeibull({1.0, -2.0, 3.0}), Error);
  EXPECT_THROW(fitWeibull({1.0, NAN, 3.0}), Error);
  try {
    fitWeibull({5.0, 5.0, 5.0});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Numerical);
  }
}
