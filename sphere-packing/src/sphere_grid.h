// Private: uniform cell grid over sphere centres for neighbour and nearest-surface queries.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "grainlab/core/types.h"

namespace grainlab::packing::detail {

class SphereGrid {
 public:
  SphereGrid(const std::vector<Vec3>& centers, const std::vector<double>& radii, double gapTolerance = 0.0)
      : mCenters(centers), mRadii(radii) {
    for (double r : radii) mMaxR = std::max(mMaxR, r);
    for (const Vec3& c : centers) mBox.expand(c);
    mCell = std::max(2.0 * mMaxR * (1.0 + gapTolerance), 1e-300);
    const Vec3 e = mBox.extent() / mCell;
    // keep the grid to at most ~8 cells per sphere
    const double maxCells = 8.0 * double(std::max<std::size_t>(centers.size(), 1)) + 64.0;
    double cells = (e.x() + 1) * (e.y() + 1) * (e.z() + 1);
    if (cells > maxCells) mCell *= std::cbrt(cells / maxCells);
    for (int a = 0; a < 3; ++a) mN[a] = std::max(1, static_cast<int>(std::floor(mBox.extent()[a] / mCell)) + 1);
    const std::size_t total = std::size_t(mN[0]) * mN[1] * mN[2];
    mStart.assign(total + 1, 0);
    std::vector<std::size_t> cellOf(centers.size());
    for (std::size_t i = 0; i < centers.size(); ++i) {
      cellOf[i] = cellIndex(cellCoord(centers[i]));
      mStart[cellOf[i] + 1]++;
    }
    for (std::size_t c = 0; c < total; ++c) mStart[c + 1] += mStart[c];
    mItems.resize(centers.size());
    std::vector<std::size_t> fill(mStart.begin(), mStart.end() - 1);
    for (std::size_t i = 0; i < centers.size(); ++i) mItems[fill[cellOf[i]]++] = static_cast<int>(i);
  }

  double maxRadius() const { return mMaxR; }
  double cellSize() const { return mCell; }

  /// Calls fn(j) for every sphere whose centre may lie within `reach` of p.
  template <typename Fn>
  void forNeighbours(const Vec3& p, double reach, Fn&& fn) const {
    if (mCenters.empty()) return;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(0, static_cast<int>(std::floor((p[a] - reach - mBox.min[a]) / mCell)));
      hi[a] = std::min(mN[a] - 1, static_cast<int>(std::floor((p[a] + reach - mBox.min[a]) / mCell)));
      if (lo[a] > hi[a]) return;
    }
    for (int k = lo[2]; k <= hi[2]; ++k)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int i = lo[0]; i <= hi[0]; ++i) {
          const std::size_t c = cellIndex({i, j, k});
          for (std::size_t n = mStart[c]; n < mStart[c + 1]; ++n) fn(mItems[n]);
        }
  }

  /// min_i (|p - c_i| - r_i): signed distance to the union of spheres (exact outside it).
  double unionDistance(const Vec3& p) const {
    if (mCenters.empty()) return std::numeric_limits<double>::infinity();
    double best = std::numeric_limits<double>::infinity();
    // distance from p to the grid box: no sphere is closer than that minus maxR
    double reach = mCell;
    const double boxDist = (p - p.cwiseMax(mBox.min).cwiseMin(mBox.max)).norm();
    reach = std::max(reach, boxDist + mCell);
    const double maxReach = boxDist + mBox.extent().norm() + mCell;
    while (true) {
      forNeighbours(p, reach, [&](int j) { best = std::min(best, (p - mCenters[j]).norm() - mRadii[j]); });
      // every sphere not visited has its centre farther than `reach` from p
      if (best <= reach - mMaxR || reach >= maxReach) break;
      reach *= 2.0;
    }
    return best;
  }

 private:
  Vec3i cellCoord(const Vec3& p) const {
    Vec3i c;
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>(std::floor((p[a] - mBox.min[a]) / mCell)), 0, mN[a] - 1);
    return c;
  }
  std::size_t cellIndex(const Vec3i& c) const { return std::size_t(c.x()) + std::size_t(mN[0]) * (std::size_t(c.y()) + std::size_t(mN[1]) * c.z()); }

  const std::vector<Vec3>& mCenters;
  const std::vector<double>& mRadii;
  Aabb mBox;
  double mMaxR = 0;
  double mCell = 1;
  int mN[3] = {1, 1, 1};
  std::vector<std::size_t> mStart;
  std::vector<int> mItems;
};

}  // namespace grainlab::packing::detail
