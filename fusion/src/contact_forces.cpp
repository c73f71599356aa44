#include "grainlab/fusion/contact_forces.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "grainlab/core/error.h"

namespace grainlab::fusion {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr int kVoigtP[6] = {0, 1, 2, 0, 0, 1};
constexpr int kVoigtQ[6] = {0, 1, 2, 1, 2, 2};

[[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& what,
                       const std::string& expected) {
  throwValue("contact-force problem", field, value, what, expected);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  return v[h];
}

Mat3 skew(const Vec3& r) {
  Mat3 S;
  S << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return S;
}

void projectAll(const VectorXd& in, VectorXd& out, const std::vector<ForceContact>& contacts, double mu) {
  out.resize(in.size());
  for (std::size_t c = 0; c < contacts.size(); ++c)
    out.segment<3>(3 * c) = projectCone(in.segment<3>(3 * c), contacts[c].normal, mu);
}

struct Admm {
  const MatrixXd* V;
  const VectorXd* lam;
  const std::vector<ForceContact>* contacts;
  double mu;
  int maxIterations;
  double tolerance;

  // Solves min ½‖A f − b‖² over the cones from (z, u); returns iterations, sets converged.
  int run(const VectorXd& Atb, VectorXd& z, VectorXd& u, double& rho, bool& converged) const {
    converged = false;
    VectorXd x, zOld, rhs, tmp;
    int it = 0;
    for (; it < maxIterations; ++it) {
      rhs = Atb + rho * (z - u);
      tmp = V->transpose() * rhs;
      tmp.array() /= (lam->array() + rho);
      x = (*V) * tmp;
      zOld = z;
      projectAll(x + u, z, *contacts, mu);
      u += x - z;
      const double rn = (x - z).norm(), sn = rho * (z - zOld).norm();
      const double scale = std::max({x.norm(), z.norm(), 1e-300});
      if (rn <= tolerance * scale && sn <= tolerance * std::max(rho * u.norm(), 1e-12 * scale * rho)) {
        converged = true;
        ++it;
        break;
      }
      if (it % 25 == 24) {
        // OSQP-style residual balancing on the normalised residuals (u is the scaled dual: y = rho u).
        const double pn = rn / scale, dn = sn / std::max(rho * u.norm(), 1e-300 * rho);
        const double factor = std::sqrt(pn / std::max(dn, 1e-300));
        if (std::isfinite(factor) && (factor > 5 || factor < 0.2)) {
          const double fc = std::clamp(factor, 1e-3, 1e3);
          rho *= fc;
          u /= fc;
        }
      }
    }
    return it;
  }
};

/// Orthonormal basis of the null space of E (n columns of E; rank from a column-pivoted QR of Eᵀ).
MatrixXd nullBasis(const MatrixXd& E, double rankTol) {
  const int n = static_cast<int>(E.cols());
  if (E.rows() == 0) return MatrixXd::Identity(n, n);
  Eigen::ColPivHouseholderQR<MatrixXd> qr(E.transpose());
  qr.setThreshold(std::max(rankTol, 1e-14) * 1e2);
  const int r = static_cast<int>(qr.rank());
  const MatrixXd Q = qr.householderQ();
  return Q.rightCols(n - r);
}

/// Active-set polish of a cone-feasible z: interior contacts keep 3 free components, sliding ones
/// 1 (magnitude along their cone-surface direction), apex ones 0; the reduced least squares (subject
/// to E f = 0 when E is given) is solved by its minimum-norm solution. Returns false when the polished
/// point leaves the cones.
bool polish(const MatrixXd& A, const VectorXd& b, const MatrixXd* E, const MatrixXd& As,
            const std::vector<ForceContact>& contacts, double mu, const VectorXd& z, VectorXd& out,
            std::vector<std::uint8_t>& activeIdent, double rankTol, double identTol) {
  const int C = static_cast<int>(contacts.size()), n = 3 * C;
  const double scale = std::max(z.cwiseAbs().maxCoeff(), 1e-300);
  std::vector<int> kind(C);  // 0 apex, 1 sliding, 3 interior
  std::vector<Vec3> dir(C, Vec3::Zero());
  int k = 0;
  for (int c = 0; c < C; ++c) {
    const Vec3 f = z.segment<3>(3 * c);
    const Vec3& nn = contacts[c].normal;
    const double fn = f.dot(nn), ft = (f - fn * nn).norm();
    if (f.norm() <= 1e-9 * scale) kind[c] = 0;
    else if (ft < mu * fn * (1 - 1e-6)) kind[c] = 3;
    else { kind[c] = 1; dir[c] = f.normalized(); }
    k += kind[c];
  }
  MatrixXd P = MatrixXd::Zero(n, k);
  int col = 0;
  for (int c = 0; c < C; ++c) {
    if (kind[c] == 3) { P.block<3, 3>(3 * c, col) = Mat3::Identity(); col += 3; }
    else if (kind[c] == 1) { P.block<3, 1>(3 * c, col) = dir[c]; col += 1; }
  }
  if (k == 0) { out = z; activeIdent.assign(C, 1); return true; }
  const MatrixXd PN = E ? MatrixXd(P * nullBasis(*E * P, rankTol)) : P;  // admissible reduced directions
  if (PN.cols() == 0) { out = VectorXd::Zero(n); activeIdent.assign(C, 1); return true; }
  const MatrixXd AP = A * PN;
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(AP.transpose() * AP);
  if (eig.info() != Eigen::Success) return false;
  const VectorXd& lam = eig.eigenvalues();
  const MatrixXd& V = eig.eigenvectors();
  const double tol = rankTol * std::max(lam.maxCoeff(), 1e-300);
  VectorXd rhs = V.transpose() * (AP.transpose() * b);
  for (int i = 0; i < rhs.size(); ++i) rhs[i] = lam[i] > tol ? rhs[i] / lam[i] : 0.0;
  out = PN * (V * rhs);
  // Structural identifiability in the reduced problem.
  const MatrixXd SP = As * PN;
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(SP.transpose() * SP);
  const double tolS = rankTol * std::max(es.eigenvalues().maxCoeff(), 1e-300);
  std::vector<int> nullCols;
  for (int i = 0; i < es.eigenvalues().size(); ++i)
    if (es.eigenvalues()[i] <= tolS) nullCols.push_back(i);
  MatrixXd Zr(n, nullCols.size());
  for (std::size_t i = 0; i < nullCols.size(); ++i) Zr.col(i) = PN * es.eigenvectors().col(nullCols[i]);
  activeIdent.assign(C, 1);
  for (int c = 0; c < C; ++c) {
    double mm = 0;
    for (int d = 0; d < 3; ++d) mm = std::max(mm, Zr.row(3 * c + d).norm());
    activeIdent[c] = mm <= identTol ? 1 : 0;
    const Vec3 f = out.segment<3>(3 * c);
    if ((projectCone(f, contacts[c].normal, mu) - f).norm() > 1e-6 * scale) return false;
    if (kind[c] == 1 && f.dot(dir[c]) < 0) return false;
  }
  return true;
}

}  // namespace

Vec3 projectCone(const Vec3& f, const Vec3& n, double mu) {
  const double s = f.dot(n);
  const Vec3 t = f - s * n;
  const double tn = t.norm();
  if (tn <= mu * s) return f;
  if (s + mu * tn <= 0) return Vec3::Zero();
  const double c = 1.0 / std::sqrt(1.0 + mu * mu), si = mu * c;
  Vec3 d = c * n;
  if (tn > 0) d += (si / tn) * t;
  return f.dot(d) * d;
}

Vector6d toVoigt(const Mat3& s) {
  Vector6d v;
  for (int k = 0; k < 6; ++k) v[k] = s(kVoigtP[k], kVoigtQ[k]);
  return v;
}

Mat3 fromVoigt(const Vector6d& v) {
  Mat3 s;
  for (int k = 0; k < 6; ++k) s(kVoigtP[k], kVoigtQ[k]) = s(kVoigtQ[k], kVoigtP[k]) = v[k];
  return s;
}

std::vector<Vector6d> loveWeberStress(const std::vector<ForceGrain>& grains, const std::vector<ForceContact>& contacts,
                                      const std::vector<Vec3>& forces) {
  std::vector<Mat3> sum(grains.size(), Mat3::Zero());
  for (std::size_t c = 0; c < contacts.size(); ++c) {
    const ForceContact& k = contacts[c];
    sum[k.a] += forces[c] * (k.point - grains[k.a].centroid).transpose();
    if (k.b >= 0) sum[k.b] -= forces[c] * (k.point - grains[k.b].centroid).transpose();
  }
  std::vector<Vector6d> out(grains.size());
  for (std::size_t g = 0; g < grains.size(); ++g) {
    const Mat3 s = -0.5 * (sum[g] + sum[g].transpose()) / grains[g].volume;
    out[g] = toVoigt(s);
  }
  return out;
}

ForceSolution solveContactForces(const std::vector<ForceGrain>& grains, const std::vector<ForceContact>& contactsIn,
                                 const std::vector<BoundaryLoad>& loads, const ForceOptions& o) {
  const int G = static_cast<int>(grains.size()), C = static_cast<int>(contactsIn.size());
  if (C == 0) fail("contacts", "0", "no contacts to solve for", "at least one contact");
  if (C > 5000)
    throw Error(Error::Info{ErrorKind::Resource, "contact-force problem", "contacts", std::to_string(C),
                            "the dense solver (O((3 contacts)^3) time, O((3 contacts)^2) memory) is limited to 5000 contacts",
                            "<= 5000 contacts (split the specimen into sub-volumes)"});
  requireInRange(o.friction, 0.0, 1e6, "friction");
  std::vector<ForceContact> contacts = contactsIn;
  std::vector<double> radius(G);
  double maxStress = 0;
  for (int g = 0; g < G; ++g) {
    const ForceGrain& gr = grains[g];
    if (!(gr.volume > 0) || !std::isfinite(gr.volume))
      fail("volume", std::to_string(gr.volume), "grain " + std::to_string(g) + " has a non-positive volume", "> 0");
    if (!gr.centroid.allFinite()) fail("centroid", "grain " + std::to_string(g), "non-finite centroid", "finite");
    if (!gr.stress.allFinite()) fail("stress", "grain " + std::to_string(g), "non-finite stress", "finite");
    if (!gr.covariance.allFinite()) fail("covariance", "grain " + std::to_string(g), "non-finite covariance", "finite");
    radius[g] = gr.radius > 0 ? gr.radius : std::cbrt(3 * gr.volume / (4 * std::numbers::pi));
    if (gr.hasStress) maxStress = std::max(maxStress, gr.stress.cwiseAbs().maxCoeff());
  }
  std::vector<int> degree(G, 0);
  for (int c = 0; c < C; ++c) {
    ForceContact& k = contacts[c];
    if (k.a < 0 || k.a >= G)
      fail("contact.a", std::to_string(k.a), "contact " + std::to_string(c) + " names no grain",
           "0.." + std::to_string(G - 1));
    if (k.b >= G || k.b == k.a)
      fail("contact.b", std::to_string(k.b), "contact " + std::to_string(c) + " names a bad second grain",
           "-1 (boundary) or another grain index");
    const double nn = k.normal.norm();
    if (!(nn > 1e-12) || !std::isfinite(nn) || !k.point.allFinite())
      fail("contact.normal", "contact " + std::to_string(c), "zero or non-finite normal / point", "a finite non-zero normal");
    k.normal /= nn;
    ++degree[k.a];
    if (k.b >= 0) ++degree[k.b];
  }
  // Force scale for the default balance sigma.
  std::vector<double> f0;
  for (int g = 0; g < G; ++g)
    if (grains[g].hasStress && degree[g] > 0)
      f0.push_back(fromVoigt(grains[g].stress).norm() * grains[g].volume / radius[g]);
  double F0 = median(f0);
  if (!(F0 > 0)) {
    for (const BoundaryLoad& l : loads) F0 = std::max(F0, l.force.norm());
  }
  if (!(F0 > 0)) F0 = 1.0;
  const double balSigma = o.balanceSigma > 0 ? o.balanceSigma : o.balanceRelativeSigma * F0;
  const double floorSigma = o.stressSigmaFloor > 0 ? o.stressSigmaFloor : std::max(1e-6 * maxStress, 1e-300);

  // Row counts.
  int rows = 0;
  for (int g = 0; g < G; ++g) {
    if (degree[g] == 0) continue;
    if (grains[g].hasStress) rows += 6;
    if (o.forceBalance) rows += 3;
    if (o.momentBalance) rows += 3;
  }
  rows += 3 * static_cast<int>(loads.size());
  const int n = 3 * C;
  MatrixXd A = MatrixXd::Zero(rows, n);
  VectorXd b = VectorXd::Zero(rows);
  // Structural copy of the rows in force units (stress rows x V/R, moment rows / R, load rows
  // unweighted): its null space says which forces the equations determine whatever the noise levels.
  MatrixXd As = MatrixXd::Zero(rows, n);
  std::vector<char> isBalance(rows, 0);
  std::vector<std::vector<std::pair<int, int>>> incident(G);  // (contact, sign)
  for (int c = 0; c < C; ++c) {
    incident[contacts[c].a].push_back({c, +1});
    if (contacts[c].b >= 0) incident[contacts[c].b].push_back({c, -1});
  }
  int row = 0;
  for (int g = 0; g < G; ++g) {
    if (degree[g] == 0) continue;
    const ForceGrain& gr = grains[g];
    if (gr.hasStress) {
      Eigen::Matrix<double, 6, Eigen::Dynamic> S = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n);
      for (auto [c, s] : incident[g]) {
        const Vec3 r = contacts[c].point - gr.centroid;
        for (int k = 0; k < 6; ++k) {
          const int p = kVoigtP[k], q = kVoigtQ[k];
          S(k, 3 * c + p) += -s * 0.5 * r[q] / gr.volume;
          S(k, 3 * c + q) += -s * 0.5 * r[p] / gr.volume;
        }
      }
      Matrix6d cov = gr.covariance;
      if (cov.isZero(0)) cov = Matrix6d::Identity() * floorSigma * floorSigma;
      Eigen::LLT<Matrix6d> llt(cov);
      if (llt.info() != Eigen::Success)
        fail("covariance", "grain " + std::to_string(g), "stress covariance is not positive definite",
             "a symmetric positive-definite 6x6 matrix (or zero)");
      A.block(row, 0, 6, n) = llt.matrixL().solve(S);
      As.block(row, 0, 6, n) = S * (gr.volume / radius[g]);
      b.segment<6>(row) = llt.matrixL().solve(gr.stress);
      row += 6;
    }
    if (o.forceBalance) {
      for (auto [c, s] : incident[g]) {
        A.block<3, 3>(row, 3 * c) += (s / balSigma) * Mat3::Identity();
        As.block<3, 3>(row, 3 * c) += s * Mat3::Identity();
      }
      for (int d = 0; d < 3; ++d) isBalance[row + d] = 1;
      row += 3;
    }
    if (o.momentBalance) {
      const double ms = balSigma * radius[g];
      for (auto [c, s] : incident[g]) {
        A.block<3, 3>(row, 3 * c) += (s / ms) * skew(contacts[c].point - gr.centroid);
        As.block<3, 3>(row, 3 * c) += (s / radius[g]) * skew(contacts[c].point - gr.centroid);
      }
      for (int d = 0; d < 3; ++d) isBalance[row + d] = 1;
      row += 3;
    }
  }
  for (const BoundaryLoad& l : loads) {
    if (!(l.sigma.minCoeff() > 0) || !l.force.allFinite() || !l.sigma.allFinite())
      fail("boundary load", std::to_string(l.boundary), "non-finite load or non-positive sigma", "sigma > 0");
    bool any = false;
    for (int c = 0; c < C; ++c)
      if (contacts[c].b < 0 && contacts[c].boundary == l.boundary) {
        for (int d = 0; d < 3; ++d) {
          A(row + d, 3 * c + d) -= 1.0 / l.sigma[d];
          As(row + d, 3 * c + d) -= 1.0;
        }
        any = true;
      }
    if (!any) fail("boundary load", std::to_string(l.boundary), "no contact lies on this boundary", "contacts with that boundary index");
    for (int d = 0; d < 3; ++d) b[row + d] = l.force[d] / l.sigma[d];
    row += 3;
  }

