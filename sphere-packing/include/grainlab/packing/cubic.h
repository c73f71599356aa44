/// @file cubic.h
/// @brief Cubic agglomerate (seed Agglomerate_1): one sphere per voxel (diameter = voxel size), with
/// interior voxels merged into coarse spheres on fully interior blocks.
///
/// Coarsening: for level L = levels .. 1, blocks of factor^L voxels aligned to the cropped grain box
/// offset by `boundaryLayers` voxels (the first voxel that can be interior)
/// whose voxels are all interior (inside and at least `boundaryLayers` voxels from the outside, 6-
/// neighbour erosion) and not yet used by a coarser block become one sphere of diameter factor^L * h at
/// the block centre. Remaining voxels keep spheres of diameter h. Blocks tile the voxels, so the lattice
/// volume sum (2r)^3 equals the voxel volume exactly at every level. Touching spheres are bonded
/// (face neighbours of equal size; a coarse sphere and the small sphere at the centre of its faces).
#pragma once
#include "grainlab/packing/agglomerate.h"
#include "grainlab/packing/bonds.h"
#include "grainlab/packing/fidelity.h"
#include "grainlab/packing/shape.h"

namespace grainlab::packing {

struct CubicOptions {
  int factor = 3;          ///< coarse block edge in units of the next finer level (>= 2)
  int levels = 1;          ///< coarsening levels (0 = one sphere per voxel)
  int boundaryLayers = 1;  ///< voxel layers at the surface always kept at voxel size (>= 0)
  double bondGapTolerance = 0.02;
  double bondRadiusMultiplier = 1.0;
  ConnectivityFix fix = ConnectivityFix::Reconnect;
  bool computeFidelity = true;
  FidelityOptions fidelity;
};

/// Cubic agglomerate of the set voxels of a mask (isotropic voxels required: Value error otherwise).
Agglomerate packCubic(const Mask& grain, const CubicOptions& options = {});
/// Cubic agglomerate of label `id`.
Agglomerate packCubic(const LabelVolume& labels, std::int32_t id, const CubicOptions& options = {});

}  // namespace grainlab::packing
