/// @file specimen.h
/// @brief Whole specimens: agglomerates for every grain of a label volume (TBB parallel), and the
/// seed ch. 7 procedure replacing the rigid spheres of a DEM packing by rotated, scaled BPM templates.
#pragma once
#include <cstdint>
#include <vector>

#include "grainlab/packing/cubic.h"
#include "grainlab/packing/hcp.h"
#include "grainlab/packing/random_packing.h"

namespace grainlab::packing {

struct SpecimenOptions {
  PackingKind kind = PackingKind::Hcp;
  HcpOptions hcp;        ///< hcp.radius = 0: per grain defaultHcpRadius (10 spheres per smallest width)
  CubicOptions cubic;
  RandomPackingOptions random;  ///< random.rmin = 0: per grain defaultHcpRadius
  /// A grain too small for its radius gets one volume-equivalent sphere instead of an error.
  bool singleSphereFallback = true;
  std::size_t minVoxels = 1;    ///< labels with fewer voxels are skipped
};

/// One agglomerate per label > 0 (ascending label id), built in parallel; Agglomerate::grainId = label.
std::vector<Agglomerate> packAllLabels(const LabelVolume& labels, const SpecimenOptions& options);

/// Report of resolveOverlaps().
struct OverlapReport {
  std::size_t spheresRemoved = 0;   ///< sub-spheres removed because they overlapped another agglomerate
  std::size_t bondsRemoved = 0;     ///< bonds of the removed spheres
  std::size_t bondsAdded = 0;       ///< bridging bonds added to keep each agglomerate connected
  double maxOverlapBefore = 0;      ///< largest overlap / smaller radius between agglomerates before
  double maxOverlapAfter = 0;       ///< same after (<= tolerance)
};

/// Neighbouring grains of a label volume touch, so their agglomerates' boundary sub-spheres overlap
/// (by up to a sphere diameter): a DEM would see huge initial contact forces. This removes, pair by
/// pair (largest overlap first), the sub-sphere with fewer bonds of any two spheres of *different*
/// agglomerates whose overlap exceeds `tolerance` × the smaller radius, drops its bonds, and reconnects
/// each agglomerate (ConnectivityFix::Reconnect). Agglomerates never lose their last sphere. Fidelity
/// counts (sphereCount, bondCount) are updated; volume measures are not recomputed.
OverlapReport resolveOverlaps(std::vector<Agglomerate>& agglomerates, double tolerance = 0.01);

/// Seed ch. 7: every rigid sphere (centre, radius) becomes one of the templates (chosen at random),
/// rotated by a uniformly random rotation and scaled to the sphere's radius. Deterministic for a seed.
std::vector<Agglomerate> replaceSpheresWithTemplates(const std::vector<Vec3>& centers, const std::vector<double>& radii,
                                                     const std::vector<RandomTemplate>& templates, std::uint64_t seed = 1);

/// A uniformly distributed random rotation (Shoemake) from three uniform numbers in [0, 1).
Quat uniformRotation(double u1, double u2, double u3);

}  // namespace grainlab::packing
