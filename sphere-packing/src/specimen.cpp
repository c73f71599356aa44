// Whole specimens: agglomerates of every label; rigid spheres replaced by templates.
#include "grainlab/packing/specimen.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include "grainlab/core/error.h"

namespace grainlab::packing {

Quat uniformRotation(double u1, double u2, double u3) {
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double t1 = 2.0 * std::numbers::pi * u2, t2 = 2.0 * std::numbers::pi * u3;
  return Quat(b * std::cos(t2), a * std::sin(t1), a * std::cos(t1), b * std::sin(t2)).normalized();
}

std::vector<Agglomerate> packAllLabels(const LabelVolume& labels, const SpecimenOptions& o) {
  std::map<std::int32_t, std::size_t> counts;
  for (std::int32_t v : labels.values())
    if (v > 0) counts[v]++;
  std::vector<std::int32_t> ids;
  for (auto& [id, n] : counts)
    if (n >= o.minVoxels) ids.push_back(id);
  std::vector<Agglomerate> out(ids.size());
  tbb::parallel_for(std::size_t(0), ids.size(), [&](std::size_t g) {
    const std::int32_t id = ids[g];
    switch (o.kind) {
      case PackingKind::Cubic: out[g] = packCubic(labels, id, o.cubic); break;
      case PackingKind::Hcp: {
        Shape s = labelShape(labels, id);
        HcpOptions h = o.hcp;
        if (!(h.radius > 0)) h.radius = defaultHcpRadius(s);
        h.singleSphereFallback = h.singleSphereFallback || o.singleSphereFallback;
        out[g] = packHcp(s, h);
        break;
      }
      case PackingKind::Random: {
        Shape s = labelShape(labels, id);
        RandomPackingOptions r = o.random;
        if (!(r.rmin > 0)) r.rmin = defaultHcpRadius(s);
        if (r.rmax > 0 && r.rmax < r.rmin) r.rmax = 1.2 * r.rmin;
        out[g] = packRandom(s, r);
        break;
      }
    }
    out[g].grainId = id;
  });
  return out;
}

std::vector<Agglomerate> replaceSpheresWithTemplates(const std::vector<Vec3>& centers, const std::vector<double>& radii,
                                                     const std::vector<RandomTemplate>& templates, std::uint64_t seed) {
  if (centers.size() != radii.size()) {
    throwValue({}, "radii", std::to_string(radii.size()), "one radius per rigid sphere required", std::to_string(centers.size()));
  }
  if (templates.empty()) throwValue({}, "templates", "0", "no agglomerate template given", ">= 1 template");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<std::size_t> pick(0, templates.size() - 1);
  std::vector<Agglomerate> out;
  out.reserve(centers.size());
  for (std::size_t i = 0; i < centers.size(); ++i) {
    const std::size_t t = pick(rng);
    const double u1 = u(rng), u2 = u(rng), u3 = u(rng);
    Agglomerate a = placeTemplate(templates[t], centers[i], radii[i], uniformRotation(u1, u2, u3));
    a.grainId = static_cast<std::int32_t>(i);
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace grainlab::packing
