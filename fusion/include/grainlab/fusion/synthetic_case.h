/// @file synthetic_case.h
/// @brief DEM-made truth for the contact-force inversion: a small packing of spheres compressed
/// between platens in a rigid box (grainlab::dem), relaxed to static equilibrium; its contact forces,
/// boundary (platen and side-wall) forces and Love–Weber grain stresses are the truth.
///
/// Spheres sit on a jittered simple-cubic lattice (spacing d) with radii d/2 + overlap ± spread/2 and
/// the top platen lowered by `platenStrain` × height, so every lattice neighbour touches; the run uses
/// a linear spring–Coulomb contact law with local damping (no gravity) until the largest unbalanced
/// force is below `imbalanceTolerance` × the mean contact force.
#pragma once
#include <cstdint>
#include <vector>

#include "grainlab/fusion/contact_forces.h"

namespace grainlab::fusion {

struct SyntheticForceOptions {
  int nx = 4, ny = 4, nz = 4;        ///< lattice size
  double spacing = 1e-3;             ///< m
  double overlap = 8e-6;             ///< m, mean radius excess over d/2
  double radiusSpread = 6e-6;        ///< m, uniform spread of the radius excess
  double jitter = 4e-6;              ///< m, uniform position jitter
  double platenStrain = 0;           ///< top platen lowered by this × height (oedometric loading)
  double normalStiffness = 5e6;      ///< N/m
  double shearStiffness = 4e6;       ///< N/m
  double friction = 0.5;
  double density = 2650;             ///< kg/m³
  double imbalanceTolerance = 1e-7;  ///< stop: max |net force| / mean contact force
  long maxSteps = 200000;
  std::uint64_t seed = 1;
};

struct SyntheticForceCase {
  std::vector<ForceGrain> grains;      ///< stress = DEM Love–Weber stress (compression positive), zero covariance
  std::vector<ForceContact> contacts;  ///< from the DEM contact snapshot
  std::vector<Vec3> trueForce;         ///< force on contact.a (N)
  std::vector<BoundaryLoad> loads;     ///< walls 0..5 (x−, x+, y−, y+, bottom, top), sigma = 1e-6 × load scale
  double imbalanceRatio = 0;           ///< achieved max |net force| / mean contact force
  long steps = 0;
};

/// Builds and relaxes the packing. Unstable / Value errors from the DEM engine propagate.
SyntheticForceCase makeDemForceCase(const SyntheticForceOptions& options = {});

/// Top-`fraction` strongest forces (by magnitude) of `truth` and of `estimate`: |both| / |truth set|.
double strongChainOverlap(const std::vector<Vec3>& truth, const std::vector<Vec3>& estimate, double fraction = 0.1);

}  // namespace grainlab::fusion
