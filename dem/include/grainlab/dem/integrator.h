/// @file integrator.h
/// @brief Velocity-Verlet integration (LAMMPS nve/sphere; the same trajectory as PFC's central
/// difference) of translation and rotation.
///
/// Per step: predict: v ← v + dt/2 (F(t) + F_damp)/m', x ← x + dt v, q ← normalise(q + dt/2 (0, ω) ⊗ q);
/// forces F(t+dt) are evaluated; correct: v ← v + dt/2 (F(t+dt) + F_damp)/m'. Likewise ω with I'.
/// m' = densityScaling × m. Local non-viscous damping (PFC): F_damp,k = −α |F_k| sign(v_k) per
/// component (forces and torques). Fixed DOFs keep their (prescribed) velocity. After a step,
/// positions and velocities are synchronous (both at t+dt).
#pragma once
#include "grainlab/dem/particles.h"

namespace grainlab::dem {

struct IntegratorOptions {
  double dt = 0;
  double localDamping = 0;    ///< α (PFC default 0.7 when used; 0 = off)
  double densityScaling = 1;  ///< inertial mass multiplier
};

/// First half: half kick with the current forces, drift, rotate; particles [begin, end).
/// Returns the work removed by local damping (J).
double integratePredict(Particles& p, const IntegratorOptions& o, Index begin, Index end);
/// Second half: half kick with the new forces. Returns the work removed by local damping (J).
double integrateCorrect(Particles& p, const IntegratorOptions& o, Index begin, Index end);

}  // namespace grainlab::dem
