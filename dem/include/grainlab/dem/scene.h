/// @file scene.h
/// @brief The DEM scene: particles, bonds and walls (plain data, no global state).
#pragma once
#include <vector>

#include "grainlab/dem/bonds.h"
#include "grainlab/dem/particles.h"
#include "grainlab/dem/walls.h"
#include "grainlab/packing/agglomerate.h"

namespace grainlab::dem {

struct Scene {
  Particles particles;
  Bonds bonds;
  std::vector<Wall> walls;

  Index addSphere(const SphereSpec& s) { return particles.add(s); }
  Index addBond(const BondSpec& b) { return bonds.add(b, particles); }
  Index addWall(Wall w);
  /// Adds an agglomerate (spheres + parallel bonds with `bondTemplate`'s kind/stiffness/strength;
  /// each bond's radius multiplier comes from the agglomerate). Sets agglomerate id on spheres and
  /// bonds. Returns the index of its first sphere.
  Index addAgglomerate(const packing::Agglomerate& a, std::int32_t agglomerateId, double density,
                       const BondSpec& bondTemplate, const Vec3& offset = Vec3::Zero());
  /// Bounding box of the spheres (with radii).
  Aabb bounds() const;
  /// Sorts particles along a Morton curve of cells of size `cell` (0 => 2 × max radius); remaps
  /// bonds. Returns perm (new index k = old perm[k]). Call before building a Simulation.
  std::vector<Index> sortSpatially(double cell = 0);
  /// Throws Value error for NaN/Inf state or inconsistent bonds/walls.
  void validate() const;
};

}  // namespace grainlab::dem
