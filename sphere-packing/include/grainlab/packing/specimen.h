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

/// Seed ch. 7: every rigid sphere (centre, radius) becomes one of the templates (chosen at random),
/// rotated by a uniformly random rotation and scaled to the sphere's radius. Deterministic for a seed.
std::vector<Agglomerate> replaceSpheresWithTemplates(const std::vector<Vec3>& centers, const std::vector<double>& radii,
                                                     const std::vector<RandomTemplate>& templates, std::uint64_t seed = 1);

/// A uniformly distributed random rotation (Shoemake) from three uniform numbers in [0, 1).
Quat uniformRotation(double u1, double u2, double u3);

}  // namespace grainlab::packing
