/// @file grain_table.h
/// @brief Per-label measurements of a label volume and the grains.csv table.
///
/// For every label id > 0: voxel count and volume, equivalent radius (3V/4pi)^(1/3), centroid,
/// inscribed sphere (maximum of the label's own Euclidean distance map, i.e. distance to the nearest
/// voxel of another label or pore, refined to sub-voxel by a parabola through the maximum and its
/// axis neighbours), principal axes and semi-axis lengths of the inertia-equivalent ellipsoid
/// (a_i = sqrt(5 lambda_i) of the second-moment matrix), surface area by the Crofton formula on 13
/// lattice directions, Wadell sphericity pi^(1/3) (6V)^(2/3) / A, bounding box and a
/// touches-boundary flag. Lengths are SI, positions in the volume's physical frame.
#pragma once
#include <limits>
#include <string>
#include <vector>

#include "grainlab/core/csv.h"
#include "grainlab/core/volume.h"

namespace grainlab::imaging {

struct GrainRecord {
  int id = 0;
  std::int64_t voxels = 0;
  double volume = 0.0;             ///< m^3: grey-mass volume when a grey volume is given, else voxels * h^3
  double voxelVolume = 0.0;        ///< m^3: voxels * h^3
  double equivalentRadius = 0.0;   ///< m
  Vec3 centroid = Vec3::Zero();    ///< m, physical frame
  double inscribedRadius = 0.0;    ///< m
  Vec3 inscribedCentre = Vec3::Zero();  ///< m
  Vec3 axisLengths = Vec3::Zero(); ///< m: semi-axes of the inertia-equivalent ellipsoid, descending
  Mat3 axes = Mat3::Identity();    ///< columns: unit principal directions matching axisLengths
  double surfaceArea = 0.0;        ///< m^2 (Crofton estimate)
  double sphericity = 0.0;         ///< Wadell, 1 for a sphere
  Vec3i bboxMin = Vec3i::Zero(), bboxMax = Vec3i::Zero();  ///< voxel indices, inclusive
  bool touchesBoundary = false;
  int coordination = 0;            ///< filled from contacts (setCoordination)
};

struct GrainTableOptions {
  bool inscribed = true;  ///< compute the per-label distance maps (most of the cost)
  /// Subtracted from the distance-map maximum (voxel units): the map measures the distance to the
  /// nearest outside voxel CENTRE, the surface lies about half-way (calibrated on spheres, docs).
  double inscribedOffset = 0.05;
  /// RMS residual (voxels) below which the cone fit of the distance-map peak is accepted (the
  /// default accepts it nearly always: on ridge-like maxima, e.g. ellipsoids, it overestimates by
  /// up to ~0.7 voxel; on rounded grains it removes the ~0.4 voxel lattice bias).
  double coneFitTolerance = 1.0;
  /// Grey levels of pore and grain for the grey-mass volume; NaN = phaseLevels() (interior medians).
  double poreLevel = std::numeric_limits<double>::quiet_NaN();
  double grainLevel = std::numeric_limits<double>::quiet_NaN();
  int shell = 2;          ///< voxels of pore around each label included in its grey mass
};

/// Measures every label (ids need not be contiguous; missing ids are skipped). Records are sorted by id.
/// Negative labels: Value error.
///
/// With `grey` (same dims; the unfiltered scan is best) the volume is the grey mass
/// sum((g - pore) / (grain - pore)) over the label and the pore voxels within `shell` voxels of it
/// (each pore voxel goes to its nearest label): blur conserves this mass, so the estimate is free
/// of the threshold bias and of the necks that blur adds at contacts.
std::vector<GrainRecord> measureGrains(const LabelVolume& labels, const GrainTableOptions& options = {},
                                       const Volume<float>* grey = nullptr);

/// grains.csv columns: id, volume, equivalent_radius, x, y, z, inscribed_radius,
/// coordination_number, voxels, voxel_volume, inscribed_x/y/z, axis_a/b/c, axis1_x..axis3_z, surface_area,
/// sphericity, bbox_min_x..bbox_max_z (m, voxel faces), touches_boundary.
Table grainTable(const std::vector<GrainRecord>& grains, const LabelVolume& labels);
/// Writes grainTable() atomically.
void writeGrainCsv(const std::string& path, const std::vector<GrainRecord>& grains, const LabelVolume& labels);

}  // namespace grainlab::imaging
