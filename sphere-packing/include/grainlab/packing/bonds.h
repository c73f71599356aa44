/// @file bonds.h
/// @brief Bonds between touching sub-spheres and the bond-graph connectivity check / fix.
///
/// Two spheres i, j are bonded when their surface gap |c_i - c_j| - (r_i + r_j) is at most
/// gapTolerance * min(r_i, r_j) (overlapping spheres are always bonded). A uniform cell grid
/// (cell = 2 r_max + tolerance) makes the search O(N).
#pragma once
#include <cstddef>
#include <vector>

#include "grainlab/packing/agglomerate.h"

namespace grainlab::packing {

struct BondOptions {
  double gapTolerance = 0.02;      ///< bond if gap <= gapTolerance * min(r_i, r_j) (dimensionless, >= 0)
  double radiusMultiplier = 1.0;   ///< parallel-bond radius multiplier stored in every Bond (> 0)
};

/// All bonds (i < j, sorted) between touching or near-touching spheres.
std::vector<Bond> findBonds(const std::vector<Vec3>& centers, const std::vector<double>& radii,
                            const BondOptions& options = {});

/// What to do with spheres not connected to the largest bond-graph component.
enum class ConnectivityFix {
  None,       ///< report only (Fidelity::componentsBefore), leave the agglomerate as is
  DropSmall,  ///< remove every sphere outside the largest component (Fidelity::spheresDropped)
  Reconnect,  ///< add, per smaller component, one bond between its sphere and the nearest sphere of
              ///< another component (smallest surface gap) until the graph is connected (Fidelity::bondsAdded)
};
const char* connectivityFixName(ConnectivityFix f);

/// Component id (0 = largest component) of each sphere of a bond graph; returns the component count.
int bondComponents(std::size_t sphereCount, const std::vector<Bond>& bonds, std::vector<int>& component);

/// Applies the fix to `agg` (bonds must be set) and records componentsBefore / spheresDropped /
/// bondsAdded in agg.fidelity. Bonds added by Reconnect use `radiusMultiplier`.
void fixConnectivity(Agglomerate& agg, ConnectivityFix fix, double radiusMultiplier = 1.0);

/// Coordination histogram ([n] = spheres with n bonds) of a bond graph.
std::vector<int> coordinationHistogram(std::size_t sphereCount, const std::vector<Bond>& bonds);

}  // namespace grainlab::packing
