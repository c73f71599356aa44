/// @file motion_bound.cpp
/// @brief Cramer-Rao bound of the rigid motion of an ellipsoid between two scans (see motion_bound.h).
#include "grainlab/imaging/motion_bound.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "grainlab/core/error.h"

namespace grainlab::imaging {

Eigen::Matrix<double, 6, 6> ellipsoidMotionBound(const Vec3& ax, double contrast, double noiseSigma, double edgeSigma, int nu) {
  if (!(ax.minCoeff() > 0) || !ax.allFinite()) throwValue({}, "semi_axes", std::to_string(ax.minCoeff()), "semi-axes must be positive", "> 0");
  if (!(std::abs(contrast) > 0) || !std::isfinite(contrast)) throwValue({}, "contrast", std::to_string(contrast), "contrast must be non-zero", "!= 0");
  if (!(noiseSigma > 0) || !std::isfinite(noiseSigma)) throwValue({}, "noise_sigma", std::to_string(noiseSigma), "noise must be positive", "> 0");
  if (!(edgeSigma > 0) || !std::isfinite(edgeSigma)) throwValue({}, "edge_sigma", std::to_string(edgeSigma), "edge blur must be positive", "> 0");
  if (nu < 8) throwValue({}, "nu", std::to_string(nu), "too few quadrature cells", ">= 8");
  constexpr double kPi = 3.14159265358979323846;
  const int nv = 2 * nu;
  const double du = kPi / nu, dv = 2 * kPi / nv;
  Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Zero();
  for (int iu = 0; iu < nu; ++iu) {
    const double u = (iu + 0.5) * du, su = std::sin(u), cu = std::cos(u);
    for (int iv = 0; iv < nv; ++iv) {
      const double v = (iv + 0.5) * dv, sv = std::sin(v), cv = std::cos(v);
      const Vec3 p(ax[0] * su * cv, ax[1] * su * sv, ax[2] * cu);
      const Vec3 pu(ax[0] * cu * cv, ax[1] * cu * sv, -ax[2] * su);
      const Vec3 pv(-ax[0] * su * sv, ax[1] * su * cv, 0.0);
      Vec3 n = pu.cross(pv);
      const double dA = n.norm() * du * dv;
      if (!(dA > 0)) continue;
      n /= n.norm();
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = p.cross(n);
      J.tail<3>() = n;
      F += J * J.transpose() * dA;
    }
  }
  F *= contrast * contrast / (2.0 * std::sqrt(kPi) * edgeSigma * noiseSigma * noiseSigma);
  // a ridge of 1e-12 trace(F): directions without information (rotation of a sphere, or about a
  // spheroid's axis) get a huge finite variance instead of a singular matrix
  F.diagonal().array() += 1e-12 * F.trace();
  return 2.0 * F.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
}

}  // namespace grainlab::imaging
