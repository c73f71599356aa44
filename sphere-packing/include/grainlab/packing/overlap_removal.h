/// @file overlap_removal.h
/// @brief Removal of the residual sub-sphere overlaps of a packing before its bonds are installed
/// (one policy for single-particle crushing and for specimens built from templates).
///
/// A random (BPM) packing leaves overlaps of up to ~5 % of Rmin between its sub-spheres. If the
/// linear contacts start with them, the locked-in contact forces (18 N at Rmin = 0.045 mm with
/// kn = 8e6 N/m, ~4x a 750 MPa parallel bond's strength) break bonds at rest. PFC's BPM genesis
/// installs its bonds at a low isotropic stress, i.e. with the bonded pairs touching at ~zero force.
///
/// Policies:
///  - PerSphere (the one used by grainlab): r_i' = min(r_i, min_j r_i d_ij / (r_i + r_j)) over the
///    spheres j that i overlaps. Every overlapping pair ends at or beyond touching, each sphere's own
///    worst pair exactly touching; spheres without overlaps keep their radius. Measured on random BPM
///    agglomerates (session 5, bench/dem-seed/bond_gaps.cpp): ~85 % of the bonded pairs then have a gap
///    > 1e-3 r (median 0.4-1.3 % of r), so their linear contacts do not engage under load; run
///    closeBondGaps (bond_closure.h) first to put every bond at a contact as in PFC.
///  - Uniform: all radii scaled by 1 − max_ij δ_ij/(r_i + r_j) (the largest relative overlap). Kept
///    for comparison only: it opens gaps of up to ~2 × 2.5 % of r at every other bonded pair, so
///    under compression the bonds carry the load alone until the gaps close (bench/dem-seed/README:
///    it lowered the Weibull strength; see docs/packing.md).
#pragma once
#include "grainlab/packing/agglomerate.h"

namespace grainlab::packing {

enum class OverlapRemoval { PerSphere, Uniform };

/// Removes the overlaps of `a` in place (bonds and centres unchanged). Returns the largest relative
/// radius reduction 1 − r'/r over the spheres (0: there was no overlap).
double removeSubSphereOverlaps(Agglomerate& a, OverlapRemoval policy = OverlapRemoval::PerSphere);

}  // namespace grainlab::packing
