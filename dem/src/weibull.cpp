#include "grainlab/dem/weibull.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "grainlab/core/error.h"

namespace grainlab::dem {

double tensileStrength(double force, double d) {
  requireFinite(force, "failure_force");
  requireFinite(d, "diameter");
  if (!(d > 0)) throwValue({}, "diameter", fmt::format("{}", d), "must be positive", "> 0 m");
  if (force < 0) throwValue({}, "failure_force", fmt::format("{}", force), "must not be negative", ">= 0 N");
  return force / (d * d);
}

double weibullSurvival(double sigma, double sigma0, double m) {
  if (sigma <= 0) return 1.0;
  return std::exp(-std::pow(sigma / sigma0, m));
}

WeibullFit fitWeibull(const std::vector<double>& strengths) {
  if (strengths.size() < 3)
    throwValue({}, "strengths", std::to_string(strengths.size()), "too few samples for a Weibull fit", ">= 3 samples");
  for (std::size_t i = 0; i < strengths.size(); ++i)
    if (!std::isfinite(strengths[i]) || !(strengths[i] > 0))
      throwValue({}, fmt::format("strengths[{}]", i), fmt::format("{}", strengths[i]), "strength must be positive and finite", "> 0 Pa");
  WeibullFit f;
  f.n = strengths.size();
  f.sortedStrength = strengths;
  std::sort(f.sortedStrength.begin(), f.sortedStrength.end());
  if (f.sortedStrength.front() == f.sortedStrength.back())
    throw Error(Error::Info{ErrorKind::Numerical, {}, "strengths", fmt::format("{}", f.sortedStrength.front()),
                            "all strengths equal: the Weibull modulus is undefined", "scattered strengths"});
  const double n = static_cast<double>(f.n);
  std::vector<double> x(f.n), y(f.n);
  f.survival.resize(f.n);
  for (std::size_t i = 0; i < f.n; ++i) {
    double F = (static_cast<double>(i + 1) - 0.3) / (n + 0.4);
    f.survival[i] = 1.0 - F;
    x[i] = std::log(f.sortedStrength[i]);
    y[i] = std::log(std::log(1.0 / f.survival[i]));
  }
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < f.n; ++i) { mx += x[i]; my += y[i]; }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < f.n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
    syy += (y[i] - my) * (y[i] - my);
  }
  f.modulus = sxy / sxx;
  double intercept = my - f.modulus * mx;
  f.sigma0 = std::exp(-intercept / f.modulus);
  f.r2 = syy > 0 ? (sxy * sxy) / (sxx * syy) : 1.0;
  return f;
}

}  // namespace grainlab::dem
