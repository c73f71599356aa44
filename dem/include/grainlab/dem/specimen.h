/// @file specimen.h
/// @brief Building a DEM specimen from a grain table / an experiment bundle's scan_000: one rigid
/// sphere per grain, or one bonded agglomerate per grain (hcp template of grainlab::packing), with
/// radii optionally scaled to a target void ratio.
///
/// Agglomerates: an hcp lattice (random orientation per grain, seeded) clipped to the sphere of radius
/// R − r_sub about the grain centre (so the sub-spheres stay within the grain's sphere); sub-sphere
/// density is scaled so the agglomerate has the grain's mass.
///
/// Void ratio of spheres in a container of volume V: e = (V − Vs)/Vs, Vs = Σ 4/3 π r³. Scaling every
/// radius by s = (V / ((1 + e_target) Vs))^(1/3) gives e_target exactly (positions unchanged).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "grainlab/dem/bonds.h"
#include "grainlab/packing/agglomerate.h"
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/scene.h"

namespace grainlab::dem {

/// Void ratio of spheres (radii) in a container volume (m^3). Value error if radii empty or V <= Vs... no:
/// returns (V - Vs)/Vs, which may be negative for overlapping specimens.
double voidRatio(const std::vector<double>& radii, double containerVolume);
/// Radii scaled uniformly to reach `targetVoidRatio` in `containerVolume` (> 0); returns the factor in *scale.
std::vector<double> radiiForVoidRatio(const std::vector<double>& radii, double containerVolume, double targetVoidRatio,
                                      double* scale = nullptr);

struct SpecimenOptions {
  bool agglomerates = false;       ///< false: one sphere per grain; true: one hcp agglomerate per grain
  double subRadius = 0;            ///< m; agglomerate sub-sphere radius (0: grain radius / 4)
  double targetVoidRatio = 0;      ///< 0: keep the scan radii
  double density = 2650;           ///< kg/m^3 (grain material). Agglomerate sub-sphere masses are scaled
                                   ///< so that each agglomerate has the mass of its grain.
  BondSpec bondTemplate;           ///< kind, kn, ks (per area), radius multiplier of agglomerate bonds
  double bondModulus = 0;          ///< Pa; > 0: per bond kn = E/(Ra+Rb), ks = kn / bondStiffnessRatio
  double bondStiffnessRatio = 2.5;
  double tensileMean = 750e6, tensileSd = 175e6;  ///< per-agglomerate strength draw (Pa)
  double shearMean = 750e6, shearSd = 175e6;
  std::uint64_t seed = 1;
  /// Agglomerate template for grains from a scan: "hcp" (lattice clipped to each grain's sphere) or
  /// "random" (one BPM random dense packing, packing::makeRandomTemplate, made once for the mean grain
  /// diameter with Rmin = subRadius and Rmax = rmaxOverRmin · Rmin, then placed in every grain scaled to
  /// its radius with a random rotation, as the seed's SSP_n templates: every agglomerate has the same
  /// sphere count).
  std::string agglomerateTemplate = "hcp";
  double rmaxOverRmin = 1.2;
  /// Random template only: before the overlap removal, move the template's sub-sphere centres until every
  /// bonded pair touches (packing::closeBondGaps; PFC's BPM genesis installs the parallel bonds at the
  /// contacts, seed ch. 6 and 7 "parallel bonds were assigned at the contact points"). false: the overlap
  /// removal alone, which leaves ~85 % of the bonded pairs apart (sessions 2-5). The model key
  /// specimen.close_bond_gaps (default 1) sets it in makeSpecimenOptions.
  bool closeBondGaps = false;
};

/// Removes the residual overlaps a random (BPM) packing leaves between its sub-spheres: each radius
/// becomes min(r_i, min_j r_i d_ij / (r_i + r_j)) over the spheres j it overlaps, so no pair overlaps
/// afterwards (r_i' + r_j' <= d_ij) and the most overlapped pairs just touch. Without it the linear
/// contacts of bonded sub-spheres start with locked-in forces: with the seed's kn = 8e6 N/m a 5 %-of-Rmin
/// overlap at Rmin = 0.045 mm is 18 N, ~4x a 750 MPa parallel bond's strength, and bonds break at rest.
/// Bonds are kept (a bonded pair left with a small gap starts at zero bond force). Returns the largest
/// relative radius reduction. Same as packing::removeSubSphereOverlaps(a, OverlapRemoval::PerSphere), the one
/// overlap policy also used by single-particle crushing.
double removeInitialOverlaps(packing::Agglomerate& a);

/// A scene plus the grain <-> particle bookkeeping the trackers need.
struct Specimen {
  Scene scene;
  std::vector<std::int64_t> grainIds;          ///< bundle ids, one per grain
  std::vector<double> grainRadius;             ///< equivalent-sphere radius used (m)
  std::vector<std::vector<std::int64_t>> members;  ///< particle user ids (Particles::id) of each grain
  std::vector<std::int32_t> grainOfParticleId; ///< grain index of particle user id k (ids are 0..n-1)
  std::vector<std::size_t> initialBonds;       ///< bonds of each grain at the start
  double radiusScale = 1.0;                    ///< factor applied to the scan radii
  bool agglomerates = false;
  std::size_t grainCount() const { return grainIds.size(); }
};

/// A specimen of prebuilt agglomerates (e.g. shape-faithful ones from packing::packHcp of CT labels):
/// grain g = agglomerates[g] with bundle id ids[g] (ids empty: Agglomerate::grainId, or g when < 0).
/// Sub-sphere density = options.density × Fidelity::densityFactor (when > 0) so that each agglomerate
/// carries its grain's mass; grainRadius = volume-equivalent radius of Fidelity::grainVolume (or of the
/// spheres when 0). Bond stiffness/strength as in buildSpecimen (bondTemplate, bondModulus, strengths).
Specimen specimenFromAgglomerates(const std::vector<packing::Agglomerate>& agglomerates,
                                  const std::vector<std::int64_t>& ids, const SpecimenOptions& options);

/// Builds the specimen from a scan (no walls are added). Value error for an empty scan or a
/// sub-sphere radius too large for a grain.
Specimen buildSpecimen(const Scan& scan, const SpecimenGeometry& geometry, const SpecimenOptions& options);

}  // namespace grainlab::dem
