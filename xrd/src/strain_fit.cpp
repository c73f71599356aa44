#include <grainlab/xrd/strain_fit.h>

#include <grainlab/core/error.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace grainlab::xrd {
namespace {
std::string num(double v) {
  std::ostringstream os;
  os.precision(8);
  os << v;
  return os.str();
}
inline void rowOf(const Vec3& n, double* a) {
  a[0] = n.x() * n.x();
  a[1] = n.y() * n.y();
  a[2] = n.z() * n.z();
  a[3] = 2 * n.x() * n.y();
  a[4] = 2 * n.x() * n.z();
  a[5] = 2 * n.y() * n.z();
}
Mat3 symSqrt(const Mat3& M) {
  Eigen::SelfAdjointEigenSolver<Mat3> es(M);
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}
}  // namespace

const char* signConventionName(SignConvention s) {
  return s == SignConvention::CompressionPositive ? "compression-positive" : "tension-positive";
}
SignConvention parseSignConvention(const std::string& t) {
  if (t == "compression-positive" || t == "geotechnical") return SignConvention::CompressionPositive;
  if (t == "tension-positive" || t == "materials") return SignConvention::TensionPositive;
  throwValue({}, "sign", t, "unknown sign convention", "compression-positive or tension-positive");
}

Vector6 toVoigt(const Mat3& t) {
  Vector6 v;
  v << t(0, 0), t(1, 1), t(2, 2), t(0, 1), t(0, 2), t(1, 2);
  return v;
}
Mat3 fromVoigt(const Vector6& v) {
  Mat3 t;
  t << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
  return t;
}
Matrix6 tensorRotationVoigt(const Mat3& R) {
  Matrix6 M;
  for (int j = 0; j < 6; ++j) {
    Vector6 e = Vector6::Zero();
    e[j] = 1;
    M.col(j) = toVoigt(R * fromVoigt(e) * R.transpose());
  }
  return M;
}

