// Random dense BPM agglomerates (Potyondy & Cundall 2004 material genesis).
#include "grainlab/packing/random_packing.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include "grainlab/core/error.h"
#include "grainlab/packing/fidelity.h"
#include "sphere_grid.h"

namespace grainlab::packing {
namespace {

Vec3 sdfGradient(const Shape& s, const Vec3& p, double eps) {
  Vec3 g(s.sdf(p + Vec3(eps, 0, 0)) - s.sdf(p - Vec3(eps, 0, 0)), s.sdf(p + Vec3(0, eps, 0)) - s.sdf(p - Vec3(0, eps, 0)),
         s.sdf(p + Vec3(0, 0, eps)) - s.sdf(p - Vec3(0, 0, eps)));
  const double n = g.norm();
  return n > 0 ? Vec3(g / n) : Vec3::Zero();
}

/// Number of contacts of each sphere (gap <= tol * min r).
std::vector<int> contactCounts(const std::vector<Vec3>& c, const std::vector<double>& r, double tol) {
  std::vector<int> n(c.size(), 0);
  for (const Bond& b : findBonds(c, r, {tol, 1.0})) {
    n[b.i]++;
    n[b.j]++;
  }
  return n;
}

/// One Jacobi overlap-relaxation sweep; returns the largest overlap found.
double relaxSweep(std::vector<Vec3>& c, const std::vector<double>& r, const Shape& box, double factor, double eps,
                  const std::vector<std::uint8_t>* movable) {
  const std::size_t n = c.size();
  std::vector<Vec3> disp(n, Vec3::Zero());
  double maxOverlap = 0;
  {
    detail::SphereGrid grid(c, r);
    for (std::size_t i = 0; i < n; ++i) {
      grid.forNeighbours(c[i], 2.0 * grid.maxRadius(), [&](int j) {
        if (j <= static_cast<int>(i)) return;
        Vec3 d = c[j] - c[i];
        double dist = d.norm();
        const double ov = r[i] + r[j] - dist;
        if (ov <= 0) return;
        maxOverlap = std::max(maxOverlap, ov);
        Vec3 u = dist > 1e-300 ? Vec3(d / dist) : Vec3(1, 0, 0);
        const bool mi = !movable || (*movable)[i], mj = !movable || (*movable)[j];
        if (mi && mj) {
          disp[i] -= 0.5 * ov * u;
          disp[j] += 0.5 * ov * u;
        } else if (mi) {
          disp[i] -= ov * u;
        } else if (mj) {
          disp[j] += ov * u;
        }
      });
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (movable && !(*movable)[i]) continue;
    c[i] += factor * disp[i];
    const double s = box.sdf(c[i]) + r[i];  // > 0: the sphere sticks out of the container
    if (s > 0) {
      maxOverlap = std::max(maxOverlap, s);
      c[i] -= factor * s * sdfGradient(box, c[i], eps);
    }
  }
  return maxOverlap;
}

void validate(const Shape& container, RandomPackingOptions& o) {
  if (!(o.rmin > 0) || !std::isfinite(o.rmin)) throwValue({}, "rmin", std::to_string(o.rmin), "minimum radius must be positive", "> 0 (m)");
  if (o.rmax == 0) o.rmax = 1.2 * o.rmin;
  if (!(o.rmax >= o.rmin) || !std::isfinite(o.rmax)) throwValue({}, "rmax", std::to_string(o.rmax), "rmax below rmin", ">= rmin");
  requireInRange(o.porosity, 0.05, 0.95, "porosity");
  requireInRange(o.initialScale, 1e-3, 1.0, "initial_scale");
  requireInRange(o.relaxation, 1e-3, 1.0, "relaxation");
  requireInRange(o.maxFloaterGrowth, 1.0, 10.0, "max_floater_growth");
  if (o.minContacts < 0 || o.minContacts > 12) throwValue({}, "min_contacts", std::to_string(o.minContacts), "out of range", "0..12");
  if (!container.sdf || !(container.volume > 0)) throwValue({}, "container", container.name, "container shape without volume");
}

}  // namespace

double randomPackingExpectedCount(double volume, double rmin, double rmax, double porosity, RandomCountRule rule) {
  double r3 = rmax > rmin ? (std::pow(rmax, 4) - std::pow(rmin, 4)) / (4.0 * (rmax - rmin)) : rmin * rmin * rmin;
  if (rule == RandomCountRule::MinRadius) r3 = rmin * rmin * rmin;
  return (1.0 - porosity) * volume / (4.0 / 3.0 * std::numbers::pi * r3);
}

Agglomerate packRandom(const Shape& container, const RandomPackingOptions& opts) {
  RandomPackingOptions o = opts;
  validate(container, o);
  const double expected = randomPackingExpectedCount(container.volume, o.rmin, o.rmax, o.porosity, o.countRule);
  const std::size_t n = o.count > 0 ? o.count : static_cast<std::size_t>(std::llround(expected));
  if (n < 1) {
    throwValue(container.name, "rmin", std::to_string(o.rmin), "spheres too large for the container: no sphere fits",
               "rmin well below the container size");
  }
  if (n > o.maxSpheres) {
    throwValue(container.name, "rmin", std::to_string(o.rmin),
               "spheres too small: " + std::to_string(n) + " spheres exceed maxSpheres", "<= " + std::to_string(o.maxSpheres) + " spheres");
  }
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> rFinal(n);
  for (double& r : rFinal) r = o.rmin + (o.rmax - o.rmin) * u01(rng);
  std::vector<Vec3> c(n);
  const Aabb& bb = container.bounds;
  for (std::size_t i = 0; i < n; ++i) {
    bool placed = false;
    for (int tries = 0; tries < 100000 && !placed; ++tries) {
      Vec3 p = bb.min + bb.extent().cwiseProduct(Vec3(u01(rng), u01(rng), u01(rng)));
      if (container.sdf(p) < -o.initialScale * rFinal[i] || (tries > 1000 && container.sdf(p) < 0)) {
        c[i] = p;
        placed = true;
      }
    }
    if (!placed) throwValue(container.name, "container", "", "no point inside the container found by sampling its bounds");
  }
  const double eps = 1e-3 * o.rmin;
  std::vector<double> r(n);
  for (int step = 1; step <= o.expansionSteps; ++step) {
    const double s = o.initialScale + (1.0 - o.initialScale) * double(step) / o.expansionSteps;
    for (std::size_t i = 0; i < n; ++i) r[i] = s * rFinal[i];
    const int iters = step == o.expansionSteps ? 4 * o.relaxIterations : o.relaxIterations;
    for (int it = 0; it < iters; ++it) {
      if (relaxSweep(c, r, container, o.relaxation, eps, nullptr) < o.overlapTolerance * o.rmin) break;
    }
  }
  // isotropic compression: shrink all radii uniformly until the relaxed assembly has small overlaps
  for (int shrink = 0; shrink < 200; ++shrink) {
    double ov = 0;
    for (int it = 0; it < o.relaxIterations; ++it) {
      ov = relaxSweep(c, r, container, o.relaxation, eps, nullptr);
      if (ov < o.overlapTolerance * o.rmin) break;
    }
    if (ov < o.maxResidualOverlap * o.rmin) break;
    for (double& x : r) x *= 0.99;
  }
  // floater elimination: expand and move floaters, the others fixed
  int dropped = 0;
  std::vector<std::uint8_t> alive(n, 1);
  for (int pass = 0; pass < 20; ++pass) {
    std::vector<int> nc = contactCounts(c, r, o.contactTolerance);
    std::vector<std::size_t> floaters;
    for (std::size_t i = 0; i < c.size(); ++i)
      if (nc[i] < o.minContacts) floaters.push_back(i);
    if (floaters.empty()) break;
    for (std::size_t f : floaters) {
      std::vector<std::uint8_t> movable(c.size(), 0);
      movable[f] = 1;
      const double r0 = r[f];
      int contacts = 0;
      while (true) {
        for (int it = 0; it < 20; ++it) relaxSweep(c, r, container, o.relaxation, eps, &movable);
        contacts = 0;
        for (std::size_t j = 0; j < c.size(); ++j) {
          if (j == f) continue;
          const double gap = (c[j] - c[f]).norm() - r[j] - r[f];
          if (gap <= o.contactTolerance * std::min(r[j], r[f])) ++contacts;
        }
        if (contacts >= o.minContacts || r[f] * 1.02 > o.maxFloaterGrowth * r0) break;
        r[f] *= 1.02;
      }
      if (contacts < o.minContacts) alive[f] = 0;
    }
    // remove spheres that could not be fixed
    std::vector<Vec3> c2;
    std::vector<double> r2;
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (alive[i]) {
        c2.push_back(c[i]);
        r2.push_back(r[i]);
      } else {
        ++dropped;
      }
    }
    c.swap(c2);
    r.swap(r2);
    alive.assign(c.size(), 1);
  }
  Agglomerate agg;
  agg.kind = PackingKind::Random;
  agg.centers = std::move(c);
  agg.radii = std::move(r);
  agg.bonds = findBonds(agg.centers, agg.radii, {o.bondGapTolerance, o.bondRadiusMultiplier});
  fixConnectivity(agg, o.fix, o.bondRadiusMultiplier);
  agg.fidelity.spheresDropped += dropped;
  FidelityOptions fo;
  fo.surfaceDistances = false;
  computeFidelity(agg, container, fo);
  return agg;
}

RandomTemplate makeRandomTemplate(double diameter, const RandomPackingOptions& o) {
  if (!(diameter > 0) || !std::isfinite(diameter)) throwValue({}, "diameter", std::to_string(diameter), "template diameter must be positive", "> 0 (m)");
  const double R = 0.5 * diameter;
  Agglomerate a = packRandom(sphereShape(R), o);
  RandomTemplate t;
  for (Vec3& p : a.centers) p /= R;
  for (double& r : a.radii) r /= R;
  t.agglomerate = std::move(a);
  return t;
}

Agglomerate placeTemplate(const RandomTemplate& t, const Vec3& center, double radius, const Quat& rotation) {
  if (!(radius > 0) || !std::isfinite(radius)) throwValue({}, "radius", std::to_string(radius), "target radius must be positive", "> 0 (m)");
  Agglomerate a = t.agglomerate;
  const Mat3 R = rotation.normalized().toRotationMatrix();
  for (Vec3& p : a.centers) p = center + radius * (R * p);
  for (double& r : a.radii) r *= radius;
  // volumes scale with radius^3; the dimensionless measures (errors, factors, counts) are unchanged
  const double s3 = radius * radius * radius;
  a.fidelity.grainVolume *= s3;
  a.fidelity.latticeVolume *= s3;
  a.fidelity.sphereVolume *= s3;
  a.fidelity.hausdorffDistance *= radius;
  a.fidelity.meanSurfaceDistance *= radius;
  return a;
}

}  // namespace grainlab::packing
