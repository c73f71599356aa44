/// @file fidelity.h
/// @brief How faithful an agglomerate is to its grain: lattice-volume error, envelope-to-surface
/// distances (Hausdorff and mean), counts, coordination histogram and the density correction.
///
/// Volume convention (issue 4): each sub-sphere counts for its lattice cell, (2r)^3 for cubic and
/// 4*sqrt(2)*r^3 (= d^3/sqrt(2), the hcp/fcc volume per sphere) for hcp, so that a perfect lattice fill
/// has zero error although hcp spheres cover only pi/(3 sqrt 2) = 74 % of it. Random (BPM) agglomerates
/// count their sphere volume (no lattice). volumeError = (latticeVolume - grainVolume) / grainVolume.
///
/// Surface distances: the grain surface is sampled by projecting grid points near the zero level set
/// onto it (Newton steps along the SDF gradient); the envelope (union of sub-spheres) by Fibonacci
/// points on each sphere that lie in no other sphere and are touched by an exterior probe ball of
/// radius r_min (flood fill on a grid of step r_min / 2): this excludes the faces of interstitial voids,
/// whose windows (0.155 r hcp, 0.414 r cubic) the probe cannot pass. d(grain point -> envelope) =
/// |min_i |p-c_i|-r_i|,
/// d(envelope point -> grain) = |sdf(p)|. Hausdorff = the larger directed maximum; mean = the mean over
/// both point sets.
///
/// densityFactor = grainVolume / sphereVolume: the sub-sphere density is the grain density times this
/// factor so that the agglomerate mass equals the grain mass (seed: 2650 -> 5061 kg/m^3 cubic, 3581 hcp).
#pragma once
#include "grainlab/packing/agglomerate.h"
#include "grainlab/packing/shape.h"

namespace grainlab::packing {

struct FidelityOptions {
  bool surfaceDistances = true;  ///< compute Hausdorff / mean surface distance (the costly part)
  double surfaceSpacing = 0;     ///< m, grain-surface sampling grid step; 0 = max(r_min / 2, shape.minFeature)
  int pointsPerSphere = 48;      ///< Fibonacci points per sub-sphere for the envelope
};

/// Lattice volume of one sphere of radius r for a packing kind.
double latticeCellVolume(PackingKind kind, double r);

/// Fills every Fidelity field except the connectivity-fix fields (kept as they are).
void computeFidelity(Agglomerate& agg, const Shape& grain, const FidelityOptions& options = {});

}  // namespace grainlab::packing