StrainFitResult fitStrain(const std::vector<GObservation>& obsIn, const Mat3& U, const Mat3& B0,
                          const StrainFitOptions& opt) {
  if (!U.allFinite()) throwValue({}, "U", "non-finite", "orientation has NaN/Inf");
  if (!B0.allFinite() || std::abs(B0.determinant()) < 1e-300)
    throwValue({}, "B0", "singular", "reference B matrix is singular or non-finite", "a valid lattice");
  for (std::size_t i = 0; i < obsIn.size(); ++i) {
    const auto& o = obsIn[i];
    if (!o.g.allFinite() || !o.hkl.allFinite() || !std::isfinite(o.weight))
      throwValue({}, "g[" + std::to_string(i) + "]", "NaN/Inf", "g-vector, hkl or weight is not finite");
    if (o.hkl.isZero() || o.g.norm() == 0)
      throwValue({}, "g[" + std::to_string(i) + "]", "0", "zero g-vector or (000) reflection");
    if (!(o.weight > 0)) throwValue({}, "weight[" + std::to_string(i) + "]", num(o.weight), "weight must be > 0");
  }
  // Friedel averaging
  std::vector<GObservation> obs;
  if (opt.friedelAverage) {
    std::map<std::array<long, 3>, std::vector<std::size_t>> index;
    std::vector<char> merged(obsIn.size(), 0);
    auto key = [](const Vec3& h, double s) {
      return std::array<long, 3>{std::lround(s * h.x()), std::lround(s * h.y()), std::lround(s * h.z())};
    };
    for (std::size_t i = 0; i < obsIn.size(); ++i) index[key(obsIn[i].hkl, 1)].push_back(i);
    for (std::size_t i = 0; i < obsIn.size(); ++i) {
      if (merged[i]) continue;
      const auto& o = obsIn[i];
      merged[i] = 1;
      std::size_t partner = obsIn.size();
      auto it = index.find(key(o.hkl, -1));
      if (it != index.end())
        for (std::size_t j : it->second)
          if (!merged[j]) {
            partner = j;
            break;
          }
      if (partner < obsIn.size()) {
        const auto& p = obsIn[partner];
        const Vec3 dir = (o.g.normalized() - p.g.normalized()).normalized();
        GObservation m;
        m.hkl = o.hkl;
        m.g = dir * 0.5 * (o.g.norm() + p.g.norm());
        m.weight = o.weight + p.weight;
        obs.push_back(m);
        merged[partner] = 1;
      } else {
        obs.push_back(o);
      }
    }
  } else {
    obs = obsIn;
  }
  const int n = static_cast<int>(obs.size());
  if (n < 6)
    throwValue({}, "n_gvectors", std::to_string(n), "fewer than 6 g-vectors: the 6 strain components are undetermined",
               ">= 6 independent g-vectors");

  // Projected strains, rows, validity.
  std::vector<double> eps(n), rows(6 * static_cast<std::size_t>(n)), w(n);
  std::vector<char> ok(n, 1);
  std::vector<double> absEps(n);
  const double cosMax = opt.maxAngleDeg > 0 ? std::cos(opt.maxAngleDeg * M_PI / 180) : -2;
  for (int i = 0; i < n; ++i) {
    const Vec3 g0 = U * (B0 * obs[i].hkl);
    const double L = obs[i].g.norm(), L0 = g0.norm();
    eps[i] = opt.sign == SignConvention::CompressionPositive ? (L - L0) / L0 : L0 / L - 1.0;
    absEps[i] = std::abs(eps[i]);
    const Vec3 nrm = obs[i].g / L;
    rowOf(nrm, &rows[6 * i]);
    w[i] = obs[i].weight * (opt.weightByG2 ? L0 * L0 / (B0(0, 0) * B0(0, 0) + 1e-300) : 1.0);
    if (absEps[i] > opt.maxAbsStrain) ok[i] = 0;
    if (nrm.dot(g0 / L0) < cosMax) ok[i] = 0;
  }
  const std::vector<char> indexedOk = ok;  // mis-indexed by length or direction: never used
  const double medEps = median(absEps);
  if (medEps > opt.maxAbsStrain)
    throwValue({}, "lattice", "median |eps_i| = " + num(medEps),
               "measured g-vector lengths do not match the reference lattice: wrong lattice, wavelength or indexing",
               "median |eps_i| <= " + num(opt.maxAbsStrain));

  StrainFitResult res;
  res.sign = opt.sign;
  res.nInput = n;
  Vector6 x = Vector6::Zero();
  Matrix6 Ninv = Matrix6::Zero();
  std::vector<double> r(n);
  for (int iter = 0; iter <= std::max(0, opt.maxIterations); ++iter) {
    Matrix6 N = Matrix6::Zero();
    Vector6 b = Vector6::Zero();
    int m = 0;
    for (int i = 0; i < n; ++i) {
      if (!ok[i]) continue;
      const double* a = &rows[6 * i];
      for (int p = 0; p < 6; ++p) {
        const double wa = w[i] * a[p];
        for (int q = p; q < 6; ++q) N(p, q) += wa * a[q];
        b[p] += wa * eps[i];
      }
      ++m;
    }
    for (int p = 0; p < 6; ++p)
      for (int q = 0; q < p; ++q) N(p, q) = N(q, p);
    if (m < 6)
      throwValue({}, "n_gvectors", std::to_string(m),
                 "fewer than 6 usable g-vectors after rejecting mis-indexed ones", ">= 6 independent g-vectors");
    // the directions must fix all 6 components: eigenvalue ratio of the normal matrix
    Eigen::SelfAdjointEigenSolver<Matrix6> es(N, Eigen::EigenvaluesOnly);
    const double lmin = es.eigenvalues()[0], lmax = es.eigenvalues()[5];
    if (!(lmin > opt.minConditionRatio * lmax))
      throw Error(Error::Info{ErrorKind::Numerical, {}, "g-vector directions",
                              "eigenvalue ratio " + num(lmin / lmax),
                              "the g-vector directions do not determine all 6 strain components "
                              "(collinear or coplanar g-vectors)",
                              ">= 6 g-vectors in independent directions"});
    Eigen::LDLT<Matrix6> ldlt(N);
    Ninv = ldlt.solve(Matrix6::Identity());
    x = ldlt.solve(b);
    for (int i = 0; i < n; ++i) r[i] = eps[i] - Eigen::Map<const Vector6>(&rows[6 * i]).dot(x);
    if (opt.outlierSigma <= 0 || iter == opt.maxIterations) break;
    std::vector<double> ar;
    ar.reserve(m);
    for (int i = 0; i < n; ++i)
      if (ok[i]) ar.push_back(std::abs(r[i]) * std::sqrt(w[i]));
    const double sigma = std::max(1.4826 * median(ar), 1e-9);
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const bool keep = indexedOk[i] && std::abs(r[i]) * std::sqrt(w[i]) <= opt.outlierSigma * sigma;
      if (keep != static_cast<bool>(ok[i])) changed = true;
      ok[i] = keep;
    }
    if (!changed) break;
  }
  double ss = 0, sw = 0;
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (ok[i]) {
      ss += w[i] * r[i] * r[i];
      sw += r[i] * r[i];
      ++m;
    }
  res.nUsed = m;
  res.used = ok;
  res.rmsResidual = std::sqrt(sw / std::max(1, m));
  res.covarianceEstimated = m > 6;
  const double s2 = m > 6 ? ss / (m - 6) : 0.0;
  res.strainSampleVoigt = x;
  res.covariance = s2 * Ninv;
  res.strainSample = fromVoigt(x);
  res.strainCrystal = U.transpose() * res.strainSample * U;
  const Matrix6 T = tensorRotationVoigt(U.transpose());
  res.covarianceCrystal = T * res.covariance * T.transpose();
  return res;
}

