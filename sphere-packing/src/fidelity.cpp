// Shape fidelity of an agglomerate against its grain.
#include "grainlab/packing/fidelity.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "grainlab/packing/bonds.h"
#include "sphere_grid.h"

namespace grainlab::packing {

double latticeCellVolume(PackingKind kind, double r) {
  switch (kind) {
    case PackingKind::Cubic: return 8.0 * r * r * r;
    case PackingKind::Hcp: return 4.0 * std::sqrt(2.0) * r * r * r;
    case PackingKind::Random: return 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  return 0;
}

namespace {

struct DistAcc {
  double sum = 0;
  double max = 0;
  std::size_t n = 0;
  void add(double v) {
    sum += v;
    max = std::max(max, v);
    ++n;
  }
  void join(const DistAcc& o) {
    sum += o.sum;
    max = std::max(max, o.max);
    n += o.n;
  }
};

}  // namespace

void computeFidelity(Agglomerate& agg, const Shape& grain, const FidelityOptions& o) {
  Fidelity& f = agg.fidelity;
  f.grainVolume = grain.volume;
  f.latticeVolume = 0;
  f.sphereVolume = 0;
  double rmin = std::numeric_limits<double>::infinity();
  for (double r : agg.radii) {
    f.latticeVolume += latticeCellVolume(agg.kind, r);
    f.sphereVolume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    rmin = std::min(rmin, r);
  }
  f.volumeError = grain.volume > 0 ? (f.latticeVolume - grain.volume) / grain.volume : 0.0;
  f.densityFactor = f.sphereVolume > 0 ? grain.volume / f.sphereVolume : 1.0;
  f.sphereCount = agg.size();
  f.bondCount = agg.bonds.size();
  f.meanCoordination = agg.size() ? 2.0 * double(agg.bonds.size()) / double(agg.size()) : 0.0;
  f.coordinationHistogram = coordinationHistogram(agg.size(), agg.bonds);
  f.hausdorffDistance = 0;
  f.meanSurfaceDistance = 0;
  if (!o.surfaceDistances || agg.size() == 0 || !grain.sdf) return;

  detail::SphereGrid grid(agg.centers, agg.radii);
  // (1) envelope points -> grain surface
  const int m = std::max(8, o.pointsPerSphere);
  std::vector<Vec3> dirs(m);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < m; ++k) {
    const double z = 1.0 - 2.0 * (k + 0.5) / m, rho = std::sqrt(1.0 - z * z);
    dirs[k] = Vec3(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
  }
  const double maxR = grid.maxRadius();
  // Exterior of the agglomerate as seen by a probe ball (closing): cells of step g whose centre is at
  // least `thr` = r_min from every sphere, flood-filled from the border (6-neighbours). A probe of radius
  // r_min cannot pass the windows of a close or simple-cubic packing (0.155 r, 0.414 r) nor the gaps
  // at voxel staircase steps, so interstitial voids stay out of the exterior.
  Aabb abox;
  for (std::size_t i = 0; i < agg.size(); ++i) abox.expand(agg.centers[i], agg.radii[i]);
  double g = 0.5 * rmin;
  double rho = 1.0 * rmin + 0.866 * g;
  {
    const double maxCells = 1.6e7;
    const Vec3 e = abox.extent() / g;
    const double cellsEst = (e.x() + 6) * (e.y() + 6) * (e.z() + 6);
    if (cellsEst > maxCells) g *= std::cbrt(cellsEst / maxCells);
  }
  const double thr = rmin;  // probe radius
  rho = thr + 0.866 * g;
  const Aabb ebox = abox.padded(rho + 2.0 * g);
  Vec3i en;
  for (int a = 0; a < 3; ++a) en[a] = std::max(3, static_cast<int>(std::ceil(ebox.extent()[a] / g)) + 1);
  const std::size_t ecount = std::size_t(en.x()) * en.y() * en.z();
  auto eidx = [&](int i, int j, int k) { return std::size_t(i) + std::size_t(en.x()) * (std::size_t(j) + std::size_t(en.y()) * k); };
  // 0 = free, 1 = blocked (within thr of a sphere), 2 = exterior
  std::vector<std::uint8_t> cell(ecount, 0);
  for (std::size_t s = 0; s < agg.size(); ++s) {
    const double R = agg.radii[s] + thr;
    const Vec3 c = (agg.centers[s] - ebox.min) / g;
    const int i0 = std::max(0, int(std::floor(c.x() - R / g))), i1 = std::min(en.x() - 1, int(std::ceil(c.x() + R / g)));
    const int j0 = std::max(0, int(std::floor(c.y() - R / g))), j1 = std::min(en.y() - 1, int(std::ceil(c.y() + R / g)));
    const int k0 = std::max(0, int(std::floor(c.z() - R / g))), k1 = std::min(en.z() - 1, int(std::ceil(c.z() + R / g)));
    const double R2 = (R / g) * (R / g);
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j) {
        const double dyz = (j - c.y()) * (j - c.y()) + (k - c.z()) * (k - c.z());
        if (dyz >= R2) continue;
        for (int i = i0; i <= i1; ++i)
          if ((i - c.x()) * (i - c.x()) + dyz < R2) cell[eidx(i, j, k)] = 1;
      }
  }
  {
    std::vector<std::size_t> stack;
    auto push = [&](int i, int j, int k) {
      const std::size_t n = eidx(i, j, k);
      if (cell[n] == 0) {
        cell[n] = 2;
        stack.push_back(n);
      }
    };
    for (int k = 0; k < en.z(); ++k)
      for (int j = 0; j < en.y(); ++j)
        for (int i = 0; i < en.x(); ++i)
          if (i == 0 || j == 0 || k == 0 || i == en.x() - 1 || j == en.y() - 1 || k == en.z() - 1) push(i, j, k);
    while (!stack.empty()) {
      const std::size_t n = stack.back();
      stack.pop_back();
      const int i = int(n % en.x()), j = int((n / en.x()) % en.y()), k = int(n / (std::size_t(en.x()) * en.y()));
      if (i > 0) push(i - 1, j, k);
      if (i + 1 < en.x()) push(i + 1, j, k);
      if (j > 0) push(i, j - 1, k);
      if (j + 1 < en.y()) push(i, j + 1, k);
      if (k > 0) push(i, j, k - 1);
      if (k + 1 < en.z()) push(i, j, k + 1);
    }
  }
  auto exterior = [&](const Vec3& q) {
    const Vec3 c = (q - ebox.min) / g;
    const int i = int(std::lround(c.x())), j = int(std::lround(c.y())), k = int(std::lround(c.z()));
    if (i < 0 || j < 0 || k < 0 || i >= en.x() || j >= en.y() || k >= en.z()) return true;
    return cell[eidx(i, j, k)] == 2;
  };
  DistAcc env = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, agg.size()), DistAcc{},
      [&](const tbb::blocked_range<std::size_t>& range, DistAcc acc) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
          for (const Vec3& u : dirs) {
            const Vec3 p = agg.centers[i] + agg.radii[i] * u;
            bool covered = false;
            grid.forNeighbours(p, maxR, [&](int j) {
              if (covered || j == static_cast<int>(i)) return;
              if ((p - agg.centers[j]).norm() < agg.radii[j] * (1.0 - 1e-9)) covered = true;
            });
            if (covered) continue;
            // an envelope point is touched by the exterior probe (interstitial voids excluded)
            if (!exterior(p + rho * u)) continue;
            acc.add(std::abs(grain.sdf(p)));
          }
        }
        return acc;
      },
      [](DistAcc a, const DistAcc& b) {
        a.join(b);
        return a;
      });

  // (2) grain surface points -> envelope
  double h = o.surfaceSpacing > 0 ? o.surfaceSpacing : std::max(0.5 * rmin, grain.minFeature);
  const Aabb box = grain.bounds.padded(h);
  Vec3i n;
  for (int a = 0; a < 3; ++a) n[a] = std::max(2, static_cast<int>(std::ceil(box.extent()[a] / h)) + 1);
  const double total = double(n.x()) * n.y() * n.z();
  if (total > 5e7) {  // keep the sampling bounded: coarsen the step
    h *= std::cbrt(total / 5e7);
    for (int a = 0; a < 3; ++a) n[a] = std::max(2, static_cast<int>(std::ceil(box.extent()[a] / h)) + 1);
  }
  const double eps = 1e-3 * h;
  auto project = [&](Vec3 p) {
    for (int it = 0; it < 4; ++it) {
      const double s = grain.sdf(p);
      Vec3 g(grain.sdf(p + Vec3(eps, 0, 0)) - grain.sdf(p - Vec3(eps, 0, 0)),
             grain.sdf(p + Vec3(0, eps, 0)) - grain.sdf(p - Vec3(0, eps, 0)),
             grain.sdf(p + Vec3(0, 0, eps)) - grain.sdf(p - Vec3(0, 0, eps)));
      g /= 2.0 * eps;
      const double g2 = g.squaredNorm();
      if (g2 < 1e-12) break;
      p -= s * g / g2;
      if (std::abs(s) < 1e-6 * h) break;
    }
    return p;
  };
  DistAcc surf = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, n.z()), DistAcc{},
      [&](const tbb::blocked_range<int>& range, DistAcc acc) {
        for (int k = range.begin(); k < range.end(); ++k)
          for (int j = 0; j < n.y(); ++j)
            for (int i = 0; i < n.x(); ++i) {
              const Vec3 p = box.min + h * Vec3(i, j, k);
              const double s = grain.sdf(p);
              if (std::abs(s) > 0.5 * h) continue;
              const Vec3 q = project(p);
              acc.add(std::abs(grid.unionDistance(q)));
            }
        return acc;
      },
      [](DistAcc a, const DistAcc& b) {
        a.join(b);
        return a;
      });
  f.hausdorffDistance = std::max(env.max, surf.max);
  const std::size_t cnt = env.n + surf.n;
  f.meanSurfaceDistance = cnt ? (env.sum + surf.sum) / double(cnt) : 0.0;
}

}  // namespace grainlab::packing