  ForceSolution sol;
  sol.equations = rows;
  sol.unknowns = n;
  sol.balanceSigma = o.exactBalance ? 0.0 : balSigma;
  // Weak Gaussian prior f ~ N(0, (priorRelativeSigma F0)^2 I): regularises weak directions only.
  const double eps = o.priorRelativeSigma > 0 ? 1.0 / (o.priorRelativeSigma * o.priorRelativeSigma * F0 * F0) : 0.0;
  // Data rows (D, b_D): everything, or only the non-balance rows when balance is exact (E f = 0).
  const bool exact = o.exactBalance && (o.forceBalance || o.momentBalance);
  std::vector<int> dataRows, balRows;
  for (int i = 0; i < rows; ++i) (exact && isBalance[i] ? balRows : dataRows).push_back(i);
  MatrixXd D(dataRows.size(), n), Ds(dataRows.size(), n);
  VectorXd bD(dataRows.size());
  for (std::size_t i = 0; i < dataRows.size(); ++i) {
    D.row(i) = A.row(dataRows[i]);
    Ds.row(i) = As.row(dataRows[i]);
    bD[i] = b[dataRows[i]];
  }
  MatrixXd E(balRows.size(), n);
  for (std::size_t i = 0; i < balRows.size(); ++i) E.row(i) = As.row(balRows[i]);
  // Basis N of the admissible subspace (null space of E; identity without exact balance).
  MatrixXd N;
  if (exact) N = nullBasis(E, o.rankTolerance);
  else N = MatrixXd::Identity(n, n);
  const int m = static_cast<int>(N.cols());
  // Eigenbasis of the reduced normal matrix Nᵀ DᵀD N: V = N Q (n × m, orthonormal), lam (+ prior).
  VectorXd lam;
  MatrixXd V;
  {
    const MatrixXd DN = D * N;
    Eigen::SelfAdjointEigenSolver<MatrixXd> eig(DN.transpose() * DN);
    if (eig.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "contact forces: eigendecomposition failed");
    lam = eig.eigenvalues();
    V = N * eig.eigenvectors();
  }
  // Structural null space (identifiability) within the admissible subspace.
  MatrixXd Z;
  {
    const MatrixXd SN = Ds * N;
    Eigen::SelfAdjointEigenSolver<MatrixXd> eig(SN.transpose() * SN);
    if (eig.info() != Eigen::Success) throw Error(ErrorKind::Numerical, "contact forces: eigendecomposition failed");
    const VectorXd& ls = eig.eigenvalues();
    const double tolS = o.rankTolerance * std::max(ls.maxCoeff(), 1e-300);
    std::vector<int> nullCols;
    for (int i = 0; i < m; ++i)
      if (ls[i] <= tolS) nullCols.push_back(i);
    Z.resize(n, nullCols.size());
    for (std::size_t k = 0; k < nullCols.size(); ++k) Z.col(k) = N * eig.eigenvectors().col(nullCols[k]);
  }
  const double lmax = std::max(lam.maxCoeff(), 1e-300);
  VectorXd inv(m);
  for (int i = 0; i < m; ++i) {
    lam[i] = std::max(lam[i], 0.0) + eps;
    inv[i] = lam[i] > o.rankTolerance * lmax || (eps > 0 && lam[i] > 0) ? 1.0 / lam[i] : 0.0;
  }
  sol.nullity = static_cast<int>(Z.cols());
  sol.rank = n - sol.nullity;
  const VectorXd Atb = D.transpose() * bD;
  VectorXd xls = V * (inv.asDiagonal() * (V.transpose() * Atb));