Mat3 fitUB(const std::vector<GObservation>& obs) {
  if (obs.size() < 3) throwValue({}, "n_gvectors", std::to_string(obs.size()), "fewer than 3 g-vectors for a UB fit");
  Mat3 gh = Mat3::Zero(), hh = Mat3::Zero();
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (!obs[i].g.allFinite() || !obs[i].hkl.allFinite())
      throwValue({}, "g[" + std::to_string(i) + "]", "NaN/Inf", "g-vector or hkl is not finite");
    gh += obs[i].weight * obs[i].g * obs[i].hkl.transpose();
    hh += obs[i].weight * obs[i].hkl * obs[i].hkl.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(hh);
  if (!(es.eigenvalues()[0] > 1e-10 * es.eigenvalues()[2]))
    throw Error(Error::Info{ErrorKind::Numerical, {}, "hkl", "coplanar", "indexed reflections are coplanar: UB undetermined",
                            "hkl spanning 3 dimensions"});
  return gh * hh.inverse();
}

void decomposeUB(const Mat3& UB, Mat3& U, Mat3& B) {
  Eigen::HouseholderQR<Mat3> qr(UB);
  Mat3 Q = qr.householderQ();
  Mat3 R = qr.matrixQR().triangularView<Eigen::Upper>();
  for (int i = 0; i < 3; ++i)
    if (R(i, i) < 0) {
      R.row(i) *= -1;
      Q.col(i) *= -1;
    }
  if (Q.determinant() < 0) throwValue({}, "UB", "det < 0", "UB is left-handed", "a right-handed UB");
  U = Q;
  B = R;
}

Mat3 orientationFromUB(const Mat3& UB, const Mat3& B0) {
  const Mat3 M = UB * B0.inverse();
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) throwValue({}, "UB", "det < 0", "UB B0^-1 is not a proper rotation times a stretch");
  return R;
}

void ubStrain(const Mat3& UB, const Mat3& B0, Mat3& Ec, Mat3& Es) {
  const Mat3 F = UB.inverse().transpose() * B0.transpose();
  Ec = symSqrt(F.transpose() * F) - Mat3::Identity();
  Es = symSqrt(F * F.transpose()) - Mat3::Identity();
}

}  // namespace grainlab::xrd
