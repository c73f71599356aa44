/// @file linear_contact_impl.h
/// @brief (private to dem/src) The linear contact law's force routine and the shared shear update,
/// inline so that the engine's contact loop can call LinearContact without a virtual call
/// (simulation.cpp) while contact_laws.cpp keeps the same code for the virtual entry point.
#pragma once
#include <cmath>

#include "grainlab/dem/contact_law.h"
#include "grainlab/dem/walls.h"

namespace grainlab::dem {

namespace contact_detail {
/// Rotates the stored shear vector into the plane ⊥ n, keeping its magnitude.
inline void rotateIntoPlane(double* f, const Vec3& n) {
  const double m2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
  if (m2 == 0) return;
  const double d = f[0] * n.x() + f[1] * n.y() + f[2] * n.z();
  f[0] -= d * n.x(); f[1] -= d * n.y(); f[2] -= d * n.z();
  const double p2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
  if (p2 > 0) {
    const double s = std::sqrt(m2 / p2);
    f[0] *= s; f[1] *= s; f[2] *= s;
  }
}

/// Shared incremental-shear update: history += −ks vt dt, Coulomb cap at mu*fn.
inline bool shearUpdate(double* fs, const Vec3& n, const Vec3& vt, double ks, double dt, double limit) {
  rotateIntoPlane(fs, n);
  fs[0] -= ks * vt.x() * dt; fs[1] -= ks * vt.y() * dt; fs[2] -= ks * vt.z() * dt;
  const double m2 = fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2];
  if (m2 > limit * limit) {
    const double s = m2 > 0 ? limit / std::sqrt(m2) : 0.0;
    fs[0] *= s; fs[1] *= s; fs[2] *= s;
    return true;
  }
  return false;
}
}  // namespace contact_detail

inline void LinearContact::computeInline(const ContactInput& in, ContactHistory& h, ContactOutput& out) const {
  const Wall* w = in.wall;
  double kn, ks, mu = mMu;
  if (w == nullptr && mE == 0) {
    kn = mKn;
    ks = mKs > 0 ? mKs : kn / mRatio;
  } else {
    kn = normalStiffness(in.ra, in.rb, in.overlap, w);
    ks = (w && w->ks >= 0) ? w->ks : ((mKs > 0 && mE == 0) ? mKs : kn / mRatio);
    if (w && w->friction >= 0) mu = w->friction;
  }
  const Vec3& n = in.normal;
  const double vn = in.vrel.dot(n);
  const Vec3 vt = in.vrel - vn * n;
  const double fnE = kn * in.overlap;
  double c = mGammaN * in.meff;
  if (mBetaN > 0) c += 2 * mBetaN * std::sqrt(in.meff * kn);
  const double fn = fnE - c * vn;
  out.sliding = contact_detail::shearUpdate(h.fs, n, vt, ks, in.dt, mu * fnE);
  Vec3 fs(h.fs[0], h.fs[1], h.fs[2]);
  if (mBetaS > 0 && !out.sliding) fs -= 2 * mBetaS * std::sqrt(in.meff * ks) * vt;
  out.force = fn * n + fs;
  out.fnElastic = fnE;
  out.kn = kn;
  out.ks = ks;
  out.friction = mu;
}


}  // namespace grainlab::dem
