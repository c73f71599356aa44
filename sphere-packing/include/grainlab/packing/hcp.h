/// @file hcp.h
/// @brief Hexagonal close packing of equal spheres clipped to a grain (seed Agglomerate_2/3).
///
/// Lattice (sphere diameter d = 2r, touching): layer A sites i*a1 + j*a2 with a1 = (d,0,0),
/// a2 = (d/2, d*sqrt(3)/2, 0); layer B shifted by (d/2, d/(2 sqrt 3), 0); layers ABAB... at height
/// d*sqrt(2/3). The lattice frame is rotated by `rotation` (Orientation::Fixed) or onto the grain's
/// principal axes (largest -> lattice x, then y, z = stacking direction), and a site sits at the grain
/// centroid plus `offset`. Sites are kept by the signed distance of the grain (KeepRule):
///  - CentreInside: sdf(centre) < 0;
///  - VolumeInside: the fraction of the sphere volume inside the grain (estimated from sdf at the centre
///    and 64 interior sample points when |sdf(centre)| < r) >= minVolumeFraction.
/// Bonds between spheres whose gap <= bondGapTolerance * r (every touching neighbour: 12 in the bulk).
/// Connectivity: ConnectivityFix applied after bonding (default Reconnect).
#pragma once
#include "grainlab/packing/agglomerate.h"
#include "grainlab/packing/bonds.h"
#include "grainlab/packing/fidelity.h"
#include "grainlab/packing/shape.h"

namespace grainlab::packing {

enum class Orientation { Fixed, PrincipalAxes };
enum class KeepRule { CentreInside, VolumeInside };

struct HcpOptions {
  double radius = 0;                         ///< m, sub-sphere radius (> 0, required)
  Orientation orientation = Orientation::PrincipalAxes;
  Quat rotation = Quat::Identity();          ///< lattice -> world rotation for Orientation::Fixed
  Vec3 offset = Vec3::Zero();                ///< m, lattice site position relative to the grain centroid
  KeepRule keep = KeepRule::CentreInside;
  double minVolumeFraction = 0.5;            ///< for KeepRule::VolumeInside, in (0, 1]
  double bondGapTolerance = 0.02;            ///< bond if gap <= this * r
  double bondRadiusMultiplier = 1.0;         ///< stored in every Bond
  ConnectivityFix fix = ConnectivityFix::Reconnect;
  /// Radius too large for the grain (no site kept, or 4/3 pi r^3 > grain volume): false -> Value error
  /// naming "radius"; true -> one sphere of the grain's volume-equivalent radius at its centroid.
  bool singleSphereFallback = false;
  bool computeFidelity = true;
  FidelityOptions fidelity;
};

/// Hcp agglomerate of an analytic or voxel shape.
Agglomerate packHcp(const Shape& grain, const HcpOptions& options);
/// Hcp agglomerate of the set voxels of a mask (physical frame of the mask).
Agglomerate packHcp(const Mask& grain, const HcpOptions& options);
/// Hcp agglomerate of label `id` (Agglomerate::grainId = id).
Agglomerate packHcp(const LabelVolume& labels, std::int32_t id, const HcpOptions& options);

/// Default sub-sphere radius: 10 spheres across the grain's smallest width (2 * principalSemiAxes.z()),
/// i.e. r = principalSemiAxes.z() / 10 (the "10 spheres per smallest diameter").
double defaultHcpRadius(const Shape& grain);

/// Lattice -> world rotation used for a grain (principal axes or the fixed rotation).
Mat3 hcpLatticeFrame(const Shape& grain, const HcpOptions& options);

}  // namespace grainlab::packing
