/// @file effects.h
/// @brief The candidate physics diagnose/ can add: names and parameters exactly as the dem effect
/// registry and the grainlab-model/1 file spell them, with the signature each leaves.
///
/// This is the single place where the candidate list lives; once dem/src/register.cpp exposes the
/// registry, effectCandidates() is built from it (same names/parameters) and only the signature
/// text stays here.
#pragma once
#include <string>
#include <vector>

namespace grainlab::diagnose {

struct EffectParameter {
  std::string name;       ///< as in the model file (mu_wall, beta, ...)
  std::string unit;
  double lo = 0, hi = 1;  ///< fitting bounds
  double initial = 0.1;   ///< starting value of the fit
  double probe = 0.1;     ///< value used to predict the signature (score test)
  bool logScale = false;
  bool fitted = true;     ///< false: kept at `initial`
};

struct EffectCandidate {
  std::string name;
  std::string description;
  std::string signature;       ///< what it does to the observables, in words
  std::vector<EffectParameter> parameters;
  std::vector<std::string> needs;  ///< observables without which it cannot be seen
};

/// All candidate effects (wall_friction, platen_friction, rolling_resistance, viscous_damping,
/// gravity, strength_size_effect, hertz_contact).
const std::vector<EffectCandidate>& effectCandidates();
const EffectCandidate* findEffect(const std::string& name);

}  // namespace grainlab::diagnose
