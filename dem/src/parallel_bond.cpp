#include <cmath>
#include <numbers>

#include "grainlab/dem/bond_law.h"

namespace grainlab::dem {

void ForceBuffer::resize(std::size_t n) {
  for (auto* v : {&fx, &fy, &fz, &tx, &ty, &tz}) v->assign(n, 0.0);
}
void ForceBuffer::clear() {
  for (auto* v : {&fx, &fy, &fz, &tx, &ty, &tz}) std::fill(v->begin(), v->end(), 0.0);
}

ParamSet ParallelBondLaw::declare() {
  return ParamSet({{"moment_factor", "", 1.0, 0, 1, "beta: moment-contribution factor in sigma_max / tau_max (Itasca)"}},
                  "parallel_bond");
}

ParallelBondLaw::ParallelBondLaw(const ParamSet& p) : mParams(p), mBeta(p["moment_factor"]) {}

namespace {
inline void rotateIntoPlane(double& a, double& b, double& c, const Vec3& n) {
  const double m2 = a * a + b * b + c * c;
  if (m2 == 0) return;
  const double d = a * n.x() + b * n.y() + c * n.z();
  a -= d * n.x(); b -= d * n.y(); c -= d * n.z();
  const double p2 = a * a + b * b + c * c;
  if (p2 > 0) {
    const double s = std::sqrt(m2 / p2);
    a *= s; b *= s; c *= s;
  }
}
}  // namespace

void ParallelBondLaw::compute(const Particles& p, Bonds& B, Index begin, Index end, double dt, ForceBuffer& out,
                              std::vector<BondBreakEvent>& breaks) const {
  const double pi = std::numbers::pi;
  for (Index b = begin; b < end; ++b) {
    if (B.broken[b]) continue;
    const Index i = B.i[b], j = B.j[b];
    const Vec3 xi = p.position(i), xj = p.position(j);
    Vec3 d = xj - xi;
    const double L = d.norm();
    const Vec3 n = d / L;
    // carry state into the new bond frame
    rotateIntoPlane(B.fsx[b], B.fsy[b], B.fsz[b], n);
    rotateIntoPlane(B.msx[b], B.msy[b], B.msz[b], n);
    B.nx[b] = n.x(); B.ny[b] = n.y(); B.nz[b] = n.z();
    const double ri = p.radius[i], rj = p.radius[j];
    const Vec3 xc = xi + (ri + 0.5 * (L - ri - rj)) * n;
    const Vec3 wi = p.angularVelocity(i), wj = p.angularVelocity(j);
    const Vec3 vrel = (p.velocity(j) + wj.cross(xc - xj)) - (p.velocity(i) + wi.cross(xc - xi));
    const double vn = vrel.dot(n);
    const Vec3 vt = vrel - vn * n;
    const Vec3 dth = (wj - wi) * dt;
    const double dthn = dth.dot(n);
    const Vec3 dths = dth - dthn * n;
    double sigma, tau;
    const double R = B.radius[b];
    if (B.kind[b] == BondKind::Parallel) {
      const double A = pi * R * R, I = 0.25 * pi * R * R * R * R, J = 2 * I;
      const double knA = B.kn[b] * A, ksA = B.ks[b] * A;
      B.fn[b] += -knA * vn * dt;
      B.fsx[b] -= ksA * vt.x() * dt; B.fsy[b] -= ksA * vt.y() * dt; B.fsz[b] -= ksA * vt.z() * dt;
      B.mn[b] -= B.ks[b] * J * dthn;
      B.msx[b] -= B.kn[b] * I * dths.x(); B.msy[b] -= B.kn[b] * I * dths.y(); B.msz[b] -= B.kn[b] * I * dths.z();
      const double fsm = std::sqrt(B.fsx[b] * B.fsx[b] + B.fsy[b] * B.fsy[b] + B.fsz[b] * B.fsz[b]);
      const double msm = std::sqrt(B.msx[b] * B.msx[b] + B.msy[b] * B.msy[b] + B.msz[b] * B.msz[b]);
      sigma = -B.fn[b] / A + mBeta * msm * R / I;
      tau = fsm / A + mBeta * std::abs(B.mn[b]) * R / J;
    } else {
      B.fn[b] += -B.kn[b] * vn * dt;
      B.fsx[b] -= B.ks[b] * vt.x() * dt; B.fsy[b] -= B.ks[b] * vt.y() * dt; B.fsz[b] -= B.ks[b] * vt.z() * dt;
      sigma = -B.fn[b];
      tau = std::sqrt(B.fsx[b] * B.fsx[b] + B.fsy[b] * B.fsy[b] + B.fsz[b] * B.fsz[b]);
    }
    const bool tensile = sigma >= B.sigmaC[b];
    const bool shear = tau >= B.tauC[b];
    if (tensile || shear) {
      BondBreakEvent e;
      e.bond = b; e.i = i; e.j = j; e.agglomerate = B.agglomerate[b];
      e.mode = tensile ? BreakMode::Tension : BreakMode::Shear;
      e.position = xc; e.sigmaMax = sigma; e.tauMax = tau;
      breaks.push_back(e);
      B.broken[b] = 1;
      B.fn[b] = B.fsx[b] = B.fsy[b] = B.fsz[b] = B.mn[b] = B.msx[b] = B.msy[b] = B.msz[b] = 0;
      continue;
    }
    const Vec3 F = B.fn[b] * n + Vec3(B.fsx[b], B.fsy[b], B.fsz[b]);
    const Vec3 M = B.mn[b] * n + Vec3(B.msx[b], B.msy[b], B.msz[b]);
    const Vec3 tj = (xc - xj).cross(F) + M;
    const Vec3 ti = (xc - xi).cross(-F) - M;
    out.fx[j] += F.x(); out.fy[j] += F.y(); out.fz[j] += F.z();
    out.fx[i] -= F.x(); out.fy[i] -= F.y(); out.fz[i] -= F.z();
    out.tx[j] += tj.x(); out.ty[j] += tj.y(); out.tz[j] += tj.z();
    out.tx[i] += ti.x(); out.ty[i] += ti.y(); out.tz[i] += ti.z();
  }
}

void ParallelBondLaw::stiffness(const Bonds& B, Index b, double& kt, double& kr) const {
  if (B.kind[b] == BondKind::Parallel) {
    kt = B.kn[b] * B.area(b);
    kr = B.kn[b] * B.inertiaMoment(b);
  } else {
    kt = B.kn[b];
    kr = 0;
  }
}

double ParallelBondLaw::strainEnergy(const Bonds& B, Index b) const {
  if (B.broken[b]) return 0;
  const double fs2 = B.fsx[b] * B.fsx[b] + B.fsy[b] * B.fsy[b] + B.fsz[b] * B.fsz[b];
  if (B.kind[b] == BondKind::Contact)
    return (B.kn[b] > 0 ? 0.5 * B.fn[b] * B.fn[b] / B.kn[b] : 0) + (B.ks[b] > 0 ? 0.5 * fs2 / B.ks[b] : 0);
  const double A = B.area(b), I = B.inertiaMoment(b), J = B.polarMoment(b);
  const double ms2 = B.msx[b] * B.msx[b] + B.msy[b] * B.msy[b] + B.msz[b] * B.msz[b];
  double e = 0;
  if (B.kn[b] > 0) e += 0.5 * B.fn[b] * B.fn[b] / (B.kn[b] * A) + 0.5 * ms2 / (B.kn[b] * I);
  if (B.ks[b] > 0) e += 0.5 * fs2 / (B.ks[b] * A) + 0.5 * B.mn[b] * B.mn[b] / (B.ks[b] * J);
  return e;
}

}  // namespace grainlab::dem
