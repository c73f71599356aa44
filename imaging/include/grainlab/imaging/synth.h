/// @file synth.h
/// @brief Synthetic tomography of packed grains with known truth (phantoms for every imaging test).
///
/// synthesizePacking() settles grains (spheres, ellipsoids or star-shaped "blobs" with radial
/// Legendre harmonics) under gravity in a cylindrical mold by position-based relaxation, so that
/// neighbours touch (surface gap ~0); rasterises them with partial-volume edges (supersampling of
/// boundary voxels), blurs with a Gaussian point-spread function, optionally adds ring artefacts
/// around the mold axis and Gaussian noise at a given SNR, and returns the grey volume, the truth
/// label volume and a truth table. A second scan applies known rigid motions (one common
/// translation plus a random translation and rotation per grain) and breaks one or more grains into
/// fragments that separate slightly. Everything is deterministic for a given seed.
///
/// Units: lengths in the options are in VOXELS (phantom design); every output (centres, radii,
/// volumes, translations) is in SI units in the volume's physical frame
/// (voxel (i,j,k) centre = origin + (i,j,k) * voxelSize).
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "grainlab/core/csv.h"
#include "grainlab/core/types.h"
#include "grainlab/core/volume.h"

namespace grainlab::imaging {

enum class GrainShape { Sphere, Ellipsoid, Blob, Mixed };
const char* grainShapeName(GrainShape s);
/// Parses "sphere", "ellipsoid", "blob", "mixed" (Value error otherwise).
GrainShape parseGrainShape(const std::string& s);

struct SynthOptions {
  int grainCount = 30;         ///< grains requested (fewer may fit when dims are fixed; see SynthResult)
  double radiusMin = 8.0;      ///< voxels: smallest equivalent radius
  double radiusMax = 12.0;     ///< voxels: largest equivalent radius
  GrainShape shape = GrainShape::Sphere;
  double aspectMax = 1.6;      ///< ellipsoids: largest/smallest semi-axis ratio (uniform in [1, aspectMax])
  /// Ellipsoids, when > 0: the adjacent semi-axis ratios L/I and I/S are each drawn uniform in
  /// [ratioMin, ratioMax] (clearly triaxial, sand-like grains; aspectMax is then unused).
  double ratioMin = 0.0;
  double ratioMax = 0.0;       ///< upper end of the adjacent ratios (>= ratioMin) when ratioMin > 0
  double blobAmplitude = 0.18; ///< blobs: relative amplitude of the radial harmonics (< 0.5)
  /// Volume dimensions; 0 = automatic (cylinder sized for the grains at ~55 % solid fraction,
  /// height trimmed to the settled packing).
  int nx = 0, ny = 0, nz = 0;
  double margin = 4.0;         ///< voxels between the mold wall and the volume border
  double voxelSize = 1e-5;     ///< m per voxel (output frame)
  Vec3 origin = Vec3::Zero();  ///< m: physical position of voxel (0,0,0)
  bool cylinder = true;        ///< cylindrical mold (axis along z); false = rectangular box
  double contactGap = 0.0;     ///< voxels: surface gap the relaxation leaves between touching grains
  int relaxIterations = 600;   ///< settling iterations (gravity + overlap projection)
  // Image formation
  double grainValue = 1.0;       ///< grey value of grain material
  double backgroundValue = 0.0;  ///< grey value of pores / air
  int supersample = 4;           ///< sub-samples per axis for partial volume of boundary voxels
  double blurSigma = 0.8;        ///< voxels: Gaussian PSF (0 = none)
  double snr = 5.0;              ///< (grain - background) / noise sigma; <= 0 or inf = no noise
  double ringAmplitude = 0.0;    ///< ring artefacts: amplitude relative to the contrast (0 = none)
  int ringCount = 6;             ///< number of rings (random radii around the mold axis)
  // Second scan
  bool secondScan = true;
  double commonTranslation = 2.0;  ///< voxels: length of the translation common to all grains
  double maxTranslation = 1.5;     ///< voxels: per-grain random translation (ball radius)
  double maxRotationDeg = 8.0;     ///< per-grain random rotation angle bound
  int splitGrains = 1;             ///< grains broken in scan 2
  int fragments = 2;               ///< fragments per broken grain (>= 2)
  double fragmentSeparation = 2.0; ///< voxels: how far each fragment moves away from the break
  std::uint64_t seed = 1;
  /// Seed of the image noise only (0 = derived from `seed`): the same packing and motions with an
  /// independent noise realisation (Monte Carlo of a tracker on one geometry).
  std::uint64_t noiseSeed = 0;
};

/// Truth for one grain in one scan (SI units, physical frame).
struct SynthGrain {
  int id = 0;
  GrainShape shape = GrainShape::Sphere;
  Vec3 centre = Vec3::Zero();   ///< m: centre of the shape (= centroid for spheres/ellipsoids)
  Vec3 centroid = Vec3::Zero(); ///< m: centroid of the rasterised (partial-volume) grain
  Vec3 radii = Vec3::Zero();    ///< m: semi-axes (sphere: r,r,r; blob: base radius r0 each)
  Quat orientation = Quat::Identity();  ///< local -> physical rotation (columns of R = body axes)
  double volume = 0.0;          ///< m^3: analytic volume of the shape (blobs: quadrature)
  double voxelVolume = 0.0;     ///< m^3: partial-volume sum of the rasterised grain (truncation included)
  double equivalentRadius = 0.0;///< m: (3 V / 4 pi)^(1/3) of `volume`
  double inscribedRadius = 0.0; ///< m: radius of the largest inscribed sphere centred at `centre`
  bool touchesBoundary = false; ///< the grain is cut by the volume border
  int parentId = 0;             ///< fragments in scan 2: id of the broken grain; else 0
};

struct SynthScan {
  Volume<float> grey;
  LabelVolume labels;  ///< truth labels (voxel belongs to the grain covering >= half of it)
  std::vector<SynthGrain> grains;
};

/// Truth contact: surface gap (m, along the centre line; < 0 = overlap) for pairs closer than 2 voxels.
struct SynthContact {
  int a = 0, b = 0;
  double gap = 0.0;
  Vec3 normal = Vec3::Zero();  ///< unit normal a -> b (sphere pairs: centre line; else gradient of the shapes)
};

/// Known motion of one scan-1 grain into scan 2.
struct SynthMotion {
  int id = 0;
  Vec3 translation = Vec3::Zero();   ///< m: centre displacement
  Quat rotation = Quat::Identity();  ///< rotation about the grain centre
  double rotationDeg = 0.0;
  bool fractured = false;
  std::vector<int> fragmentIds;      ///< scan-2 label ids of the fragments
  std::vector<double> fragmentVolumes;  ///< m^3 (partial-volume sums)
};

struct SynthResult {
  SynthScan scan0;                   ///< first scan
  SynthScan scan1;                   ///< second scan (empty when !secondScan)
  std::vector<SynthContact> contacts;  ///< truth contacts of scan 0 (gap <= 2 voxels)
  std::vector<SynthMotion> motions;    ///< one per scan-0 grain
  int requested = 0;                 ///< grains requested
  double solidFraction = 0.0;        ///< grain volume / mold volume
  double cylinderRadius = 0.0;       ///< m (0 for a box)
  Vec3 cylinderAxisPoint = Vec3::Zero();  ///< m: a point on the mold axis (axis along z)
};

/// Builds the phantom. Throws Value errors for inconsistent options (radiusMin > radiusMax,
/// fragments < 2, dims too small for one grain, ...).
SynthResult synthesizePacking(const SynthOptions& options);

/// Truth table of a scan: id, volume, equivalent_radius, x, y, z, inscribed_radius,
/// coordination_number (from `contacts` with gap <= certainGap, m), then shape, radius_a/b/c,
/// quaternion qw,qx,qy,qz, centroid_x/y/z, voxel_volume, touches_boundary, parent_id.
Table truthTable(const SynthScan& scan, const std::vector<SynthContact>& contacts, double certainGap);

/// One-to-one matching of a segmentation against the truth labels (same dimensions): truth id ->
/// label id where each holds more than 50 % of the other's voxels. Truth ids left out have no such
/// partner (lost, merged or split). Background (0) is never matched.
std::map<int, int> matchLabelsByOverlap(const LabelVolume& truth, const LabelVolume& labels);

}  // namespace grainlab::imaging
