#include <algorithm>
#include <cmath>
#include <map>

#include "grainlab/dem/effect.h"
#include "grainlab/dem/simulation.h"

namespace grainlab::dem {

ParamSet WallFrictionEffect::declare() {
  return ParamSet({{"mu_wall", "", 0.0, 0, 10, "Coulomb friction grain - side wall (mold, servo side walls)"}}, "wall_friction");
}
void WallFrictionEffect::setup(Simulation& sim) {
  for (auto& w : sim.scene().walls)
    if (w.role == WallRole::Side) w.friction = mParams["mu_wall"];
}

ParamSet PlatenFrictionEffect::declare() {
  return ParamSet({{"mu_platen", "", 0.0, 0, 10, "Coulomb friction grain - loading platen"}}, "platen_friction");
}
void PlatenFrictionEffect::setup(Simulation& sim) {
  for (auto& w : sim.scene().walls)
    if (w.role == WallRole::Platen) w.friction = mParams["mu_platen"];
}

ParamSet RollingResistanceEffect::declare() {
  return ParamSet({{"mu_roll", "", 0.0, 0, 10, "rolling friction: |M| <= mu_roll Fn R_eff"},
                   {"k_roll", "", 1.0, 0, 1e6, "rolling stiffness factor: k_r = k_roll ks R_eff^2"}},
                  "rolling_resistance");
}
RollingResistanceEffect::RollingResistanceEffect(const ParamSet& p) : mParams(p), mMu(p["mu_roll"]), mK(p["k_roll"]) {}

void RollingResistanceEffect::onContact(const ContactInput& in, ContactHistory& /*h*/, double* mr, ContactOutput& out) const {
  const double reff = in.ra > 0 ? in.ra * in.rb / (in.ra + in.rb) : in.rb;
  const Vec3& n = in.normal;
  // keep the stored moment perpendicular to n (rotate with the contact frame)
  Vec3 m(mr[0], mr[1], mr[2]);
  const double mag = m.norm();
  m -= m.dot(n) * n;
  if (mag > 0 && m.norm() > 0) m *= mag / m.norm();
  const Vec3 wroll = in.wrel - in.wrel.dot(n) * n;
  const double kr = mK * out.ks * reff * reff;
  m -= kr * wroll * in.dt;
  const double limit = mMu * out.fnElastic * reff;
  const double mm = m.norm();
  if (mm > limit) m *= mm > 0 ? limit / mm : 0.0;
  mr[0] = m.x(); mr[1] = m.y(); mr[2] = m.z();
  out.moment += m;
}

ParamSet ViscousDampingEffect::declare() {
  return ParamSet({{"beta", "", 0.0, 0, 10, "contact dashpots as a fraction of critical damping 2 sqrt(meff k)"}},
                  "viscous_damping");
}
ViscousDampingEffect::ViscousDampingEffect(const ParamSet& p) : mParams(p), mBeta(p["beta"]) {}

void ViscousDampingEffect::onContact(const ContactInput& in, ContactHistory& /*h*/, ContactOutput& out) const {
  const Vec3& n = in.normal;
  const double vn = in.vrel.dot(n);
  const Vec3 vt = in.vrel - vn * n;
  out.force -= 2 * mBeta * std::sqrt(in.meff * out.kn) * vn * n;
  if (!out.sliding && out.ks > 0) {
    Vec3 ft = out.force - out.force.dot(n) * n;
    Vec3 fd = -2 * mBeta * std::sqrt(in.meff * out.ks) * vt;
    Vec3 tot = ft + fd;
    const double limit = out.friction * out.fnElastic;
    if (tot.norm() > limit && tot.norm() > 0) tot *= limit / tot.norm();
    out.force += tot - ft;
  }
}

ParamSet GravityEffect::declare() {
  return ParamSet({{"g", "m/s^2", 9.81, 0, 1e4, "gravitational acceleration along -z"}}, "gravity");
}
GravityEffect::GravityEffect(const ParamSet& p) : mParams(p), mG(0, 0, -p["g"]) {}
void GravityEffect::applyForces(Simulation& sim) {
  auto& P = sim.scene().particles;
  const std::size_t n = P.size();
  const double gx = mG.x(), gy = mG.y(), gz = mG.z();
  for (std::size_t k = 0; k < n; ++k) {
    const double m = P.mass[k];
    P.fx[k] += m * gx; P.fy[k] += m * gy; P.fz[k] += m * gz;
  }
}

ParamSet StrengthSizeEffect::declare() {
  return ParamSet({{"weibull_m", "", 5.0, 0.1, 100, "Weibull modulus m: strength ~ d^(-3/m)"},
                   {"d_ref", "m", 0.7e-3, 1e-9, 10, "reference diameter at which bond strengths are as given"}},
                  "strength_size_effect");
}
void StrengthSizeEffect::setup(Simulation& sim) {
  auto& S = sim.scene();
  const auto& P = S.particles;
  struct Acc { double v = 0; Vec3 c = Vec3::Zero(); double d = 0; };
  std::map<std::int32_t, Acc> acc;
  for (std::size_t k = 0; k < P.size(); ++k) {
    if (P.agglomerate[k] < 0) continue;
    auto& a = acc[P.agglomerate[k]];
    const double v = P.radius[k] * P.radius[k] * P.radius[k];
    a.v += v;
    a.c += v * P.position(k);
  }
  for (auto& [id, a] : acc) a.c /= a.v;
  for (std::size_t k = 0; k < P.size(); ++k) {
    if (P.agglomerate[k] < 0) continue;
    auto& a = acc[P.agglomerate[k]];
    a.d = std::max(a.d, 2 * ((P.position(k) - a.c).norm() + P.radius[k]));
  }
  const double m = mParams["weibull_m"], dref = mParams["d_ref"];
  auto& B = S.bonds;
  for (std::size_t b = 0; b < B.size(); ++b) {
    auto it = acc.find(B.agglomerate[b]);
    if (it == acc.end()) continue;
    const double f = std::pow(it->second.d / dref, -3.0 / m);
    B.sigmaC[b] *= f;
    B.tauC[b] *= f;
  }
}

}  // namespace grainlab::dem
