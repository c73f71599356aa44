#include "grainlab/dem/neighbor.h"

#include <algorithm>
#include <cmath>

namespace grainlab::dem {

bool NeighborList::needsRebuild(const Particles& p, const std::vector<Wall>& walls) const {
  if (mBuilds == 0 || mX0.size() != p.size() || mWallPoint0.size() != walls.size()) return true;
  double wallMove = 0;
  for (std::size_t w = 0; w < walls.size(); ++w)
    wallMove = std::max(wallMove, (walls[w].point - mWallPoint0[w]).norm() + std::abs(walls[w].radius - mWallRadius0[w]));
  const double half = 0.5 * mSkin;
  if (wallMove >= half) return true;
  const double lim = (half - wallMove) * (half - wallMove);
  const std::size_t n = p.size();
  const double* x = p.x.data(); const double* y = p.y.data(); const double* z = p.z.data();
  for (std::size_t k = 0; k < n; ++k) {
    const double dx = x[k] - mX0[k], dy = y[k] - mY0[k], dz = z[k] - mZ0[k];
    if (dx * dx + dy * dy + dz * dz > lim) return true;
  }
  return false;
}

void NeighborList::build(const Particles& p, const std::vector<Wall>& walls, double skin, int /*threads*/) {
  mSkin = skin;
  const std::size_t n = p.size();
  mRow.swap(mRowOld); mJ.swap(mJOld); mHist.swap(mHistOld);
  const bool haveOld = mBuilds > 0 && mRowOld.size() == n + 1;
  mRow.assign(n + 1, 0);
  mJ.clear(); mHist.clear();
  if (n > 0) {
    double rmax = 0;
    Aabb box;
    for (std::size_t k = 0; k < n; ++k) {
      rmax = std::max(rmax, p.radius[k]);
      box.expand(Vec3(p.x[k], p.y[k], p.z[k]));
    }
    double cell = 2 * rmax + skin;
    Vec3 ext = box.extent();
    // cap the number of cells at ~ 4n + 64 (sparse scenes)
    auto cellsFor = [&](double c) {
      double t = 1;
      for (int d = 0; d < 3; ++d) t *= std::floor(ext[d] / c) + 1;
      return t;
    };
    while (cellsFor(cell) > 4.0 * n + 64) cell *= 1.26;
    int nc[3];
    for (int d = 0; d < 3; ++d) nc[d] = static_cast<int>(std::floor(ext[d] / cell)) + 1;
    const std::size_t ncell = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
    mCellStart.assign(ncell + 1, 0);
    mCellOf.resize(n);
    mCellNext.resize(n);  // sorted particle indices by cell
    auto cidx = [&](int a, int b, int c) { return (static_cast<std::size_t>(c) * nc[1] + b) * nc[0] + a; };
    auto& ci = mCellCoord;
    ci.resize(3 * n);
    for (std::size_t k = 0; k < n; ++k) {
      int a = std::min(nc[0] - 1, static_cast<int>((p.x[k] - box.min.x()) / cell));
      int b = std::min(nc[1] - 1, static_cast<int>((p.y[k] - box.min.y()) / cell));
      int c = std::min(nc[2] - 1, static_cast<int>((p.z[k] - box.min.z()) / cell));
      ci[3 * k] = a; ci[3 * k + 1] = b; ci[3 * k + 2] = c;
      mCellOf[k] = static_cast<std::int32_t>(cidx(a, b, c));
      mCellStart[mCellOf[k] + 1]++;
    }
    for (std::size_t c = 0; c < ncell; ++c) mCellStart[c + 1] += mCellStart[c];
    {
      auto& fill = mFill;
      fill.assign(mCellStart.begin(), mCellStart.end() - 1);
      for (std::size_t k = 0; k < n; ++k) mCellNext[fill[mCellOf[k]]++] = static_cast<std::int32_t>(k);
    }
    auto& row = mRowTmp;
    row.clear();
    const std::int32_t* sorted = mCellNext.data();
    for (std::size_t i = 0; i < n; ++i) {
      row.clear();
      const double xi = p.x[i], yi = p.y[i], zi = p.z[i], ri = p.radius[i] + skin;
      const int a = ci[3 * i], b = ci[3 * i + 1], c = ci[3 * i + 2];
      for (int dc = -1; dc <= 1; ++dc) {
        const int cc = c + dc;
        if (cc < 0 || cc >= nc[2]) continue;
        for (int db = -1; db <= 1; ++db) {
          const int bb = b + db;
          if (bb < 0 || bb >= nc[1]) continue;
          for (int da = -1; da <= 1; ++da) {
            const int aa = a + da;
            if (aa < 0 || aa >= nc[0]) continue;
            const std::size_t cell_ = cidx(aa, bb, cc);
            for (std::int32_t s = mCellStart[cell_]; s < mCellStart[cell_ + 1]; ++s) {
              const std::int32_t j = sorted[s];
              if (j <= static_cast<std::int32_t>(i)) continue;
              const double dx = p.x[j] - xi, dy = p.y[j] - yi, dz = p.z[j] - zi;
              const double rs = ri + p.radius[j];
              if (dx * dx + dy * dy + dz * dz < rs * rs) row.push_back(j);
            }
          }
        }
      }
      std::sort(row.begin(), row.end());
      const std::size_t start = mJ.size();
      mJ.insert(mJ.end(), row.begin(), row.end());
      mHist.resize(mJ.size());
      if (haveOld) {
        std::int64_t o = mRowOld[i], oe = mRowOld[i + 1];
        for (std::size_t k = start; k < mJ.size(); ++k) {
          while (o < oe && mJOld[o] < mJ[k]) ++o;
          if (o < oe && mJOld[o] == mJ[k]) mHist[k] = mHistOld[o];
          else mHist[k] = ContactHistory{};
        }
      } else {
        for (std::size_t k = start; k < mJ.size(); ++k) mHist[k] = ContactHistory{};
      }
      mRow[i + 1] = static_cast<std::int64_t>(mJ.size());
    }
  }
  // walls
  mWallRow.swap(mWallRowOld); mWallP.swap(mWallPOld); mWallHist.swap(mWallHistOld);
  const bool haveOldW = mBuilds > 0 && mWallRowOld.size() == walls.size() + 1;
  mWallRow.assign(walls.size() + 1, 0);
  mWallP.clear(); mWallHist.clear();
  for (std::size_t w = 0; w < walls.size(); ++w) {
    std::int64_t o = haveOldW ? mWallRowOld[w] : 0, oe = haveOldW ? mWallRowOld[w + 1] : 0;
    for (std::size_t k = 0; k < n; ++k) {
      double ov; Vec3 nn, cp;
      if (!walls[w].distance(p.position(k), p.radius[k], skin, ov, nn, cp)) continue;
      mWallP.push_back(static_cast<std::int32_t>(k));
      ContactHistory h{};
      while (o < oe && mWallPOld[o] < static_cast<std::int32_t>(k)) ++o;
      if (o < oe && mWallPOld[o] == static_cast<std::int32_t>(k)) h = mWallHistOld[o];
      mWallHist.push_back(h);
    }
    mWallRow[w + 1] = static_cast<std::int64_t>(mWallP.size());
  }
  mX0.assign(p.x.begin(), p.x.end());
  mY0.assign(p.y.begin(), p.y.end());
  mZ0.assign(p.z.begin(), p.z.end());
  mWallPoint0.resize(walls.size());
  mWallRadius0.resize(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) {
    mWallPoint0[w] = walls[w].point;
    mWallRadius0[w] = walls[w].radius;
  }
  ++mBuilds;
}

}  // namespace grainlab::dem
