/// @file load_series.h
/// @brief Load series: per grain, applied load F vs lattice strain eps_zz, linear fit with R^2 (seed Table 3.1).
///
/// The seed's fit function is F = k eps_zz through the origin (eps in percent, k in N per %), least squares
/// k = sum(F eps) / sum(eps^2), and R^2 = 1 - SSR / sum(F^2) (uncentred, the coefficient of determination of
/// a regression through the origin). This reproduces Table 3.1 (333.9, 416.5, 340.4, 357.1, 366.4 N/% and
/// R^2 0.993-0.999). An ordinary fit with intercept (centred R^2) is also provided.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace grainlab::xrd {

struct LinearFit {
  double slope = 0;       ///< dF/d eps (units of y per unit of x)
  double intercept = 0;   ///< 0 for the through-origin fit
  double r2 = 0;
  int n = 0;
  bool throughOrigin = true;
};
/// y = k x through the origin (seed Table 3.1). Throws Value error if n < 2, NaN, or all x = 0.
LinearFit fitThroughOrigin(const std::vector<double>& x, const std::vector<double>& y);
/// y = a + k x, centred R^2. Throws Value error if n < 3 or x constant.
LinearFit fitWithIntercept(const std::vector<double>& x, const std::vector<double>& y);

/// One grain's load series: loads (N) and the six strain components (percent, seed order exx..eyz).
struct LoadSeries {
  std::string test, particle;
  std::vector<double> load;
  std::vector<std::array<double, 6>> strainPct;
};
/// Reads the seed's table layout: columns test,particle,load_N,exx_pct,eyy_pct,ezz_pct,exy_pct,exz_pct,eyz_pct
/// (test and particle are text). Errors name file, line and column.
std::vector<LoadSeries> readLoadSeriesCsv(const std::string& path);
/// F = k eps_zz fit of a series (component 2 = ezz by default).
LinearFit fitLoadSeries(const LoadSeries& s, int component = 2);

}  // namespace grainlab::xrd
