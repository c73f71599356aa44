/// @file misfit.h
/// @brief Residual scores per observable, per strain window and per region, and the location of
/// mismatches (residuals the calibrated model cannot remove).
///
/// Each observable o gets a fixed scale s_o from the recording alone:
///   s_o = max(noise_o, f_rel · RMS(y_o), abs floor),  noise_o = sqrt(mean(Δ²y)² / 6)
/// (white-noise estimate from second differences of consecutive samples). Normalised residual
/// r_i = (sim_i − rec_i)/s_o; misfit_o = mean r_i²; total = mean over compared observables.
/// Severity of a window/region = RMS r over its points; a mismatch is severity > threshold.
#pragma once
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "grainlab/diagnose/observables.h"

namespace grainlab::diagnose {

struct MisfitOptions {
  double relFloor = 0.03;      ///< model-form tolerance as fraction of the observable's RMS
  int strainWindows = 4;       ///< equal strain windows over the recorded range for curves
  double strainMax = 1e300;    ///< use only points with strain <= strainMax (training subset)
  double strainMin = -1e300;   ///< use only points with strain >  strainMin (held-out subset)
};

/// Fixed per-observable scales from the recording.
std::map<std::string, double> observableScales(const ObservableSet& rec, const MisfitOptions& opt);

struct WindowScore {
  std::string where;          ///< region, or "whole specimen" for curves
  double strainLo = 0, strainHi = 0;
  double severity = 0;        ///< RMS normalised residual
  double meanResidual = 0;    ///< signed mean (sim − rec)/s
  int n = 0;
};

struct ObservableScore {
  std::string name;
  int n = 0;
  double scale = 1;
  double misfit = 0;          ///< mean r^2
  double rss = 0;             ///< sum r^2
  double lag1 = 0;            ///< lag-1 autocorrelation of r (for the effective sample size)
  std::vector<double> residual;  ///< normalised, point by point (0 where not used)
  std::vector<char> used;
  std::vector<WindowScore> windows;
};

struct MisfitResult {
  double total = 0;           ///< mean over observables of misfit_o
  std::map<std::string, ObservableScore> per;
  /// Stacked weighted residual vector r_i/sqrt(n_o) (for Gauss–Newton), fixed order.
  std::vector<double> stacked() const;
};

/// Compares sim against rec on the observables in `use` (must exist in both and align).
MisfitResult computeMisfit(const ObservableSet& rec, const ObservableSet& sim,
                           const std::map<std::string, double>& scales, const std::set<std::string>& use,
                           const MisfitOptions& opt);

struct Mismatch {
  std::string observable;
  std::string where;
  double strainLo = 0, strainHi = 0;
  double severity = 0;
  double meanResidual = 0;
};

/// Windows/regions whose severity exceeds `threshold`, most severe first; adjacent windows of the
/// same observable and region are merged into one strain range.
std::vector<Mismatch> locateMismatches(const MisfitResult& m, double threshold);

}  // namespace grainlab::diagnose
