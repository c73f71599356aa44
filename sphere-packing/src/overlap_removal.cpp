// Removal of residual sub-sphere overlaps (overlap_removal.h).
#include "grainlab/packing/overlap_removal.h"

#include <algorithm>
#include <cmath>

#include "sphere_grid.h"

namespace grainlab::packing {

double removeSubSphereOverlaps(Agglomerate& a, OverlapRemoval policy) {
  const std::size_t n = a.size();
  if (n < 2) return 0.0;
  std::vector<double> r = a.radii;
  double worstPair = 0;  // largest δ/(ri + rj)
  {
    detail::SphereGrid grid(a.centers, a.radii);
    for (std::size_t i = 0; i < n; ++i) {
      grid.forNeighbours(a.centers[i], 2.0 * grid.maxRadius(), [&](int jj) {
        const auto j = static_cast<std::size_t>(jj);
        if (j == i) return;
        const double d = (a.centers[i] - a.centers[j]).norm();
        const double s = a.radii[i] + a.radii[j];
        if (d < s) {
          r[i] = std::min(r[i], a.radii[i] * d / s);
          worstPair = std::max(worstPair, (s - d) / s);
        }
      });
    }
  }
  if (policy == OverlapRemoval::Uniform) {
    if (worstPair <= 0) return 0.0;
    const double f = 1.0 - worstPair * (1.0 + 1e-9);
    for (double& x : a.radii) x *= f;
    return 1.0 - f;
  }
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, 1.0 - r[i] / a.radii[i]);
  a.radii = std::move(r);
  return worst;
}

}  // namespace grainlab::packing
