#include "grainlab/dem/specimen.h"

#include <cmath>
#include <fmt/format.h>
#include <array>
#include <map>
#include <random>

#include "grainlab/core/error.h"
#include "grainlab/dem/bond_law.h"
#include "grainlab/packing/bond_closure.h"
#include "grainlab/packing/bonds.h"
#include "grainlab/packing/hcp.h"
#include "grainlab/packing/overlap_removal.h"
#include "grainlab/packing/random_packing.h"
#include "grainlab/packing/specimen.h"
#include "grainlab/packing/shape.h"

namespace grainlab::dem {

namespace {
double sphereVolume(double r) { return 4.0 / 3.0 * M_PI * r * r * r; }
}  // namespace

double voidRatio(const std::vector<double>& radii, double containerVolume) {
  if (radii.empty()) throwValue({}, "radii", "0", "no grains", "at least one grain");
  double vs = 0;
  for (double r : radii) vs += sphereVolume(r);
  return (containerVolume - vs) / vs;
}

std::vector<double> radiiForVoidRatio(const std::vector<double>& radii, double containerVolume, double target,
                                      double* scale) {
  requireFinite(target, "specimen.target_void_ratio");
  if (!(target > 0)) throwValue({}, "specimen.target_void_ratio", fmt::format("{}", target), "must be positive", "> 0");
  if (!(containerVolume > 0)) throwValue({}, "specimen volume", fmt::format("{}", containerVolume), "must be positive", "> 0 m^3");
  double vs = 0;
  for (double r : radii) vs += sphereVolume(r);
  if (!(vs > 0)) throwValue({}, "radii", "0", "no solid volume", "positive radii");
  double s = std::cbrt(containerVolume / ((1.0 + target) * vs));
  std::vector<double> out(radii);
  for (double& r : out) r *= s;
  if (scale) *scale = s;
  return out;
}

namespace {
/// Adds an agglomerate's sub-spheres (density `dens`, agglomerate index gi, ids from nextId) and its
/// bonds (from the options' template; stiffness from the bond modulus when given) to the specimen.
void appendAgglomerate(Specimen& sp, const packing::Agglomerate& a, std::int32_t gi, double dens,
                       const SpecimenOptions& o, std::int64_t& nextId, std::vector<std::int64_t>& mem,
                       const std::string& what) {
  const Index first = static_cast<Index>(sp.scene.particles.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    SphereSpec s;
    s.position = a.centers[k];
    s.radius = a.radii[k];
    s.density = dens;
    s.agglomerate = gi;
    s.id = nextId;
    sp.scene.particles.add(s);
    mem.push_back(nextId++);
    sp.grainOfParticleId.push_back(gi);
  }
  for (const auto& b : a.bonds) {
    if (b.i < 0 || b.j < 0 || static_cast<std::size_t>(b.i) >= a.size() || static_cast<std::size_t>(b.j) >= a.size())
      throwValue({}, what + ".bonds", fmt::format("{},{}", b.i, b.j), "bond index outside the agglomerate");
    BondSpec s = o.bondTemplate;
    s.i = first + b.i;
    s.j = first + b.j;
    s.radiusMultiplier = b.radiusMultiplier;
    s.agglomerate = gi;
    if (o.bondModulus > 0) {
      s.kn = bondStiffnessFromModulus(o.bondModulus, a.radii[b.i], a.radii[b.j]);
      s.ks = s.kn / o.bondStiffnessRatio;
    }
    sp.scene.bonds.add(s, sp.scene.particles);
  }
  sp.initialBonds.push_back(a.bonds.size());
}
}  // namespace

double removeInitialOverlaps(packing::Agglomerate& a) {
  // the one overlap policy of grainlab (sphere-packing/overlap_removal.h), shared with crushing
  return packing::removeSubSphereOverlaps(a, packing::OverlapRemoval::PerSphere);
}

namespace {
/// Removes the sub-spheres that stick out of the container by more than tol × their radius (grains of
/// a rigid-sphere compaction overlap the mold and platens by up to ~15 % of their radius), remaps the
/// bonds and reconnects the agglomerate. Keeps at least the sphere deepest inside.
void trimToContainer(packing::Agglomerate& a, const SpecimenGeometry& geo, double tol, double bondRadiusMultiplier) {
  const double h = geo.initialHeight();
  auto protrusion = [&](std::size_t k) {
    const Vec3& p = a.centers[k];
    const double r = a.radii[k];
    double out = 0;
    if (geo.shape == SpecimenShape::Cylinder) {
      out = std::max({std::hypot(p.x(), p.y()) + r - geo.radius, geo.bottomZ - (p.z() - r), p.z() + r - (geo.bottomZ + h)});
    } else {
      for (int d = 0; d < 3; ++d) out = std::max({out, geo.boxMin[d] - (p[d] - r), p[d] + r - geo.boxMax[d]});
    }
    return out / r;
  };
  std::vector<std::int64_t> newIndex(a.size(), -1);
  std::size_t kept = 0, deepest = 0;
  double best = 1e300;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double pr = protrusion(k);
    if (pr < best) best = pr, deepest = k;
    if (pr <= tol) newIndex[k] = static_cast<std::int64_t>(kept++);
  }
  if (kept == a.size()) return;
  if (kept == 0) newIndex[deepest] = static_cast<std::int64_t>(kept++);
  packing::Agglomerate b;
  b.kind = a.kind;
  b.grainId = a.grainId;
  b.fidelity = a.fidelity;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (newIndex[k] >= 0) {
      b.centers.push_back(a.centers[k]);
      b.radii.push_back(a.radii[k]);
    }
  for (const auto& bond : a.bonds)
    if (newIndex[bond.i] >= 0 && newIndex[bond.j] >= 0) {
      auto nb = bond;
      nb.i = static_cast<decltype(nb.i)>(newIndex[bond.i]);
      nb.j = static_cast<decltype(nb.j)>(newIndex[bond.j]);
      b.bonds.push_back(nb);
    }
  packing::fixConnectivity(b, packing::ConnectivityFix::Reconnect, bondRadiusMultiplier);
  a = std::move(b);
}
}  // namespace