  VectorXd f = xls;
  double rho = std::max(lam.sum() / std::max(m, 1), 1e-300);
  VectorXd zStar, uStar;
  const Admm admm{&V, &lam, &contacts, o.friction, std::max(1, o.maxIterations), o.tolerance};
  if (o.cone) {
    VectorXd z, u = VectorXd::Zero(n);
    projectAll(xls, z, contacts, o.friction);
    bool conv = false;
    sol.iterations = admm.run(Atb, z, u, rho, conv);
    sol.converged = conv;
    f = z;
    zStar = z;
    uStar = u;
    VectorXd fp;
    std::vector<std::uint8_t> ai;
    const double objZ = (D * z - bD).squaredNorm() + eps * z.squaredNorm();
    if (o.polish && polish(D, bD, exact ? &E : nullptr, Ds, contacts, o.friction, z, fp, ai, o.rankTolerance, o.identifiabilityTolerance) &&
        (D * fp - bD).squaredNorm() + eps * fp.squaredNorm() <= objZ * (1 + 1e-6) + 1e-9 * bD.squaredNorm()) {
      f = fp;
      sol.polished = true;
      sol.activeSetIdentifiable = ai;
    }
  } else {
    sol.converged = true;
  }
  // Outputs.
  sol.force.resize(C);
  sol.normalForce.resize(C);
  sol.tangentialForce.resize(C);
  sol.forceSigma.resize(C);
  sol.normalForceSigma.resize(C);
  sol.identifiable.resize(C);
  sol.nullFraction.resize(C);
  sol.normalNullFraction.resize(C);
  sol.normalIdentifiable.resize(C);
  MatrixXd Vr(n, m);
  {
    int k = 0;
    for (int i = 0; i < m; ++i)
      if (inv[i] > 0) Vr.col(k++) = V.col(i) * std::sqrt(inv[i]);
    Vr.conservativeResize(n, k);
  }
  for (int c = 0; c < C; ++c) {
    const Vec3 fc = f.segment<3>(3 * c);
    const Vec3& nrm = contacts[c].normal;
    sol.force[c] = fc;
    sol.normalForce[c] = fc.dot(nrm);
    sol.tangentialForce[c] = (fc - fc.dot(nrm) * nrm).norm();
    const MatrixXd Bc = Vr.middleRows(3 * c, 3);  // Cov_cc = Bc Bcᵀ
    const Mat3 cov = Bc * Bc.transpose();
    sol.forceSigma[c] = cov.diagonal().cwiseMax(0).cwiseSqrt();
    sol.normalForceSigma[c] = std::sqrt(std::max(0.0, nrm.dot(cov * nrm)));
    double nf = 0;
    for (int d = 0; d < 3; ++d) nf = std::max(nf, Z.row(3 * c + d).norm());
    sol.nullFraction[c] = nf;
    sol.normalNullFraction[c] = (nrm.transpose() * Z.middleRows(3 * c, 3)).norm();
    sol.normalIdentifiable[c] = sol.normalNullFraction[c] <= o.identifiabilityTolerance ? 1 : 0;
    sol.identifiable[c] = nf <= o.identifiabilityTolerance ? 1 : 0;
  }
  sol.chi2 = (D * f - bD).squaredNorm();
  const std::vector<Vector6d> fit = loveWeberStress(grains, contacts, sol.force);
  sol.stressResidual.assign(G, Vector6d::Zero());
  sol.forceImbalance.assign(G, Vec3::Zero());
  sol.momentImbalance.assign(G, Vec3::Zero());
  for (int g = 0; g < G; ++g) {
    if (grains[g].hasStress && degree[g] > 0) sol.stressResidual[g] = fit[g] - grains[g].stress;
    for (auto [c, s] : incident[g]) {
      const Vec3 fs = s * sol.force[c];
      sol.forceImbalance[g] += fs;
      sol.momentImbalance[g] += (contacts[c].point - grains[g].centroid).cross(fs);
    }
  }
  if (o.bootstrap > 0) {
    std::mt19937_64 rng(o.seed);
    std::normal_distribution<double> nd(0.0, 1.0);
    std::vector<double> sN(C, 0), sN2(C, 0), sM(C, 0), sM2(C, 0);
    for (int k = 0; k < o.bootstrap; ++k) {
      VectorXd bb = bD;
      for (int i = 0; i < bb.size(); ++i) bb[i] += nd(rng);  // whitened rows have unit noise
      const VectorXd Atbb = D.transpose() * bb;
      VectorXd fb;
      if (o.cone) {
        VectorXd z = zStar, u = uStar;
        double r2 = rho;
        bool conv = false;
        admm.run(Atbb, z, u, r2, conv);
        fb = z;
      } else {
        fb = V * (inv.asDiagonal() * (V.transpose() * Atbb));
      }
      for (int c = 0; c < C; ++c) {
        const Vec3 fc = fb.segment<3>(3 * c);
        const double nv = fc.dot(contacts[c].normal), mv = fc.norm();
        sN[c] += nv; sN2[c] += nv * nv; sM[c] += mv; sM2[c] += mv * mv;
      }
    }
    sol.bootstrapNormalSigma.resize(C);
    sol.bootstrapMagnitudeSigma.resize(C);
    const double K = o.bootstrap;
    for (int c = 0; c < C; ++c) {
      sol.bootstrapNormalSigma[c] = std::sqrt(std::max(0.0, sN2[c] / K - (sN[c] / K) * (sN[c] / K)));
      sol.bootstrapMagnitudeSigma[c] = std::sqrt(std::max(0.0, sM2[c] / K - (sM[c] / K) * (sM[c] / K)));
    }
  }
  return sol;
}

}  // namespace grainlab::fusion
