#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grainlab/diagnose/optimiser.h"

using namespace grainlab::diagnose;

TEST(NelderMead, FindsRosenbrockMinimumInsideBounds) {
  BatchObjective f = [](const std::vector<std::vector<double>>& xs) {
    std::vector<double> v;
    for (auto& x : xs) v.push_back(100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2));
    return v;
  };
  NelderMeadOptions o;
  o.maxEvaluations = 4000;
  o.xTol = 1e-7;
  o.fTol = 1e-14;
  o.restarts = 2;
  auto r = nelderMead(f, {-1.0, 2.0}, {{-2, 2, false}, {-1, 3, false}}, o);
  EXPECT_NEAR(r.x[0], 1.0, 2e-3);
  EXPECT_NEAR(r.x[1], 1.0, 4e-3);
}

TEST(NelderMead, RespectsBoundsAndLogScale) {
  BatchObjective f = [](const std::vector<std::vector<double>>& xs) {
    std::vector<double> v;
    for (auto& x : xs) v.push_back(std::pow(std::log10(x[0]) - 7.0, 2));  // minimum outside: 1e7 > hi
    return v;
  };
  auto r = nelderMead(f, {1e3}, {{1e2, 1e6, true}});
  EXPECT_LE(r.x[0], 1e6 * (1 + 1e-12));
  EXPECT_GT(r.x[0], 0.9e6);
}

TEST(GaussNewton, CovarianceOfLinearFitMatchesTheory) {
  // y = a x + b + noise(σ): cov = σ² (XᵀX)⁻¹ (σ² estimated from the residuals)
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 0.1);
  std::vector<double> xs, ys;
  for (int i = 0; i < 50; ++i) xs.push_back(i / 49.0), ys.push_back(2.0 * xs.back() + 1.0 + n(rng));
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int i = 0; i < 50; ++i) sx += xs[i], sy += ys[i], sxx += xs[i] * xs[i], sxy += xs[i] * ys[i];
  double det = 50 * sxx - sx * sx;
  double a = (50 * sxy - sx * sy) / det, b = (sy - a * sx) / 50;
  double rss = 0;
  for (int i = 0; i < 50; ++i) rss += std::pow(ys[i] - a * xs[i] - b, 2);
  double s2 = rss / 48;
  double varA = s2 * 50 / det, varB = s2 * sxx / det;
  BatchResidual r = [&](const std::vector<std::vector<double>>& ps) {
    std::vector<std::vector<double>> out;
    for (auto& p : ps) {
      std::vector<double> v;
      for (int i = 0; i < 50; ++i) v.push_back(p[0] * xs[i] + p[1] - ys[i]);
      out.push_back(v);
    }
    return out;
  };
  auto c = gaussNewtonCovariance(r, {a, b}, {{0, 5, false}, {-5, 5, false}});
  ASSERT_TRUE(c.ok);
  EXPECT_NEAR(c.sigma[0], std::sqrt(varA), 1e-6 * std::sqrt(varA) + 1e-9);
  EXPECT_NEAR(c.sigma[1], std::sqrt(varB), 1e-6 * std::sqrt(varB) + 1e-9);
}

TEST(GaussNewton, UnidentifiableParameterHasInfiniteSigma) {
  BatchResidual r = [](const std::vector<std::vector<double>>& ps) {
    std::vector<std::vector<double>> out;
    for (auto& p : ps) out.push_back({p[0] - 1.0, 2 * (p[0] - 1.0) + 0.1});  // p[1] has no effect
    return out;
  };
  auto c = gaussNewtonCovariance(r, {1.0, 0.3}, {{0, 2, false}, {0, 1, false}});
  EXPECT_TRUE(std::isfinite(c.sigma[0]));
  EXPECT_TRUE(std::isinf(c.sigma[1]));
}
