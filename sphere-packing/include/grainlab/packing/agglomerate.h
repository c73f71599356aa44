/// @file agglomerate.h
/// @brief Agglomerate: a grain represented by bonded sub-spheres (shared by packing/ and dem/).
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "grainlab/core/types.h"

namespace grainlab::packing {

enum class PackingKind { Cubic, Hcp, Random };
const char* packingKindName(PackingKind k);

/// A bond between sub-spheres i and j (indices into Agglomerate::centers).
struct Bond {
  std::int32_t i = 0;
  std::int32_t j = 0;
  double radiusMultiplier = 1.0;  ///< parallel-bond radius = multiplier * min(Ri, Rj)
};

/// Shape-fidelity measures of an agglomerate against the grain it represents.
struct Fidelity {
  double grainVolume = 0;          ///< m^3, from the voxels / analytic shape
  double latticeVolume = 0;        ///< m^3, sum of lattice cells per sphere ((2r)^3 cubic, 4*sqrt(2)*r^3 hcp)
  double sphereVolume = 0;         ///< m^3, sum of 4/3 pi r^3
  double volumeError = 0;          ///< (latticeVolume - grainVolume) / grainVolume
  double hausdorffDistance = 0;    ///< m, envelope vs grain surface
  double meanSurfaceDistance = 0;  ///< m
  double densityFactor = 1;        ///< multiply material density by this so agglomerate mass = grain mass
  std::vector<int> coordinationHistogram;  ///< [n] = number of spheres with n bonds
  // --- added by packing/ (additive) ---
  std::size_t sphereCount = 0;     ///< number of sub-spheres
  std::size_t bondCount = 0;       ///< number of bonds
  double meanCoordination = 0;     ///< 2 * bonds / spheres
  int componentsBefore = 1;        ///< bond-graph components before the connectivity fix
  int spheresDropped = 0;          ///< spheres removed by the connectivity fix (ConnectivityFix::DropSmall)
  int bondsAdded = 0;              ///< bridging bonds added by the connectivity fix (ConnectivityFix::Reconnect)
};

struct Agglomerate {
  PackingKind kind = PackingKind::Hcp;
  std::vector<Vec3> centers;   ///< m, in the volume's physical frame
  std::vector<double> radii;   ///< m
  std::vector<Bond> bonds;
  std::int32_t grainId = -1;   ///< label id it was built from (-1 if analytic)
  Fidelity fidelity;

  std::size_t size() const { return centers.size(); }
};

}  // namespace grainlab::packing
