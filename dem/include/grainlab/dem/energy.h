/// @file energy.h
/// @brief Energy book-keeping of a simulation (J).
#pragma once

namespace grainlab::dem {

struct EnergyReport {
  double kineticTranslational = 0;  ///< Σ ½ m v² (true masses)
  double kineticRotational = 0;     ///< Σ ½ I ω²
  double gravitational = 0;         ///< Σ m g·(−x) relative to z = 0 (0 without gravity effect)
  double contactStrain = 0;         ///< Σ contact law strainEnergy (particle pairs and walls)
  double bondStrain = 0;            ///< Σ bond law strainEnergy (intact bonds)
  double localDampingDissipated = 0;  ///< cumulative work removed by local damping
  double total() const { return kineticTranslational + kineticRotational + gravitational + contactStrain + bondStrain; }
};

}  // namespace grainlab::dem
