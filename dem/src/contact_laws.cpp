#include <cmath>
#include <numbers>

#include "grainlab/core/error.h"
#include "grainlab/dem/contact_law.h"
#include "grainlab/dem/walls.h"
#include "linear_contact_impl.h"

namespace grainlab::dem {

double dampingRatioFromRestitution(double e) {
  requireInRange(e, 1e-12, 1.0, "restitution");
  if (e >= 1.0) return 0.0;
  const double l = std::log(e);
  return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
}

using contact_detail::rotateIntoPlane;
using contact_detail::shearUpdate;

// ---------------------------------------------------------------------------------------- linear
ParamSet LinearContact::declare() {
  return ParamSet({
      {"normal_stiffness", "N/m", 1e5, 0, 1e300, "constant normal stiffness kn (PFC style); used when contact_modulus = 0"},
      {"shear_stiffness", "N/m", 0, 0, 1e300, "shear stiffness ks; 0 => kn / stiffness_ratio"},
      {"stiffness_ratio", "", 2.5, 1e-6, 1e6, "kn / ks when shear_stiffness = 0"},
      {"contact_modulus", "Pa", 0, 0, 1e300, "YADE style: kn = 2E RaRb/(Ra+Rb), kn = E R against walls (0 = off)"},
      {"friction", "", 0.5, 0, 1e6, "grain-grain Coulomb coefficient mu"},
      {"normal_damping_ratio", "", 0, 0, 10, "normal dashpot, fraction of critical 2 sqrt(meff kn)"},
      {"shear_damping_ratio", "", 0, 0, 10, "shear dashpot, fraction of critical 2 sqrt(meff ks)"},
      {"normal_gamma", "1/s", 0, 0, 1e300, "LAMMPS/LIGGGHTS style normal dashpot F = -gamma_n meff v_n", false},
  }, "linear");
}

LinearContact::LinearContact(const ParamSet& p) : mParams(p) {
  mKn = p["normal_stiffness"]; mKs = p["shear_stiffness"]; mRatio = p["stiffness_ratio"];
  mE = p["contact_modulus"]; mMu = p["friction"]; mBetaN = p["normal_damping_ratio"];
  mBetaS = p["shear_damping_ratio"]; mGammaN = p["normal_gamma"];
  if (mE == 0 && !(mKn > 0)) throwValue("", "linear.normal_stiffness", std::to_string(mKn), "needs normal_stiffness > 0 or contact_modulus > 0");
}

double LinearContact::normalStiffness(double ra, double rb, double, const Wall* wall) const {
  if (wall && wall->kn >= 0) return wall->kn;
  if (mE > 0) return wall || ra == 0 ? mE * rb : 2 * mE * ra * rb / (ra + rb);
  return mKn;
}
double LinearContact::shearStiffness(double ra, double rb, double overlap, const Wall* wall) const {
  if (wall && wall->ks >= 0) return wall->ks;
  if (mKs > 0 && mE == 0) return mKs;
  return normalStiffness(ra, rb, overlap, nullptr == wall ? nullptr : wall) / mRatio;
}

void LinearContact::compute(const ContactInput& in, ContactHistory& h, ContactOutput& out) const {
  computeInline(in, h, out);
}

double LinearContact::strainEnergy(const ContactInput& in, const ContactHistory& h) const {
  const double kn = normalStiffness(in.ra, in.rb, in.overlap, in.wall);
  const double ks = shearStiffness(in.ra, in.rb, in.overlap, in.wall);
  const double f2 = h.fs[0] * h.fs[0] + h.fs[1] * h.fs[1] + h.fs[2] * h.fs[2];
  return 0.5 * kn * in.overlap * in.overlap + (ks > 0 ? 0.5 * f2 / ks : 0.0);
}

// ---------------------------------------------------------------------------------------- hertz
ParamSet HertzMindlinContact::declare() {
  return ParamSet({
      {"shear_modulus", "Pa", 2.9e10, 1, 1e300, "particle shear modulus G"},
      {"poisson", "", 0.25, 0, 0.499, "Poisson ratio nu"},
      {"friction", "", 0.5, 0, 1e6, "Coulomb coefficient mu"},
      {"damping_ratio", "", 0, 0, 10, "normal and shear dashpots, fraction of critical 2 sqrt(meff k)"},
  }, "hertz");
}

HertzMindlinContact::HertzMindlinContact(const ParamSet& p) : mParams(p) {
  mG = p["shear_modulus"]; mNu = p["poisson"]; mMu = p["friction"]; mBeta = p["damping_ratio"];
}

namespace {
struct HertzConst { double estar, gstar, rstar; };
inline HertzConst hertzConst(double G, double nu, double ra, double rb, bool wall) {
  const double E = 2 * G * (1 + nu);
  if (wall) return {E / (1 - nu * nu), G / (2 - nu), rb};
  return {E / (2 * (1 - nu * nu)), G / (2 * (2 - nu)), ra * rb / (ra + rb)};
}
}  // namespace

double HertzMindlinContact::normalStiffness(double ra, double rb, double overlap, const Wall* wall) const {
  auto hc = hertzConst(mG, mNu, ra, rb, wall != nullptr || ra == 0);
  const double d = overlap > 0 ? overlap : 0.01 * hc.rstar;
  return 2 * hc.estar * std::sqrt(hc.rstar * d);
}
double HertzMindlinContact::shearStiffness(double ra, double rb, double overlap, const Wall* wall) const {
  auto hc = hertzConst(mG, mNu, ra, rb, wall != nullptr || ra == 0);
  const double d = overlap > 0 ? overlap : 0.01 * hc.rstar;
  return 8 * hc.gstar * std::sqrt(hc.rstar * d);
}

void HertzMindlinContact::compute(const ContactInput& in, ContactHistory& h, ContactOutput& out) const {
  const bool wall = in.wall != nullptr || in.ra == 0;
  const auto hc = hertzConst(mG, mNu, in.ra, in.rb, wall);
  const double mu = (in.wall && in.wall->friction >= 0) ? in.wall->friction : mMu;
  const double a = std::sqrt(hc.rstar * in.overlap);
  const double fnE = 4.0 / 3.0 * hc.estar * a * in.overlap;
  const double kn = 2 * hc.estar * a;
  const double kt = 8 * hc.gstar * a;
  const Vec3& n = in.normal;
  const double vn = in.vrel.dot(n);
  const Vec3 vt = in.vrel - vn * n;
  double fn = fnE;
  if (mBeta > 0) fn -= 2 * mBeta * std::sqrt(in.meff * kn) * vn;
  out.sliding = shearUpdate(h.fs, n, vt, kt, in.dt, mu * fnE);
  Vec3 fs(h.fs[0], h.fs[1], h.fs[2]);
  if (mBeta > 0 && !out.sliding) fs -= 2 * mBeta * std::sqrt(in.meff * kt) * vt;
  out.force = fn * n + fs;
  out.fnElastic = fnE;
  out.kn = kn;
  out.ks = kt;
  out.friction = mu;
}

double HertzMindlinContact::strainEnergy(const ContactInput& in, const ContactHistory& h) const {
  const bool wall = in.wall != nullptr || in.ra == 0;
  const auto hc = hertzConst(mG, mNu, in.ra, in.rb, wall);
  const double en = 8.0 / 15.0 * hc.estar * std::sqrt(hc.rstar) * std::pow(in.overlap, 2.5);
  const double kt = 8 * hc.gstar * std::sqrt(hc.rstar * in.overlap);
  const double f2 = h.fs[0] * h.fs[0] + h.fs[1] * h.fs[1] + h.fs[2] * h.fs[2];
  return en + (kt > 0 ? 0.5 * f2 / kt : 0.0);
}

}  // namespace grainlab::dem
