#include "grainlab/diagnose/effects.h"

namespace grainlab::diagnose {

const std::vector<EffectCandidate>& effectCandidates() {
  // Names and parameter names: shared/EXPERIMENT_FORMAT.md model file = dem effect registry.
  static const std::vector<EffectCandidate> list = {
      {"wall_friction", "grain – side wall (mould, servo walls) Coulomb friction",
       "bottom/top force ratio < 1 that grows with stress rather than as a constant offset and falls with H/D "
       "(Janssen: exp(−2 μ_w K H/R)); upper layers compress more than lower ones (u_z by height convex); "
       "grains at the wall lag behind the axis",
       {{"mu_wall", "", 0.0, 1.0, 0.1, 0.1, false, true}},
       {"bottom_stress"}},
      {"platen_friction", "grain – loading platen Coulomb friction",
       "end restraint: stiffer, stronger response and barrelled lateral displacement in triaxial tests; "
       "top and bottom forces stay equal; almost invisible in a rigid oedometer mould",
       {{"mu_platen", "", 0.0, 1.0, 0.1, 0.2, false, true}},
       {}},
      {"rolling_resistance", "elastic–plastic rolling moment |M| <= mu_roll Fn R_eff",
       "smaller grain rotations, stiffer and stronger assembly, larger dilatancy",
       {{"mu_roll", "", 0.0, 1.0, 0.05, 0.1, false, true}, {"k_roll", "", 0.0, 10.0, 1.0, 1.0, false, false}},
       {"rotation_mean"}},
      {"viscous_damping", "contact dashpots, critical damping ratio beta (loading-rate dependence)",
       "a stress offset proportional to the loading rate present from the first strain increment on both "
       "platens; top/bottom imbalance scaling with rate",
       {{"beta", "", 0.0, 1.0, 0.1, 0.2, false, true}},
       {}},
      {"gravity", "self weight of the grains",
       "bottom force exceeds top force by the specimen weight; stress grows with depth",
       {{"g", "m/s^2", 0.0, 50.0, 9.81, 9.81, false, true}},
       {"bottom_stress"}},
      {"strength_size_effect", "Weibull size effect on agglomerate bond strength",
       "large grains fracture first and at lower stress; fractured fraction rises earlier than the baseline",
       {{"weibull_m", "", 1.0, 30.0, 5.0, 5.0, false, true}, {"d_ref", "m", 1e-5, 1e-2, 0.7e-3, 0.7e-3, true, false}},
       {"fractured_fraction"}},
      {"hertz_contact", "Hertz–Mindlin contact law instead of linear springs",
       "stress–strain curve concave-up from the origin (σ ∝ ε^{3/2} at small strain); tangent stiffness grows "
       "with stress; on unload–reload loops (fabric nearly frozen) the unloading modulus grows as σ_rev^{1/3} "
       "with the reversal stress (linear springs: σ_rev^0), the *_loop observables",
       {{"shear_modulus", "Pa", 1e6, 1e11, 1e9, 1e9, true, true}},
       {"axial_stress"}},
  };
  return list;
}

const EffectCandidate* findEffect(const std::string& name) {
  for (const auto& e : effectCandidates())
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace grainlab::diagnose
