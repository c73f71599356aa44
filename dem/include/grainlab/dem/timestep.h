/// @file timestep.h
/// @brief Critical time step from masses, contact and bond stiffnesses; inertial number check for
/// density-scaled quasi-static runs.
#pragma once
#include <string>

#include "grainlab/core/types.h"

namespace grainlab::dem {

struct TimestepEstimate {
  double critical = 0;       ///< s: min over particles of sqrt(m/k_t) and sqrt(I/k_r)
  double recommended = 0;    ///< s: safety × critical
  double safety = 0.2;
  Index particle = -1;       ///< the limiting particle (engine index)
  std::string limitedBy;     ///< "translation" or "rotation", with the stiffness source
};

/// Inertial number I = γ̇ d sqrt(ρ / p) (GDR MiDi 2004). Quasi-static when I < ~1e-3.
double inertialNumber(double strainRate, double meanDiameter, double density, double pressure);

/// Throws an Unstable error when the inertial number (with the scaled density) exceeds `limit`,
/// naming the density scaling and strain rate to change.
void checkInertialNumber(double strainRate, double meanDiameter, double density, double densityScaling,
                         double pressure, double limit = 1e-3);

}  // namespace grainlab::dem
