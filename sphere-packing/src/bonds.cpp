// Bonds between touching sub-spheres; bond-graph connectivity.
#include "grainlab/packing/bonds.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "grainlab/core/error.h"
#include "sphere_grid.h"

namespace grainlab::packing {

const char* packingKindName(PackingKind k) {
  switch (k) {
    case PackingKind::Cubic: return "cubic";
    case PackingKind::Hcp: return "hcp";
    case PackingKind::Random: return "random";
  }
  return "unknown";
}

const char* connectivityFixName(ConnectivityFix f) {
  switch (f) {
    case ConnectivityFix::None: return "none";
    case ConnectivityFix::DropSmall: return "drop";
    case ConnectivityFix::Reconnect: return "reconnect";
  }
  return "unknown";
}

std::vector<Bond> findBonds(const std::vector<Vec3>& centers, const std::vector<double>& radii,
                            const BondOptions& o) {
  if (centers.size() != radii.size()) {
    throwValue({}, "radii", std::to_string(radii.size()), "one radius per centre required", std::to_string(centers.size()));
  }
  if (!(o.gapTolerance >= 0) || !std::isfinite(o.gapTolerance)) {
    throwValue({}, "bond_gap_tolerance", std::to_string(o.gapTolerance), "gap tolerance must be finite", ">= 0");
  }
  if (!(o.radiusMultiplier > 0)) {
    throwValue({}, "bond_radius_multiplier", std::to_string(o.radiusMultiplier), "radius multiplier must be positive", "> 0");
  }
  std::vector<Bond> bonds;
  if (centers.empty()) return bonds;
  detail::SphereGrid grid(centers, radii, o.gapTolerance);
  for (std::size_t i = 0; i < centers.size(); ++i) {
    grid.forNeighbours(centers[i], 2.0 * grid.maxRadius() * (1.0 + o.gapTolerance), [&](int j) {
      if (j <= static_cast<int>(i)) return;
      const double gap = (centers[i] - centers[j]).norm() - radii[i] - radii[j];
      if (gap <= o.gapTolerance * std::min(radii[i], radii[j])) {
        bonds.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(j), o.radiusMultiplier});
      }
    });
  }
  std::sort(bonds.begin(), bonds.end(), [](const Bond& a, const Bond& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
  return bonds;
}

namespace {
int findRoot(std::vector<int>& p, int a) {
  while (p[a] != a) {
    p[a] = p[p[a]];
    a = p[a];
  }
  return a;
}
}  // namespace

int bondComponents(std::size_t n, const std::vector<Bond>& bonds, std::vector<int>& component) {
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Bond& b : bonds) {
    int a = findRoot(parent, b.i), c = findRoot(parent, b.j);
    if (a != c) parent[a] = c;
  }
  std::unordered_map<int, int> size;
  for (std::size_t i = 0; i < n; ++i) size[findRoot(parent, static_cast<int>(i))]++;
  std::vector<std::pair<int, int>> roots(size.begin(), size.end());  // (root, size)
  std::sort(roots.begin(), roots.end(), [](auto& a, auto& b) { return a.second != b.second ? a.second > b.second : a.first < b.first; });
  std::unordered_map<int, int> id;
  for (std::size_t c = 0; c < roots.size(); ++c) id[roots[c].first] = static_cast<int>(c);
  component.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) component[i] = id[findRoot(parent, static_cast<int>(i))];
  return static_cast<int>(roots.size());
}

std::vector<int> coordinationHistogram(std::size_t n, const std::vector<Bond>& bonds) {
  std::vector<int> deg(n, 0);
  for (const Bond& b : bonds) {
    deg[b.i]++;
    deg[b.j]++;
  }
  int maxDeg = 0;
  for (int d : deg) maxDeg = std::max(maxDeg, d);
  std::vector<int> hist(n ? maxDeg + 1 : 0, 0);
  for (int d : deg) hist[d]++;
  return hist;
}

void fixConnectivity(Agglomerate& agg, ConnectivityFix fix, double radiusMultiplier) {
  const std::size_t n = agg.size();
  agg.fidelity.spheresDropped = 0;
  agg.fidelity.bondsAdded = 0;
  if (n == 0) {
    agg.fidelity.componentsBefore = 0;
    return;
  }
  std::vector<int> comp;
  const int nc = bondComponents(n, agg.bonds, comp);
  agg.fidelity.componentsBefore = nc;
  if (nc <= 1 || fix == ConnectivityFix::None) return;
  if (fix == ConnectivityFix::DropSmall) {
    std::vector<int> newIndex(n, -1);
    std::vector<Vec3> c;
    std::vector<double> r;
    for (std::size_t i = 0; i < n; ++i) {
      if (comp[i] == 0) {
        newIndex[i] = static_cast<int>(c.size());
        c.push_back(agg.centers[i]);
        r.push_back(agg.radii[i]);
      }
    }
    std::vector<Bond> b;
    for (const Bond& bd : agg.bonds) {
      if (newIndex[bd.i] >= 0 && newIndex[bd.j] >= 0) b.push_back({newIndex[bd.i], newIndex[bd.j], bd.radiusMultiplier});
    }
    agg.fidelity.spheresDropped = static_cast<int>(n - c.size());
    agg.centers = std::move(c);
    agg.radii = std::move(r);
    agg.bonds = std::move(b);
    return;
  }
  // Reconnect: each component except the largest (smallest first) is bridged by one bond from its
  // sphere nearest (smallest surface gap) to a sphere outside its current union; every bridge merges
  // two unions, so nc - 1 bridges connect the graph.
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Bond& b : agg.bonds) {
    int a = findRoot(parent, b.i), c = findRoot(parent, b.j);
    if (a != c) parent[a] = c;
  }
  std::vector<std::vector<int>> members(nc);
  for (std::size_t i = 0; i < n; ++i) members[comp[i]].push_back(static_cast<int>(i));
  detail::SphereGrid grid(agg.centers, agg.radii);
  Aabb all;
  for (const Vec3& c : agg.centers) all.expand(c);
  const double maxReach = all.extent().norm() + grid.cellSize();
  for (int cc = nc - 1; cc >= 1; --cc) {  // component ids are sorted by size, largest = 0
    const int root = findRoot(parent, members[cc].front());
    double best = std::numeric_limits<double>::infinity();
    int bi = -1, bj = -1;
    for (int i : members[cc]) {
      double reach = grid.cellSize();
      while (true) {
        grid.forNeighbours(agg.centers[i], reach, [&](int j) {
          if (findRoot(parent, j) == root) return;
          const double gap = (agg.centers[i] - agg.centers[j]).norm() - agg.radii[i] - agg.radii[j];
          if (gap < best) {
            best = gap;
            bi = i;
            bj = j;
          }
        });
        // spheres not visited have centres farther than `reach`: gap > reach - r_i - r_max
        if (best <= reach - agg.radii[i] - grid.maxRadius() || reach > maxReach) break;
        reach *= 2.0;
      }
    }
    if (bi < 0) break;
    agg.bonds.push_back({std::min(bi, bj), std::max(bi, bj), radiusMultiplier});
    agg.fidelity.bondsAdded++;
    parent[findRoot(parent, bi)] = findRoot(parent, bj);
  }
  std::sort(agg.bonds.begin(), agg.bonds.end(),
            [](const Bond& a, const Bond& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; });
}

}  // namespace grainlab::packing