Specimen buildSpecimen(const Scan& scan, const SpecimenGeometry& geometry, const SpecimenOptions& o) {
  if (scan.size() == 0) throwValue(scan.file, "grains", "0", "scan has no grains", "at least one grain");
  if (!(o.density > 0)) throwValue({}, "density", fmt::format("{}", o.density), "must be positive", "> 0 kg/m^3");
  Specimen sp;
  sp.agglomerates = o.agglomerates;
  std::vector<double> radii = scan.radii;
  if (o.targetVoidRatio > 0) radii = radiiForVoidRatio(scan.radii, geometry.volume(), o.targetVoidRatio, &sp.radiusScale);
  std::mt19937_64 rng(o.seed);
  std::int64_t nextId = 0;
  const bool random = o.agglomerates && o.agglomerateTemplate == "random";
  if (o.agglomerates && !random && o.agglomerateTemplate != "hcp")
    throwValue({}, "specimen.template", o.agglomerateTemplate, "unknown agglomerate template", "hcp or random");
  packing::RandomTemplate tmpl;
  double extent = 1.0;  // template radius (normalised units)
  if (random) {
    double meanR = 0;
    for (double r : radii) meanR += r;
    meanR /= static_cast<double>(radii.size());
    packing::RandomPackingOptions ro;
    ro.rmin = o.subRadius > 0 ? o.subRadius : meanR / 8.0;
    ro.rmax = o.rmaxOverRmin * ro.rmin;
    ro.seed = o.seed;
    ro.bondRadiusMultiplier = o.bondTemplate.radiusMultiplier;
    if (!(meanR > 2.0 * ro.rmax))
      throwValue({}, "specimen.sub_radius", fmt::format("{}", ro.rmin),
                 fmt::format("random template spheres too large for the mean grain radius {:.4g} m", meanR),
                 "Rmax < half the mean grain radius");
    tmpl = packing::makeRandomTemplate(2.0 * meanR, ro);
    // bonds at contacts (PFC genesis): close the bonded pairs' gaps before the overlap removal, which then
    // only shrinks radii where unbonded pairs still overlap (packing/bond_closure.h)
    if (o.closeBondGaps) packing::closeBondGaps(tmpl.agglomerate);
    removeInitialOverlaps(tmpl.agglomerate);
    // BPM leaves residual overlaps (with the container too): scale so every sub-sphere lies inside
    // the grain's sphere and touching grains do not start with overlapping sub-spheres
    for (std::size_t k = 0; k < tmpl.agglomerate.size(); ++k)
      extent = std::max(extent, tmpl.agglomerate.centers[k].norm() + tmpl.agglomerate.radii[k]);
  }
  // random template: place it in every grain (random rotation), then remove the sub-spheres that
  // overlap another grain's (scan grains touch and, after a rigid-sphere compaction, overlap by up to
  // ~10 % of their radius: more than a sub-sphere), as for CT-built specimens (packing::resolveOverlaps)
  std::vector<packing::Agglomerate> placed;
  if (random) {
    placed.reserve(scan.size());
    std::normal_distribution<double> nd(0.0, 1.0);
    for (std::size_t g = 0; g < scan.size(); ++g) {
      Quat q(nd(rng), nd(rng), nd(rng), nd(rng));
      q.normalize();
      placed.push_back(packing::placeTemplate(tmpl, scan.positions[g], radii[g] / extent, q));
      trimToContainer(placed.back(), geometry, 0.01, o.bondTemplate.radiusMultiplier);
    }
    packing::resolveOverlaps(placed, 0.01);
    if (o.agglomerates) {  // the counts are known: no push_back slack in the specimen's arrays
      std::size_t ns = 0, nb = 0;
      for (const auto& a : placed) { ns += a.size(); nb += a.bonds.size(); }
      sp.scene.particles.reserve(ns);
      sp.scene.bonds.reserve(nb);
      sp.grainOfParticleId.reserve(ns);
    }
  }
  for (std::size_t g = 0; g < scan.size(); ++g) {
    const double R = radii[g];
    const Vec3 c = scan.positions[g];
    sp.grainIds.push_back(scan.ids[g]);
    sp.grainRadius.push_back(R);
    std::vector<std::int64_t> mem;
    const auto gi = static_cast<std::int32_t>(g);
    if (!o.agglomerates) {
      SphereSpec s;
      s.position = c;
      s.radius = R;
      s.density = o.density;
      s.agglomerate = -1;
      s.id = nextId;
      sp.scene.particles.add(s);
      mem.push_back(nextId++);
      sp.grainOfParticleId.push_back(gi);
      sp.initialBonds.push_back(0);
    } else if (random) {
      const packing::Agglomerate& a = placed[g];
      double vsum = 0;
      for (double r : a.radii) vsum += sphereVolume(r);
      const double dens = o.density * sphereVolume(R) / vsum;  // agglomerate mass = grain mass
      appendAgglomerate(sp, a, gi, dens, o, nextId, mem, "grain " + std::to_string(scan.ids[g]));
    } else {
      packing::HcpOptions h;
      h.radius = o.subRadius > 0 ? o.subRadius : R / 4.0;
      h.orientation = packing::Orientation::Fixed;
      // a random lattice orientation per grain (uniform random rotation, seeded)
      std::normal_distribution<double> nd(0.0, 1.0);
      Quat q(nd(rng), nd(rng), nd(rng), nd(rng));
      q.normalize();
      h.rotation = q;
      h.computeFidelity = false;
      h.bondRadiusMultiplier = o.bondTemplate.radiusMultiplier;
      // sub-sphere centres inside R - r: the envelope stays within the grain sphere, so grains that
      // touch in the scan do not start with deep sub-sphere overlaps
      if (!(R - h.radius > 0.5 * h.radius))
        throwValue({}, "specimen.sub_radius", fmt::format("{}", h.radius),
                   fmt::format("sub-sphere too large for grain {} (radius {:.4g} m)", scan.ids[g], R), "< 2/3 of the grain radius");
      packing::Agglomerate a = packing::packHcp(packing::sphereShape(R - h.radius, c), h);
      if (a.size() == 0)
        throwValue({}, "specimen.sub_radius", fmt::format("{}", h.radius),
                   fmt::format("no sub-sphere fits grain {} (radius {:.4g} m)", scan.ids[g], R), "a smaller sub-sphere radius");
      double vsum = 0;
      for (double r : a.radii) vsum += sphereVolume(r);
      const double dens = o.density * sphereVolume(R) / vsum;  // agglomerate mass = grain mass
      appendAgglomerate(sp, a, gi, dens, o, nextId, mem, "grain " + std::to_string(scan.ids[g]));
    }
    sp.members.push_back(std::move(mem));
  }
  if (o.agglomerates)
    assignAgglomerateStrengths(sp.scene.bonds, o.tensileMean, o.tensileSd, o.shearMean, o.shearSd, o.seed);
  sp.scene.particles.shrinkToFit();  // hcp grains: counts are known only after packing each grain
  sp.scene.bonds.shrinkToFit();
  return sp;
}

