/// @file contact_law.h
/// @brief Contact-law plug-in interface and the two built-in laws: linear (PFC/LAMMPS hooke with
/// incremental shear history) and Hertz–Mindlin (no-slip).
///
/// Geometry convention: body a (particle i, or the wall) and body b (particle j); the unit normal
/// points from a to b; overlap > 0; vrel = velocity of b minus velocity of a at the contact point;
/// the returned force acts on b (a receives −force) at the contact point. Dispatch is one virtual
/// call per active contact.
#pragma once
#include <memory>
#include <string>

#include "grainlab/core/params.h"
#include "grainlab/core/types.h"

namespace grainlab::dem {

struct Wall;

/// Per-contact persistent state of the contact law (carried across steps and neighbour-list rebuilds):
/// 24 bytes per pair. Effects that keep their own per-contact state (rolling_resistance's moment) declare
/// history slots (Effect::historySlots); the engine then keeps a separate slot array beside this one,
/// which does not exist (zero bytes) when no enabled effect needs it (docs/performance.md, "memory").
struct ContactHistory {
  double fs[3] = {0, 0, 0};  ///< shear force on b (N), incremental, rotated with the contact frame
};

/// Geometry and kinematics of one contact.
struct ContactInput {
  Vec3 normal;         ///< unit, from a to b
  double overlap = 0;  ///< m, > 0
  double ra = 0;       ///< radius of a (m); 0 for a wall
  double rb = 0;       ///< radius of b (m)
  double meff = 0;     ///< effective mass (kg): ma mb/(ma+mb), or mb against a wall
  Vec3 vrel;           ///< velocity of b relative to a at the contact point (m/s)
  Vec3 wrel;           ///< angular velocity of b minus a (rad/s)
  double dt = 0;       ///< s
  const Wall* wall = nullptr;  ///< the wall (a) or nullptr for a particle pair
};

/// Result of one contact evaluation.
struct ContactOutput {
  Vec3 force = Vec3::Zero();   ///< on b (N)
  Vec3 moment = Vec3::Zero();  ///< pure couple on b (N m) (a receives −moment); effects add here
  double fnElastic = 0;        ///< elastic normal force magnitude (N), ≥ 0 (used by Coulomb limits)
  double kn = 0;               ///< current normal stiffness (N/m) (tangent for Hertz)
  double ks = 0;               ///< current shear stiffness (N/m)
  double friction = 0;         ///< μ used
  bool sliding = false;
};

/// Contact-law plug-in. Parameters are declared once by the registry row (ParamSet) and passed in.
class ContactLaw {
 public:
  virtual ~ContactLaw() = default;
  virtual const char* name() const = 0;
  virtual const ParamSet& params() const = 0;
  /// Computes the force for one contact and updates its history.
  virtual void compute(const ContactInput& in, ContactHistory& h, ContactOutput& out) const = 0;
  /// Normal stiffness (N/m) of a contact between radii ra, rb (rb = 0: wall `wall`) at `overlap`
  /// (used for the critical time step; Hertz uses the given overlap).
  virtual double normalStiffness(double ra, double rb, double overlap, const Wall* wall) const = 0;
  /// Shear stiffness (N/m), as normalStiffness.
  virtual double shearStiffness(double ra, double rb, double overlap, const Wall* wall) const = 0;
  /// Elastic energy stored in a contact (J).
  virtual double strainEnergy(const ContactInput& in, const ContactHistory& h) const = 0;
  /// Grain–grain friction coefficient.
  virtual double friction() const = 0;
};

/// Linear law ("linear"): Fn = kn δ (+ dashpot), incremental shear ΔFs = −ks vt dt with Coulomb cap
/// |Fs| ≤ μ Fn. kn from `normal_stiffness`, or (if contact_modulus > 0, YADE style)
/// kn = 2E RaRb/(Ra+Rb) between grains and kn = E R against walls. ks = shear_stiffness if > 0, else
/// kn / stiffness_ratio. Dashpots: normal −(2β_n sqrt(meff kn) + γn meff) v_n, shear
/// −2β_s sqrt(meff ks) v_t (not stored in the history; the total shear force is capped).
class LinearContact final : public ContactLaw {
 public:
  explicit LinearContact(const ParamSet& p);
  static ParamSet declare();
  const char* name() const override { return "linear"; }
  const ParamSet& params() const override { return mParams; }
  void compute(const ContactInput& in, ContactHistory& h, ContactOutput& out) const override;
  double normalStiffness(double ra, double rb, double overlap, const Wall* wall) const override;
  double shearStiffness(double ra, double rb, double overlap, const Wall* wall) const override;
  double strainEnergy(const ContactInput& in, const ContactHistory& h) const override;
  double friction() const override { return mMu; }
  /// compute() without the virtual call (defined in dem/src/linear_contact_impl.h; the engine's
  /// contact loop uses it when the law is LinearContact). Same arithmetic, same result.
  inline void computeInline(const ContactInput& in, ContactHistory& h, ContactOutput& out) const;
  /// Grain–grain constants when they do not depend on the radii (contact_modulus = 0; false otherwise):
  /// kn, ks, μ, γn, βn, βs exactly as compute() uses them (the engine's blocked contact loop).
  bool pairConstants(double& kn, double& ks, double& mu, double& gammaN, double& betaN, double& betaS) const {
    if (mE != 0) return false;
    kn = mKn;
    ks = mKs > 0 ? mKs : kn / mRatio;
    mu = mMu; gammaN = mGammaN; betaN = mBetaN; betaS = mBetaS;
    return true;
  }

 private:
  ParamSet mParams;
  double mKn, mKs, mRatio, mE, mMu, mBetaN, mBetaS, mGammaN;
};

/// Hertz–Mindlin no-slip ("hertz"): Fn = (4/3) E* sqrt(R* δ) δ, kt = 8 G* sqrt(R* δ) incremental,
/// Coulomb cap. Like pair: E* = E/(2(1−ν²)), G* = G/(2(2−ν)); against a rigid wall E* = E/(1−ν²),
/// G* = G/(2−ν), R* = R. E = 2G(1+ν). Optional damping ratio β (normal and shear dashpots
/// 2β sqrt(meff k)).
class HertzMindlinContact final : public ContactLaw {
 public:
  explicit HertzMindlinContact(const ParamSet& p);
  static ParamSet declare();
  const char* name() const override { return "hertz"; }
  const ParamSet& params() const override { return mParams; }
  void compute(const ContactInput& in, ContactHistory& h, ContactOutput& out) const override;
  double normalStiffness(double ra, double rb, double overlap, const Wall* wall) const override;
  double shearStiffness(double ra, double rb, double overlap, const Wall* wall) const override;
  double strainEnergy(const ContactInput& in, const ContactHistory& h) const override;
  double friction() const override { return mMu; }

 private:
  ParamSet mParams;
  double mG, mNu, mMu, mBeta;
};

/// Damping ratio b = −ln e / sqrt(π² + ln² e) giving restitution e for a linear spring–dashpot.
double dampingRatioFromRestitution(double e);

}  // namespace grainlab::dem
