#include "grainlab/diagnose/optimiser.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace grainlab::diagnose {

namespace {
double toU(double x, const Bound& b) {
  if (b.logScale) return (std::log(x) - std::log(b.lo)) / (std::log(b.hi) - std::log(b.lo));
  return (x - b.lo) / (b.hi - b.lo);
}
double fromU(double u, const Bound& b) {
  u = std::clamp(u, 0.0, 1.0);
  if (b.logScale) return std::exp(std::log(b.lo) + u * (std::log(b.hi) - std::log(b.lo)));
  return b.lo + u * (b.hi - b.lo);
}
std::vector<double> phys(const std::vector<double>& u, const std::vector<Bound>& b) {
  std::vector<double> x(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) x[i] = fromU(u[i], b[i]);
  return x;
}
}  // namespace

OptimResult nelderMead(const BatchObjective& f, const std::vector<double>& x0, const std::vector<Bound>& bounds,
                       const NelderMeadOptions& opt) {
  const std::size_t n = x0.size();
  OptimResult best;
  best.x = x0;
  if (n == 0) {
    best.f = f({x0}).front();
    best.evaluations = 1;
    best.converged = true;
    return best;
  }
  std::vector<double> u0(n);
  for (std::size_t i = 0; i < n; ++i) u0[i] = std::clamp(toU(x0[i], bounds[i]), 0.0, 1.0);
  int evals = 0;
  auto evalU = [&](const std::vector<std::vector<double>>& us) {
    std::vector<std::vector<double>> xs;
    for (auto& u : us) xs.push_back(phys(u, bounds));
    evals += static_cast<int>(xs.size());
    auto v = f(xs);
    for (double& y : v)
      if (!std::isfinite(y)) y = std::numeric_limits<double>::max();
    return v;
  };
  double bestF = std::numeric_limits<double>::max();
  std::vector<double> bestU = u0;
  for (int restart = 0; restart <= opt.restarts && evals < opt.maxEvaluations; ++restart) {
    std::vector<std::vector<double>> S(n + 1, bestU);
    double step = opt.initialStep / (1 + restart);
    for (std::size_t i = 0; i < n; ++i) S[i + 1][i] += (bestU[i] + step <= 1.0 ? step : -step);
    std::vector<double> F = evalU(S);
    bool conv = false;
    while (evals < opt.maxEvaluations) {
      std::vector<std::size_t> idx(n + 1);
      std::iota(idx.begin(), idx.end(), 0);
      std::sort(idx.begin(), idx.end(), [&](auto a, auto b) { return F[a] < F[b]; });
      std::vector<std::vector<double>> S2;
      std::vector<double> F2;
      for (auto i : idx) S2.push_back(S[i]), F2.push_back(F[i]);
      S = S2, F = F2;
      double size = 0;
      for (std::size_t i = 1; i <= n; ++i)
        for (std::size_t k = 0; k < n; ++k) size = std::max(size, std::abs(S[i][k] - S[0][k]));
      if (size < opt.xTol || std::abs(F[n] - F[0]) <= opt.fTol * (std::abs(F[0]) + 1e-30)) {
        conv = true;
        break;
      }
      std::vector<double> c(n, 0.0);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t k = 0; k < n; ++k) c[k] += S[i][k] / n;
      auto along = [&](double t) {
        std::vector<double> p(n);
        for (std::size_t k = 0; k < n; ++k) p[k] = std::clamp(c[k] + t * (c[k] - S[n][k]), 0.0, 1.0);
        return p;
      };
      // reflection, expansion, outside and inside contraction evaluated together (parallel batch)
      std::vector<std::vector<double>> trial = {along(1.0), along(2.0), along(0.5), along(-0.5)};
      std::vector<double> ft = evalU(trial);
      const double fr = ft[0], fe = ft[1], foc = ft[2], fic = ft[3];
      if (fr < F[0]) {
        if (fe < fr) S[n] = trial[1], F[n] = fe; else S[n] = trial[0], F[n] = fr;
      } else if (fr < F[n - 1]) {
        S[n] = trial[0], F[n] = fr;
      } else if (fr < F[n] && foc <= fr) {
        S[n] = trial[2], F[n] = foc;
      } else if (fr >= F[n] && fic < F[n]) {
        S[n] = trial[3], F[n] = fic;
      } else {  // shrink towards the best
        std::vector<std::vector<double>> sh;
        for (std::size_t i = 1; i <= n; ++i) {
          for (std::size_t k = 0; k < n; ++k) S[i][k] = S[0][k] + 0.5 * (S[i][k] - S[0][k]);
          sh.push_back(S[i]);
        }
        auto fs = evalU(sh);
        for (std::size_t i = 1; i <= n; ++i) F[i] = fs[i - 1];
      }
    }
    std::size_t ib = std::min_element(F.begin(), F.end()) - F.begin();
    if (F[ib] < bestF) bestF = F[ib], bestU = S[ib];
    best.converged = conv;
  }
  best.x = phys(bestU, bounds);
  best.f = bestF;
  best.evaluations = evals;
  return best;
}

