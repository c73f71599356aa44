/// @file effect.h
/// @brief Effect plug-ins: switchable physics with declared parameters (wall_friction,
/// platen_friction, rolling_resistance, viscous_damping, gravity, strength_size_effect).
///
/// An effect may (a) adjust the scene once at Simulation::initialize (setup), (b) act on every
/// contact after the contact law (onContact, only called when wantsContacts()), (c) add body
/// forces each step (applyForces). Effects are created from the registry (registry.h) by name.
#pragma once
#include <memory>
#include <string>

#include "grainlab/core/params.h"
#include "grainlab/dem/contact_law.h"

namespace grainlab::dem {

class Simulation;

class Effect {
 public:
  virtual ~Effect() = default;
  virtual const char* name() const = 0;
  virtual const ParamSet& params() const = 0;
  bool enabled() const { return mEnabled; }
  void setEnabled(bool on) { mEnabled = on; }
  /// Once, at Simulation::initialize, after the scene is complete.
  virtual void setup(Simulation& /*sim*/) {}
  virtual bool wantsContacts() const { return false; }
  /// Doubles of per-contact state this effect keeps across steps and neighbour rebuilds (0: none).
  /// The engine keeps a slot array (pairs × the enabled contact effects' total) only when some enabled
  /// contact effect declares slots; they start at zero for a new contact and are cleared when it opens.
  virtual int historySlots() const { return 0; }
  /// Per contact, after the contact law (particle pairs and wall contacts). May read/modify the
  /// output. Must be thread-safe (const). Effects without history slots override this one.
  virtual void onContact(const ContactInput& /*in*/, ContactHistory& /*h*/, ContactOutput& /*out*/) const {}
  /// As above, with `slots` = this contact's historySlots() doubles (nullptr when no enabled contact
  /// effect keeps slots; an effect that declares 0 must not use it). The engine calls this one; by
  /// default it forwards to the three-argument form.
  virtual void onContact(const ContactInput& in, ContactHistory& h, double* /*slots*/, ContactOutput& out) const {
    onContact(in, h, out);
  }
  /// Per step, in the "effects" stage: add body forces to sim.scene().particles.f*.
  virtual void applyForces(Simulation& /*sim*/) {}

 private:
  bool mEnabled = true;
};

/// wall_friction: μ = mu_wall on every wall with role Side (mold, servo side walls).
class WallFrictionEffect final : public Effect {
 public:
  explicit WallFrictionEffect(const ParamSet& p) : mParams(p) {}
  static ParamSet declare();
  const char* name() const override { return "wall_friction"; }
  const ParamSet& params() const override { return mParams; }
  void setup(Simulation& sim) override;
 private:
  ParamSet mParams;
};

/// platen_friction: μ = mu_platen on every wall with role Platen.
class PlatenFrictionEffect final : public Effect {
 public:
  explicit PlatenFrictionEffect(const ParamSet& p) : mParams(p) {}
  static ParamSet declare();
  const char* name() const override { return "platen_friction"; }
  const ParamSet& params() const override { return mParams; }
  void setup(Simulation& sim) override;
 private:
  ParamSet mParams;
};

/// rolling_resistance: elastic–plastic rolling moment. Increment ΔM = −k_r (ω_rel,⊥n) dt with
/// k_r = k_roll · ks · R_eff², R_eff = RaRb/(Ra+Rb) (R against a wall); |M| ≤ mu_roll Fn R_eff.
/// The rolling moment is kept perpendicular to the normal and stored in its 3 history slots.
class RollingResistanceEffect final : public Effect {
 public:
  explicit RollingResistanceEffect(const ParamSet& p);
  static ParamSet declare();
  const char* name() const override { return "rolling_resistance"; }
  const ParamSet& params() const override { return mParams; }
  bool wantsContacts() const override { return true; }
  int historySlots() const override { return 3; }
  using Effect::onContact;
  void onContact(const ContactInput& in, ContactHistory& h, double* slots, ContactOutput& out) const override;
 private:
  ParamSet mParams;
  double mMu, mK;
};

/// viscous_damping: contact dashpots at critical ratio beta: normal −2β sqrt(meff kn) v_n, shear
/// −2β sqrt(meff ks) v_t (loading-rate dependence). The shear dashpot is limited so that the total
/// shear force stays within the Coulomb limit when sliding.
class ViscousDampingEffect final : public Effect {
 public:
  explicit ViscousDampingEffect(const ParamSet& p);
  static ParamSet declare();
  const char* name() const override { return "viscous_damping"; }
  const ParamSet& params() const override { return mParams; }
  bool wantsContacts() const override { return true; }
  using Effect::onContact;
  void onContact(const ContactInput& in, ContactHistory& h, ContactOutput& out) const override;
 private:
  ParamSet mParams;
  double mBeta;
};

/// gravity: body force m g along −z (true mass, also under density scaling).
class GravityEffect final : public Effect {
 public:
  explicit GravityEffect(const ParamSet& p);
  static ParamSet declare();
  const char* name() const override { return "gravity"; }
  const ParamSet& params() const override { return mParams; }
  void applyForces(Simulation& sim) override;
  Vec3 acceleration() const { return mG; }
 private:
  ParamSet mParams;
  Vec3 mG;
};

/// strength_size_effect: Weibull size effect on agglomerate bond strength: at setup every bond of
/// agglomerate a gets σ̄c, τ̄c × (d_a / d_ref)^(−3/weibull_m), d_a = the agglomerate's
/// bounding-sphere diameter (about its sphere-volume centroid).
class StrengthSizeEffect final : public Effect {
 public:
  explicit StrengthSizeEffect(const ParamSet& p) : mParams(p) {}
  static ParamSet declare();
  const char* name() const override { return "strength_size_effect"; }
  const ParamSet& params() const override { return mParams; }
  void setup(Simulation& sim) override;
 private:
  ParamSet mParams;
};

}  // namespace grainlab::dem
