/// @file tracking.h
/// @brief Per-grain tracking during a DEM run: displacement and cumulative rotation from the start,
/// fragments of broken agglomerates, the seed's fracture flag, the Love–Weber stress tensor per grain
/// and contact-force network snapshots.
///
/// - Grain position: centroid of its spheres (volume weighted). Rotation: for a single sphere its
///   orientation quaternion times the inverse of the initial one; for an agglomerate the best-fit
///   rotation (Kabsch / Horn quaternion method) of its sphere positions about the centroids.
/// - Fragments: connected components of the intact bonds of the grain (a sphere without intact bonds
///   is a fragment of its own); fragmentCount = number of components.
/// - Fractured (seed ch. 7): at least `fractureThreshold` (5 %) of the grain's initial bonds broke.
/// - Love–Weber stress (compression positive): σ̄ = −(1/V) sym(Σ_c f_c ⊗ (x_c − x_g)) over the contacts
///   of the grain with other grains and walls (intra-grain bonds excluded); f_c is the force on the
///   grain at contact point x_c, V the grain volume 4/3 π R³ of its equivalent sphere.
#pragma once
#include <cstdint>
#include <vector>

#include "grainlab/core/types.h"
#include "grainlab/dem/specimen.h"

namespace grainlab::dem {

class Simulation;

struct GrainState {
  std::vector<Vec3> position;       ///< m, current centroid
  std::vector<Vec3> displacement;   ///< m, from the start
  std::vector<Quat> rotation;       ///< rotation relative to the start (unit)
  std::vector<int> fragments;       ///< number of bond-graph components (1 for an intact agglomerate / sphere)
  std::vector<double> brokenFraction;  ///< broken / initial bonds (0 for spheres)
  std::vector<std::uint8_t> fractured; ///< brokenFraction >= threshold
  std::vector<Mat3> stress;         ///< Love–Weber stress (Pa, compression positive)
  double fracturedFraction = 0;     ///< fraction of agglomerates (grains with bonds) fractured
  double brokenBondFraction = 0;    ///< broken / initial bonds over the specimen
};

/// A contact of the force network.
struct ContactForce {
  Vec3 a, b;                 ///< centres of the two spheres (for a wall contact b = contact point)
  Vec3 force;                ///< force on the second body (N)
  double normalForce = 0;    ///< |f·n| (N)
  std::int32_t wall = -1;    ///< wall index or -1
};

class GrainTracker {
 public:
  /// Records the initial state of every grain of the specimen (call before the run starts).
  GrainTracker(const Specimen& specimen, double fractureThreshold = 0.05);
  /// The grains' state now. `withStress` also computes the Love–Weber stresses (needs a contact
  /// snapshot: O(contacts)).
  GrainState state(const Simulation& sim, bool withStress = true) const;
  std::size_t grainCount() const { return mInitialCentroid.size(); }

 private:
  const Specimen* mSpec;
  double mThreshold;
  std::vector<Vec3> mInitialCentroid;
  std::vector<std::vector<Vec3>> mInitialRel;   ///< sphere positions relative to centroid (agglomerates)
  std::vector<Quat> mInitialOrientation;        ///< single spheres
};

/// Connected components of the intact bonds among `particles` (engine indices); returns the
/// component label of each, labels 0..count-1, and the count.
int bondComponents(const Bonds& bonds, const std::vector<Index>& particles, std::vector<int>& label);

/// Best-fit rotation R (as a unit quaternion) minimising Σ |R p_i − q_i|² (Horn 1987).
Quat bestFitRotation(const std::vector<Vec3>& p, const std::vector<Vec3>& q);

/// The contact-force network now (pairs and wall contacts).
std::vector<ContactForce> contactNetwork(const Simulation& sim);

}  // namespace grainlab::dem