Specimen specimenFromAgglomerates(const std::vector<packing::Agglomerate>& aggs, const std::vector<std::int64_t>& ids,
                                  const SpecimenOptions& o) {
  if (aggs.empty()) throwValue({}, "agglomerates", "0", "no agglomerates", "at least one");
  if (!ids.empty() && ids.size() != aggs.size())
    throwValue({}, "ids", std::to_string(ids.size()), "one id per agglomerate needed", std::to_string(aggs.size()));
  if (!(o.density > 0)) throwValue({}, "density", fmt::format("{}", o.density), "must be positive", "> 0 kg/m^3");
  Specimen sp;
  sp.agglomerates = true;
  {
    std::size_t ns = 0, nb = 0;
    for (const auto& a : aggs) { ns += a.size(); nb += a.bonds.size(); }
    sp.scene.particles.reserve(ns);
    sp.scene.bonds.reserve(nb);
    sp.grainOfParticleId.reserve(ns);
  }
  std::int64_t nextId = 0;
  for (std::size_t g = 0; g < aggs.size(); ++g) {
    const packing::Agglomerate& a = aggs[g];
    if (a.size() == 0 || a.radii.size() != a.size())
      throwValue({}, fmt::format("agglomerates[{}]", g), std::to_string(a.size()), "empty or inconsistent agglomerate",
                 "spheres with radii");
    const auto gi = static_cast<std::int32_t>(g);
    std::int64_t id = !ids.empty() ? ids[g] : (a.grainId >= 0 ? a.grainId : static_cast<std::int64_t>(g));
    sp.grainIds.push_back(id);
    double vs = 0;
    for (double r : a.radii) vs += sphereVolume(r);
    const double vg = a.fidelity.grainVolume > 0 ? a.fidelity.grainVolume : vs;
    sp.grainRadius.push_back(std::cbrt(3.0 * vg / (4.0 * M_PI)));
    const double dens = o.density * (a.fidelity.densityFactor > 0 ? a.fidelity.densityFactor : 1.0);
    std::vector<std::int64_t> mem;
    appendAgglomerate(sp, a, gi, dens, o, nextId, mem, fmt::format("agglomerates[{}]", g));
    sp.members.push_back(std::move(mem));
  }
  assignAgglomerateStrengths(sp.scene.bonds, o.tensileMean, o.tensileSd, o.shearMean, o.shearSd, o.seed);
  return sp;
}

}  // namespace grainlab::dem
