/// @file optimiser.h
/// @brief Bounded Nelder–Mead (Nelder & Mead 1965, Lagarias et al. 1998 coefficients 1, 2, ½, ½)
/// in a box-normalised space, evaluating the four trial points of a step in parallel, with
/// restarts; and a Gauss–Newton (Laplace) covariance from a finite-difference Jacobian.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace grainlab::diagnose {

struct Bound { double lo, hi; bool logScale; };

struct NelderMeadOptions {
  int maxEvaluations = 400;
  double xTol = 1e-4;     ///< simplex size in normalised coordinates
  double fTol = 1e-7;     ///< relative spread of simplex values
  int restarts = 1;       ///< restarts from the best point with a fresh simplex
  double initialStep = 0.15;
};

struct OptimResult {
  std::vector<double> x;
  double f = 0;
  int evaluations = 0;
  bool converged = false;
};

/// Batch objective: evaluates several points (physical coordinates), may run them in parallel.
using BatchObjective = std::function<std::vector<double>(const std::vector<std::vector<double>>&)>;

/// Minimises f within the bounds from x0. Coordinates are mapped to u ∈ [0,1] (log for logScale),
/// u is clamped to the box.
OptimResult nelderMead(const BatchObjective& f, const std::vector<double>& x0, const std::vector<Bound>& bounds,
                       const NelderMeadOptions& opt = {});

/// Residual function for Gauss–Newton: physical parameters -> stacked residual vector.
using BatchResidual = std::function<std::vector<std::vector<double>>(const std::vector<std::vector<double>>&)>;

struct Covariance {
  std::vector<double> sigma;                 ///< 1-σ uncertainty per parameter (physical units)
  std::vector<std::vector<double>> cov;      ///< covariance (physical units)
  std::vector<std::vector<double>> jacobian; ///< d r / d x (physical units), rows = residuals
  bool ok = false;
  double conditionNumber = 0;
};

/// Laplace approximation at the optimum x: cov = s² (JᵀJ)⁻¹ with s² = |r|²/(m − k) and J by central
/// differences (relative step h in normalised coordinates). Parameters whose column is zero get
/// infinite σ (not identifiable from these observables).
Covariance gaussNewtonCovariance(const BatchResidual& r, const std::vector<double>& x, const std::vector<Bound>& bounds,
                                 double h = 1e-3);

}  // namespace grainlab::diagnose
