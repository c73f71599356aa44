#include "grainlab/dem/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>

#include "grainlab/core/error.h"

namespace grainlab::dem {

Index Scene::addWall(Wall w) {
  w.validate();
  walls.push_back(std::move(w));
  return static_cast<Index>(walls.size() - 1);
}

Index Scene::addAgglomerate(const packing::Agglomerate& a, std::int32_t agglomerateId, double density,
                            const BondSpec& bondTemplate, const Vec3& offset) {
  if (a.centers.size() != a.radii.size())
    throwValue("", "agglomerate.radii", std::to_string(a.radii.size()), "centers and radii differ in length",
               std::to_string(a.centers.size()));
  const Index first = static_cast<Index>(particles.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    SphereSpec s;
    s.position = a.centers[k] + offset;
    s.radius = a.radii[k];
    s.density = density;
    s.agglomerate = agglomerateId;
    particles.add(s);
  }
  for (const auto& b : a.bonds) {
    if (b.i < 0 || b.j < 0 || static_cast<std::size_t>(b.i) >= a.size() || static_cast<std::size_t>(b.j) >= a.size())
      throwValue("", "agglomerate.bond", std::to_string(b.i) + "," + std::to_string(b.j), "bond index outside the agglomerate");
    BondSpec s = bondTemplate;
    s.i = first + b.i;
    s.j = first + b.j;
    s.radiusMultiplier = b.radiusMultiplier;
    s.agglomerate = agglomerateId;
    bonds.add(s, particles);
  }
  return first;
}

Aabb Scene::bounds() const {
  Aabb box;
  for (std::size_t k = 0; k < particles.size(); ++k) box.expand(particles.position(k), particles.radius[k]);
  return box;
}

namespace {
std::uint64_t spread(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}
}  // namespace

std::vector<Index> Scene::sortSpatially(double cell) {
  const std::size_t n = particles.size();
  std::vector<Index> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  if (n == 0) return perm;
  if (cell <= 0) cell = 2 * *std::max_element(particles.radius.begin(), particles.radius.end());
  Aabb box = bounds();
  std::vector<std::uint64_t> key(n);
  for (std::size_t k = 0; k < n; ++k) {
    auto c = [&](double v, double lo) { return static_cast<std::uint64_t>(std::max(0.0, std::floor((v - lo) / cell))); };
    key[k] = spread(c(particles.x[k], box.min.x())) | spread(c(particles.y[k], box.min.y())) << 1 |
             spread(c(particles.z[k], box.min.z())) << 2;
  }
  std::stable_sort(perm.begin(), perm.end(), [&](Index a, Index b) { return key[a] < key[b]; });
  particles.permute(perm);
  std::vector<Index> inverse(n);
  for (std::size_t k = 0; k < n; ++k) inverse[perm[k]] = static_cast<Index>(k);
  bonds.remapParticles(inverse);
  return perm;
}

void Scene::validate() const {
  const auto& p = particles;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double vals[] = {p.x[k], p.y[k], p.z[k], p.vx[k], p.vy[k], p.vz[k], p.wx[k], p.wy[k], p.wz[k]};
    for (double v : vals)
      if (!std::isfinite(v))
        throwValue("", "particle[" + std::to_string(k) + "] (id " + std::to_string(p.id[k]) + ")", std::to_string(v),
                   "non-finite particle state");
    if (!(p.radius[k] > 0) || !(p.mass[k] > 0))
      throwValue("", "particle[" + std::to_string(k) + "]", std::to_string(p.radius[k]), "radius and mass must be positive");
  }
  for (std::size_t b = 0; b < bonds.size(); ++b)
    if (bonds.i[b] < 0 || bonds.j[b] < 0 || static_cast<std::size_t>(bonds.i[b]) >= p.size() ||
        static_cast<std::size_t>(bonds.j[b]) >= p.size())
      throwValue("", "bond[" + std::to_string(b) + "]", "", "bond refers to a missing particle");
  for (const auto& w : walls) w.validate();
}

}  // namespace grainlab::dem
