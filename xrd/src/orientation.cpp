#include <grainlab/xrd/orientation.h>

#include <grainlab/core/error.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace grainlab::xrd {

Mat3 eulerToU(const Euler& e) {
  const double c1 = std::cos(e.phi1), s1 = std::sin(e.phi1);
  const double c2 = std::cos(e.phi2), s2 = std::sin(e.phi2);
  const double c = std::cos(e.Phi), s = std::sin(e.Phi);
  Mat3 U;
  U << c1 * c2 - s1 * s2 * c, -c1 * s2 - s1 * c2 * c, s1 * s,  //
      s1 * c2 + c1 * s2 * c, -s1 * s2 + c1 * c2 * c, -c1 * s,   //
      s2 * s, c2 * s, c;
  return U;
}

namespace {
double wrap2pi(double a) {
  a = std::fmod(a, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  if (a >= 2 * M_PI) a = 0;
  return a;
}
void requireRotation(const Mat3& U, const char* field) {
  if (!U.allFinite()) throwValue({}, field, "non-finite", "orientation matrix has NaN/Inf", "a rotation matrix");
  const double err = (U.transpose() * U - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6 || U.determinant() < 0)
    throwValue({}, field, "|U^T U - I| = " + std::to_string(err) + ", det = " + std::to_string(U.determinant()),
               "not a proper rotation", "orthonormal, det = +1");
}
}  // namespace

Euler uToEuler(const Mat3& U) {
  requireRotation(U, "U");
  Euler e;
  const double c = std::clamp(U(2, 2), -1.0, 1.0);
  const double s = std::hypot(U(0, 2), U(1, 2));
  e.Phi = std::atan2(s, c);
  if (s > 1e-9) {
    e.phi1 = std::atan2(U(0, 2), -U(1, 2));
    e.phi2 = std::atan2(U(2, 0), U(2, 1));
  } else {
    // Phi = 0: U = Rz(phi1 + phi2); Phi = pi: U = Rz(phi1) Rx(pi) Rz(phi2) -> U00 = cos(phi1 - phi2)
    e.phi2 = 0;
    e.phi1 = std::atan2(U(1, 0), U(0, 0));
  }
  e.phi1 = wrap2pi(e.phi1);
  e.phi2 = wrap2pi(e.phi2);
  return e;
}

Mat3 omegaMatrix(double w) {
  Mat3 O;
  O << std::cos(w), -std::sin(w), 0, std::sin(w), std::cos(w), 0, 0, 0, 1;
  return O;
}

Mat3 tiltMatrix(double tx, double ty) {
  return (Eigen::AngleAxisd(tx, Vec3::UnitX()) * Eigen::AngleAxisd(ty, Vec3::UnitY())).toRotationMatrix();
}

double rotationAngle(const Mat3& R) {
  // Quaternion route is accurate at both ends of the range.
  Quat q(R);
  const double w = std::min(1.0, std::abs(q.w()));
  const double v = q.vec().norm();
  return 2 * std::atan2(v, w);
}

Mat3 orthonormalize(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Mat3 Uf = svd.matrixU();
    Uf.col(2) *= -1;
    R = Uf * svd.matrixV().transpose();
  }
  return R;
}

Vec3 rodrigues(const Mat3& U) {
  Quat q(U);
  if (q.w() < 0) q.coeffs() *= -1;
  if (q.w() < 1e-300) return q.vec() * 1e300;
  return q.vec() / q.w();
}

Mat3 fromRodrigues(const Vec3& rho) {
  Quat q(1.0, rho.x(), rho.y(), rho.z());
  q.normalize();
  return q.toRotationMatrix();
}

double misorientation(const Mat3& U1, const Mat3& U2, const std::vector<Mat3>& sym) {
  requireRotation(U1, "U1");
  requireRotation(U2, "U2");
  const Quat d(U1.transpose() * U2);
  double best = 0;  // max |w| of d * o
  for (const Mat3& O : sym) {
    const Quat o(O);
    best = std::max(best, std::abs((d * o).w()));
  }
  return 2 * std::acos(std::min(1.0, best));
}

Mat3 reduceToFundamentalZone(const Mat3& U, const std::vector<Mat3>& sym) {
  requireRotation(U, "U");
  const Quat q(U);
  double best = -1;
  Mat3 out = U;
  for (const Mat3& O : sym) {
    const double w = std::abs((q * Quat(O)).w());
    if (w > best + 1e-14) {
      best = w;
      out = U * O;
    }
  }
  return orthonormalize(out);
}

bool inFundamentalZone(const Mat3& U, const std::vector<Mat3>& sym, double tol) {
  const double a = rotationAngle(U);
  const Quat q(U);
  for (const Mat3& O : sym) {
    const double w = std::min(1.0, std::abs((q * Quat(O)).w()));
    if (2 * std::acos(w) < a - tol) return false;
  }
  return true;
}

std::vector<PathStep> orientationPath(const std::vector<Mat3>& Us, const std::vector<Mat3>& sym) {
  std::vector<PathStep> path;
  for (std::size_t i = 0; i < Us.size(); ++i) {
    PathStep s;
    if (i == 0) {
      s.U = reduceToFundamentalZone(Us[0], sym);
    } else {
      const Mat3& prev = path.back().U;
      double best = 1e9;
      for (const Mat3& O : sym) {
        const Mat3 cand = Us[i] * O;
        const double a = rotationAngle(prev.transpose() * cand);
        if (a < best) {
          best = a;
          s.U = cand;
        }
      }
      s.fromPrevious = best;
      s.fromStart = misorientation(path.front().U, s.U, sym);
    }
    s.rodrigues = rodrigues(s.U);
    path.push_back(s);
  }
  return path;
}

}  // namespace grainlab::xrd
