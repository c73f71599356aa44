/// @file weibull.h
/// @brief Single-particle tensile strength σ = F/d² (Jaeger 1967) and the Weibull fit of the survival
/// probability Ps(σ) = exp(-(σ/σ0)^m) (seed ch. 6).
///
/// Strengths are sorted ascending; the i-th (1-based) of n gets the median-rank survival probability
/// Ps_i = 1 - (i - 0.3)/(n + 0.4) (Bernard's approximation). A least-squares line through
/// (x, y) = (ln σ_i, ln ln(1/Ps_i)) gives slope m and intercept -m ln σ0; R² is that line's
/// coefficient of determination.
#pragma once
#include <vector>

namespace grainlab::dem {

/// σ = F / d² (Pa) from the failure force F (N) and the initial particle diameter d (m).
double tensileStrength(double failureForce, double diameter);

struct WeibullFit {
  double sigma0 = 0;    ///< Pa, characteristic strength (37 % survival)
  double modulus = 0;   ///< m
  double r2 = 0;        ///< coefficient of determination of the linearised fit
  std::size_t n = 0;
  std::vector<double> sortedStrength;  ///< ascending, Pa
  std::vector<double> survival;        ///< median-rank Ps for each sortedStrength
};

/// Fits σ0 and m. Throws Value error for fewer than 3 samples, non-positive or non-finite strengths, and
/// Numerical error when all strengths are equal.
WeibullFit fitWeibull(const std::vector<double>& strengths);

/// Ps(σ) = exp(-(σ/σ0)^m).
double weibullSurvival(double sigma, double sigma0, double modulus);

}  // namespace grainlab::dem
