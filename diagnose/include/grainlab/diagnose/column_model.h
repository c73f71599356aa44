/// @file column_model.h
/// @brief Reduced-order forward model of a confined granular column (oedometer): a stack of slices
/// with a contact-derived stress–strain law, Janssen wall friction, self weight and a viscous
/// (rate) stress. Cheap (microseconds), deterministic, and exact against Janssen's closed form.
///
/// Equations (depth s measured down from the moving top platen, cylinder radius R):
///   dσ/ds = −(2 μ_w K / R) σ + ρ_b g            (Janssen 1895; wall shear opposes the downward
///                                                 motion of the grains relative to the mould)
///   K = 1 − sin(atan μ)                          (Jaky's K0 with the grain friction angle)
///   σ_s(e) = χ kn/d · e · (1 + e/e_h)            linear contacts; χ = Z φ/π, Z = 6, φ = solid fraction
///   σ_s(e) = χ (4/3) E* √(d/4) d^{-1/2} e^{3/2} (1 + e/e_h)   Hertz, E* = G/(1−ν)
///   σ = σ_s(e) + σ_v,  σ_v = χ · 2 β √(m kn) · ε̇ / d      (contact dashpots, critical ratio β)
///   Σ_j e_j Δz_j = δ (platen displacement)      → σ_top found by bisection.
/// Grain vertical displacement at initial height z0 = −∫_0^{z0} e dz. Bottom stress = σ(H).
/// Lateral stress = K (σ − σ_v) averaged over depth. The model does not predict rotations,
/// radial displacement variation or fracture, so it declares only what it predicts.
#pragma once
#include "grainlab/diagnose/simulator.h"

namespace grainlab::diagnose {

struct ColumnModelOptions {
  int slices = 32;           ///< number of slices through the height
  double coordination = 6.0; ///< Z used in χ = Z φ / π
  double poisson = 0.25;     ///< ν for the Hertz law
};

class ColumnModel final : public Simulator {
 public:
  /// `rec` supplies geometry, loading, strains at which to report and the initial grains.
  ColumnModel(const Recording& rec, ColumnModelOptions options = {});
  std::string name() const override { return "grainlab column model (Janssen slices)"; }
  Recording run(const ModelState& state) const override;
  std::set<std::string> predicts() const override;
  std::set<std::string> supportsEffects() const override;
  /// wall_friction, gravity, viscous_damping: not hertz_contact, whose e^{3/2} curvature the
  /// phenomenological densification term e_h can absorb (fabric stiffening of a loose packing gives
  /// linear-contact DEM oedometer curves local log-log slopes of 1–6, more than Hertz's 1.5).
  std::set<std::string> faithfulEffects() const override;
  std::map<std::string, ParamRange> baselineParameters() const override;

  /// Bottom/top stress ratio of a Janssen column, closed form exp(−2 μ_w K H / R) (no weight).
  static double janssenRatio(double muWall, double k, double height, double radius);
  /// Jaky's K0 = 1 − sin(atan μ).
  static double jakyK(double friction);

 private:
  Recording mTemplate;  ///< geometry, strains, scan 0
  ColumnModelOptions mOpt;
  double mChi = 1, mDiameter = 1e-3, mMass = 1e-9, mSolid = 0.6;
};

}  // namespace grainlab::diagnose