Covariance gaussNewtonCovariance(const BatchResidual& r, const std::vector<double>& x, const std::vector<Bound>& bounds, double h) {
  Covariance c;
  const std::size_t k = x.size();
  if (k == 0) return c;
  std::vector<std::vector<double>> pts = {x};
  std::vector<double> dx(k);
  for (std::size_t i = 0; i < k; ++i) {
    double u = toU(x[i], bounds[i]);
    double up = std::min(1.0, u + h), um = std::max(0.0, u - h);
    auto xp = x, xm = x;
    xp[i] = fromU(up, bounds[i]);
    xm[i] = fromU(um, bounds[i]);
    dx[i] = xp[i] - xm[i];
    pts.push_back(xp);
    pts.push_back(xm);
  }
  auto R = r(pts);
  const std::size_t m = R[0].size();
  Eigen::MatrixXd J(m, k);
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = 0; j < m; ++j) J(j, i) = (R[1 + 2 * i][j] - R[2 + 2 * i][j]) / dx[i];
  c.jacobian.assign(m, std::vector<double>(k));
  for (std::size_t j = 0; j < m; ++j)
    for (std::size_t i = 0; i < k; ++i) c.jacobian[j][i] = J(j, i);
  double rss = 0;
  for (double v : R[0]) rss += v * v;
  double s2 = m > k ? rss / double(m - k) : rss;
  // scale columns for conditioning, pseudo-inverse via SVD; zero columns are unidentifiable
  Eigen::VectorXd colScale(k);
  for (std::size_t i = 0; i < k; ++i) colScale(i) = J.col(i).norm();
  c.sigma.assign(k, std::numeric_limits<double>::infinity());
  c.cov.assign(k, std::vector<double>(k, 0.0));
  std::vector<std::size_t> live;
  for (std::size_t i = 0; i < k; ++i)
    if (colScale(i) > 1e-300) live.push_back(i);
  if (live.empty()) return c;
  Eigen::MatrixXd Js(m, live.size());
  for (std::size_t a = 0; a < live.size(); ++a) Js.col(a) = J.col(live[a]) / colScale(live[a]);
  Eigen::MatrixXd JtJ = Js.transpose() * Js;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(JtJ, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  c.conditionNumber = sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : std::numeric_limits<double>::infinity();
  Eigen::VectorXd inv(sv.size());
  for (int i = 0; i < sv.size(); ++i) inv(i) = sv(i) > 1e-12 * sv(0) ? 1.0 / sv(i) : 0.0;
  Eigen::MatrixXd C = svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose() * s2;
  for (std::size_t a = 0; a < live.size(); ++a)
    for (std::size_t b = 0; b < live.size(); ++b) c.cov[live[a]][live[b]] = C(a, b) / (colScale(live[a]) * colScale(live[b]));
  for (std::size_t a = 0; a < live.size(); ++a) c.sigma[live[a]] = std::sqrt(std::max(0.0, c.cov[live[a]][live[a]]));
  c.ok = std::isfinite(c.conditionNumber) && c.conditionNumber < 1e14;
  return c;
}

}  // namespace grainlab::diagnose
