// Closure of the bonded pairs' gaps (bond_closure.h).
#include "grainlab/packing/bond_closure.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <unordered_set>

#include "grainlab/core/error.h"
#include "sphere_grid.h"

namespace grainlab::packing {

BondClosureReport closeBondGaps(Agglomerate& a, const BondClosureOptions& o) {
  if (!(o.tolerance > 0) || !std::isfinite(o.tolerance))
    throwValue({}, "tolerance", fmt::format("{}", o.tolerance), "must be positive", "> 0");
  if (!(o.maxGap > 0) || !std::isfinite(o.maxGap)) throwValue({}, "max_gap", fmt::format("{}", o.maxGap), "must be positive", "> 0");
  if (o.maxSweeps < 1) throwValue({}, "max_sweeps", std::to_string(o.maxSweeps), "must be positive", ">= 1");
  BondClosureReport rep;
  const std::size_t n = a.size();
  if (n < 2 || a.bonds.empty()) {
    rep.converged = true;
    return rep;
  }
  const std::vector<Vec3> c0 = a.centers;
  auto key = [](std::int64_t i, std::int64_t j) { return i < j ? (i << 32) | j : (j << 32) | i; };
  std::unordered_set<std::int64_t> bonded;
  std::vector<std::pair<int, int>> closing;
  for (const Bond& b : a.bonds) {
    bonded.insert(key(b.i, b.j));
    const double rmin = std::min(a.radii[b.i], a.radii[b.j]);
    const double gap = (a.centers[b.i] - a.centers[b.j]).norm() - a.radii[b.i] - a.radii[b.j];
    if (gap <= o.maxGap * rmin) closing.emplace_back(b.i, b.j);  // every overlapping bond, gaps up to maxGap
  }
  rep.bondsClosed = closing.size();
  double rmax = 0;
  for (double r : a.radii) rmax = std::max(rmax, r);
  // unbonded candidate pairs: within a margin of touching; rebuilt when a sphere has moved far
  std::vector<std::pair<int, int>> near;
  std::vector<Vec3> cBuilt;
  const double margin = 0.2 * rmax;
  auto rebuild = [&] {
    near.clear();
    cBuilt = a.centers;
    detail::SphereGrid grid(cBuilt, a.radii);
    for (std::size_t i = 0; i < n; ++i)
      grid.forNeighbours(cBuilt[i], 2.0 * grid.maxRadius() + margin, [&](int j) {
        if (j <= static_cast<int>(i)) return;
        if (bonded.count(key(static_cast<std::int64_t>(i), j))) return;
        if ((cBuilt[i] - cBuilt[j]).norm() < a.radii[i] + a.radii[j] + margin) near.emplace_back(static_cast<int>(i), j);
      });
  };
  rebuild();
  auto& c = a.centers;
  for (int sweep = 1; sweep <= o.maxSweeps; ++sweep) {
    double errB = 0, errO = 0;
    for (const auto& [i, j] : closing) {
      Vec3 d = c[j] - c[i];
      const double dist = d.norm();
      if (!(dist > 0)) continue;
      const double e = dist - a.radii[i] - a.radii[j];
      errB = std::max(errB, std::abs(e) / std::min(a.radii[i], a.radii[j]));
      const Vec3 u = d / dist;
      c[i] += 0.5 * e * u;
      c[j] -= 0.5 * e * u;
    }
    for (const auto& [i, j] : near) {
      Vec3 d = c[j] - c[i];
      const double dist = d.norm();
      const double ov = a.radii[i] + a.radii[j] - dist;
      if (ov <= 0 || !(dist > 0)) continue;
      errO = std::max(errO, ov / std::min(a.radii[i], a.radii[j]));
      const Vec3 u = d / dist;
      c[i] -= 0.5 * ov * u;
      c[j] += 0.5 * ov * u;
    }
    rep.sweeps = sweep;
    rep.maxBondError = errB;
    rep.maxOverlap = errO;
    if (errB < o.tolerance && errO < o.tolerance) {
      rep.converged = true;
      break;
    }
    double moved = 0;
    for (std::size_t i = 0; i < n; ++i) moved = std::max(moved, (c[i] - cBuilt[i]).norm());
    if (moved > 0.25 * margin) rebuild();
  }
  // errors measured before the last sweep's corrections: measure the final state
  rep.maxBondError = 0;
  for (const auto& [i, j] : closing)
    rep.maxBondError = std::max(rep.maxBondError, std::abs((c[j] - c[i]).norm() - a.radii[i] - a.radii[j]) /
                                                      std::min(a.radii[i], a.radii[j]));
  rep.maxOverlap = 0;
  rebuild();
  for (const auto& [i, j] : near)
    rep.maxOverlap = std::max(rep.maxOverlap, std::max(0.0, a.radii[i] + a.radii[j] - (c[j] - c[i]).norm()) /
                                                  std::min(a.radii[i], a.radii[j]));
  rep.converged = rep.maxBondError < o.tolerance && rep.maxOverlap < o.tolerance;
  for (std::size_t i = 0; i < n; ++i) rep.maxDisplacement = std::max(rep.maxDisplacement, (c[i] - c0[i]).norm() / a.radii[i]);
  return rep;
}

}  // namespace grainlab::packing
