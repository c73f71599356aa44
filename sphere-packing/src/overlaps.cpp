#include <algorithm>
#include <cmath>
#include <numeric>

#include "grainlab/core/error.h"
#include "grainlab/packing/bonds.h"
#include "grainlab/packing/specimen.h"
#include "sphere_grid.h"

namespace grainlab::packing {

namespace {
struct Pair {
  std::size_t a, b;  // global sphere indices
  double overlap;    // relative to the smaller radius
};
}  // namespace

OverlapReport resolveOverlaps(std::vector<Agglomerate>& aggs, double tolerance) {
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
    throwValue({}, "overlap_tolerance", std::to_string(tolerance), "must be a finite number >= 0", ">= 0");
  OverlapReport rep;
  // flatten
  std::vector<Vec3> c;
  std::vector<double> r;
  std::vector<std::size_t> owner, local;
  for (std::size_t g = 0; g < aggs.size(); ++g)
    for (std::size_t k = 0; k < aggs[g].size(); ++k) {
      c.push_back(aggs[g].centers[k]);
      r.push_back(aggs[g].radii[k]);
      owner.push_back(g);
      local.push_back(k);
    }
  if (c.empty()) return rep;
  std::vector<int> degree(c.size(), 0);
  {
    std::size_t base = 0;
    for (const auto& a : aggs) {
      for (const auto& b : a.bonds) {
        ++degree[base + static_cast<std::size_t>(b.i)];
        ++degree[base + static_cast<std::size_t>(b.j)];
      }
      base += a.size();
    }
  }
  detail::SphereGrid grid(c, r);
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < c.size(); ++i)
    grid.forNeighbours(c[i], r[i] + grid.maxRadius(), [&](int jj) {
      auto j = static_cast<std::size_t>(jj);
      if (j <= i || owner[j] == owner[i]) return;
      double ov = (r[i] + r[j] - (c[i] - c[j]).norm()) / std::min(r[i], r[j]);
      if (ov > 0) rep.maxOverlapBefore = std::max(rep.maxOverlapBefore, ov);
      if (ov > tolerance) pairs.push_back({i, j, ov});
    });
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
    return x.overlap != y.overlap ? x.overlap > y.overlap : (x.a != y.a ? x.a < y.a : x.b < y.b);
  });
  std::vector<char> removed(c.size(), 0);
  std::vector<std::size_t> remaining(aggs.size());
  for (std::size_t g = 0; g < aggs.size(); ++g) remaining[g] = aggs[g].size();
  for (const auto& p : pairs) {
    if (removed[p.a] || removed[p.b]) continue;
    // remove the less connected (boundary-most) sphere; never an agglomerate's last sphere
    std::size_t victim = degree[p.a] <= degree[p.b] ? p.a : p.b;
    std::size_t other = victim == p.a ? p.b : p.a;
    if (remaining[owner[victim]] <= 1) std::swap(victim, other);
    if (remaining[owner[victim]] <= 1) continue;
    removed[victim] = 1;
    --remaining[owner[victim]];
    ++rep.spheresRemoved;
  }
  // rebuild agglomerates
  std::size_t base = 0;
  for (auto& a : aggs) {
    const std::size_t n = a.size();
    std::vector<std::int32_t> newIndex(n, -1);
    std::vector<Vec3> nc;
    std::vector<double> nr;
    for (std::size_t k = 0; k < n; ++k)
      if (!removed[base + k]) {
        newIndex[k] = static_cast<std::int32_t>(nc.size());
        nc.push_back(a.centers[k]);
        nr.push_back(a.radii[k]);
      }
    if (nc.size() != n) {
      std::vector<Bond> nb;
      double mult = a.bonds.empty() ? 1.0 : a.bonds.front().radiusMultiplier;
      for (const auto& b : a.bonds) {
        if (newIndex[b.i] < 0 || newIndex[b.j] < 0) { ++rep.bondsRemoved; continue; }
        nb.push_back({newIndex[b.i], newIndex[b.j], b.radiusMultiplier});
      }
      a.centers = std::move(nc);
      a.radii = std::move(nr);
      a.bonds = std::move(nb);
      const std::size_t before = a.bonds.size();
      if (a.size() > 1) fixConnectivity(a, ConnectivityFix::Reconnect, mult);
      rep.bondsAdded += a.bonds.size() - before;
      a.fidelity.sphereCount = a.size();
      a.fidelity.bondCount = a.bonds.size();
    }
    base += n;
  }
  // measure what is left
  std::vector<Vec3> c2;
  std::vector<double> r2;
  std::vector<std::size_t> owner2;
  for (std::size_t g = 0; g < aggs.size(); ++g)
    for (std::size_t k = 0; k < aggs[g].size(); ++k) {
      c2.push_back(aggs[g].centers[k]);
      r2.push_back(aggs[g].radii[k]);
      owner2.push_back(g);
    }
  detail::SphereGrid grid2(c2, r2);
  for (std::size_t i = 0; i < c2.size(); ++i)
    grid2.forNeighbours(c2[i], r2[i] + grid2.maxRadius(), [&](int jj) {
      auto j = static_cast<std::size_t>(jj);
      if (j <= i || owner2[j] == owner2[i]) return;
      double ov = (r2[i] + r2[j] - (c2[i] - c2[j]).norm()) / std::min(r2[i], r2[j]);
      rep.maxOverlapAfter = std::max(rep.maxOverlapAfter, ov);
    });
  return rep;
}

}  // namespace grainlab::packing
