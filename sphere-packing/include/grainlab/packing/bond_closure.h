/// @file bond_closure.h
/// @brief Closes the gaps of the bonded pairs of an agglomerate so that every bond sits at a contact
/// (the state of Potyondy & Cundall's BPM genesis, used by the seed ch. 6 in PFC3D).
///
/// In PFC's genesis the sub-spheres are brought to a low isotropic stress by a uniform radius increase,
/// floaters are fixed, and parallel bonds are installed at the contacts (seed ch. 6, "DEM Simulations":
/// "parallel bonds were assigned to all contact points"). Every bonded pair therefore touches with an
/// almost zero overlap, and under compression its linear contact (kn = 4 R̄ E_c, ≈ 2.5 × the bond's
/// k̄n A for λ = 1) carries load together with the bond from the first step. grainlab's geometric
/// packing (random_packing.h) leaves residual overlaps; removing them by shrinking radii
/// (overlap_removal.h) opens gaps at most bonded pairs (median ≈ 2 % of r), and a bonded pair with a
/// gap g has no contact until the bond has been compressed by g (a bond stress Ē g / (Ra + Rb), several
/// hundred MPa for g = 1 % r), so the bonds alone carry the compression.
///
/// closeBondGaps moves the sphere centres (radii unchanged) by projected Gauss–Seidel sweeps:
/// each bonded pair whose initial gap is at most maxGap × min(r_i, r_j) (overlaps included) is set to touching
/// (both spheres move by half the error along the centre line), each unbonded overlapping pair is
/// pushed apart, until every such bond error and every unbonded overlap is below tolerance × min r.
/// A random BPM bond network (coordination ≈ 5 < 6) is under-constrained, so the touching state
/// exists; the displacements are of the order of the initial gaps (a few % of r).
#pragma once
#include <cstddef>

#include "grainlab/packing/agglomerate.h"

namespace grainlab::packing {

struct BondClosureOptions {
  double tolerance = 1e-4;  ///< stop when all bond errors and unbonded overlaps < tolerance × min(r_i, r_j)
  double maxGap = 0.1;      ///< bonds whose initial gap exceeds maxGap × min(r_i, r_j) are left alone
                            ///< (connectivity bridges of fixConnectivity); overlapping bonds are always closed
  int maxSweeps = 5000;
};

struct BondClosureReport {
  int sweeps = 0;
  double maxBondError = 0;     ///< largest |gap| / min r over the closed bonds at the end
  double maxOverlap = 0;       ///< largest unbonded overlap / min r at the end
  double maxDisplacement = 0;  ///< largest centre displacement / own radius
  std::size_t bondsClosed = 0; ///< bonds treated (initial gap <= maxGap)
  bool converged = false;
};

/// Moves the centres of `a` (radii, bonds unchanged) until its bonded pairs touch; see the file comment.
/// Value error for non-positive tolerance / maxGap or maxSweeps < 1.
BondClosureReport closeBondGaps(Agglomerate& a, const BondClosureOptions& options = {});

}  // namespace grainlab::packing
