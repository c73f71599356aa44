/// @file synth.cpp
/// @brief Synthetic packed-grain tomography with truth (see synth.h).
#include "grainlab/imaging/synth.h"

#include <map>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "grainlab/core/error.h"
#include "grainlab/imaging/filters.h"

namespace grainlab::imaging {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// splitmix64: small, portable, deterministic generator.
struct Rng {
  std::uint64_t s;
  /// The seed is hashed into the state (splitmix64 finaliser, bijective): with the old affine start
  /// s = seed * gamma + c the streams of seeds s and s + k were one sequence shifted by k draws.
  explicit Rng(std::uint64_t seed) : s(mix(seed + 0x632BE59BD9B4E019ull)) {}
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double normal() {
    double u1 = uniform(), u2 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }
  Vec3 unitVector() {
    double z = uniform(-1.0, 1.0), phi = uniform(0.0, 2.0 * kPi), r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return Vec3(r * std::cos(phi), r * std::sin(phi), z);
  }
  Vec3 inBall(double radius) { return unitVector() * radius * std::cbrt(uniform()); }
  Quat rotation() {  // uniform random rotation (Shoemake)
    double u1 = uniform(), u2 = uniform(), u3 = uniform();
    double a = std::sqrt(1 - u1), b = std::sqrt(u1);
    return Quat(b * std::cos(2 * kPi * u3), a * std::sin(2 * kPi * u2), a * std::cos(2 * kPi * u2),
                b * std::sin(2 * kPi * u3)).normalized();
  }
};

/// splitmix64 finaliser (a bijective 64-bit mix with full avalanche).
std::uint64_t hashMix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Standard normal of voxel `n` under `key` (counter-based: Box-Muller on two hashed counters).
double hashedNormal(std::uint64_t key, std::size_t n) {
  const std::uint64_t c = 2 * static_cast<std::uint64_t>(n);
  double u1 = (hashMix(key + (c + 1) * 0x9E3779B97F4A7C15ull) >> 11) * (1.0 / 9007199254740992.0);
  double u2 = (hashMix(key + (c + 2) * 0x9E3779B97F4A7C15ull) >> 11) * (1.0 / 9007199254740992.0);
  if (u1 < 1e-300) u1 = 1e-300;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

double legendre(int l, double x) {
  switch (l) {
    case 2: return 0.5 * (3 * x * x - 1);
    case 3: return 0.5 * (5 * x * x * x - 3 * x);
    case 4: return 0.125 * (35 * x * x * x * x - 30 * x * x + 3);
    default: return x;
  }
}

/// A grain shape in its body frame (voxel units).
struct Shape {
  GrainShape kind = GrainShape::Sphere;
  Vec3 axes = Vec3::Ones();  // semi-axes (sphere: r,r,r); blob: r0 in axes.x()
  struct Term { int l; double a; Vec3 d; };
  std::vector<Term> terms;   // blob harmonics
  double boundR = 1.0;       // bounding radius
  double minR = 1.0;         // min distance centre -> surface

  /// Distance from the centre to the surface along unit body-frame direction u.
  double radial(const Vec3& u) const {
    if (kind == GrainShape::Sphere) return axes.x();
    if (kind == GrainShape::Ellipsoid) {
      Vec3 w = u.cwiseQuotient(axes);
      return 1.0 / w.norm();
    }
    double f = 1.0;
    for (const auto& t : terms) f += t.a * legendre(t.l, u.dot(t.d));
    return axes.x() * f;
  }
  /// Implicit function: < 0 inside, 0 on the surface (|q|/radial(q/|q|) - 1).
  double implicit(const Vec3& q) const {
    double n = q.norm();
    if (n < 1e-12) return -1.0;
    if (kind == GrainShape::Ellipsoid) return q.cwiseQuotient(axes).norm() - 1.0;
    return n / radial(q / n) - 1.0;
  }
  /// Support function h(u) = max_{x in shape} x.u (exact for spheres/ellipsoids, bound for blobs).
  double support(const Vec3& u) const {
    if (kind == GrainShape::Sphere) return axes.x();
    if (kind == GrainShape::Ellipsoid) return u.cwiseProduct(axes).norm();
    return boundR;
  }
};

/// A placed body: shape + pose (+ optional fragment sector) in voxel units.
struct Body {
  const Shape* shape = nullptr;
  Vec3 c = Vec3::Zero();
  Mat3 R = Mat3::Identity();
  int sectors = 0, sector = -1;  // fragment: sector index among `sectors` around axis
  Vec3 axis = Vec3::UnitZ(), ref = Vec3::UnitX();  // body frame
  bool inside(const Vec3& p) const {
    Vec3 q = R.transpose() * (p - c);
    if (shape->implicit(q) > 0.0) return false;
    if (sectors >= 2) {
      Vec3 ref2 = axis.cross(ref);
      double ang = std::atan2(q.dot(ref2), q.dot(ref));
      if (ang < 0) ang += 2 * kPi;
      int s = std::min(sectors - 1, static_cast<int>(ang / (2 * kPi / sectors)));
      return s == sector;
    }
    return true;
  }
  /// Fast classification of a voxel (centre p): +1 all inside, -1 all outside, 0 = boundary.
  int classify(const Vec3& p) const {
    if (sectors >= 2) return 0;
    Vec3 q = R.transpose() * (p - c);
    double n = q.norm();
    if (n < 1e-9) return 1;
    double r = shape->radial(q / n);
    double slack = 1.0 + 0.25 * (shape->boundR - shape->minR);  // radial vs normal distance
    if (n < r - slack) return 1;
    if (n > r + slack) return -1;
    return 0;
  }
};

struct Raster {
  std::vector<float> occ;    // summed fractions
  std::vector<float> best;   // best fraction so far
  LabelVolume labels;
};

struct BodyStats {
  double frac = 0.0;
  Vec3 moment = Vec3::Zero();
  bool touches = false;
};

BodyStats rasterize(const Body& b, int id, Raster& r, int ss) {
  const auto& L = r.labels;
  const int nx = L.nx(), ny = L.ny(), nz = L.nz();
  const double R = b.shape->boundR + 1.5;
  int i0 = std::max(0, static_cast<int>(std::floor(b.c.x() - R))), i1 = std::min(nx - 1, static_cast<int>(std::ceil(b.c.x() + R)));
  int j0 = std::max(0, static_cast<int>(std::floor(b.c.y() - R))), j1 = std::min(ny - 1, static_cast<int>(std::ceil(b.c.y() + R)));
  int k0 = std::max(0, static_cast<int>(std::floor(b.c.z() - R))), k1 = std::min(nz - 1, static_cast<int>(std::ceil(b.c.z() + R)));
  BodyStats st;
  if (i0 > i1 || j0 > j1 || k0 > k1) return st;
  const double inv = 1.0 / ss, total = static_cast<double>(ss) * ss * ss;
  double fracSum = 0.0, mx = 0.0, my = 0.0, mz = 0.0;
  bool touches = false;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : fracSum, mx, my, mz) reduction(|| : touches)
  for (int k = k0; k <= k1; ++k) {
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        Vec3 p(i, j, k);
        int cls = b.classify(p);
        double f;
        if (cls > 0) f = 1.0;
        else if (cls < 0) continue;
        else {
          int in = 0;
          for (int a = 0; a < ss; ++a)
            for (int bb = 0; bb < ss; ++bb)
              for (int cc = 0; cc < ss; ++cc)
                in += b.inside(Vec3(i - 0.5 + (a + 0.5) * inv, j - 0.5 + (bb + 0.5) * inv, k - 0.5 + (cc + 0.5) * inv));
          if (in == 0) continue;
          f = in / total;
        }
        std::size_t n = L.index(i, j, k);
        r.occ[n] += static_cast<float>(f);
        if (f >= 0.5 && f > r.best[n]) {
          r.best[n] = static_cast<float>(f);
          r.labels[n] = id;
        }
        fracSum += f;
        mx += f * i; my += f * j; mz += f * k;
        if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) touches = true;
      }
    }
  }
  st.frac = fracSum;
  st.moment = Vec3(mx, my, mz);
  st.touches = touches;
  return st;
}

Shape makeShape(GrainShape kind, double req, const SynthOptions& o, Rng& rng) {
  Shape s;
  s.kind = kind;
  if (kind == GrainShape::Sphere) {
    s.axes = Vec3::Constant(req);
    s.boundR = s.minR = req;
  } else if (kind == GrainShape::Ellipsoid) {
    double alpha, beta;  // L/S and I/S
    if (o.ratioMin > 0) {
      beta = rng.uniform(o.ratioMin, o.ratioMax);
      alpha = beta * rng.uniform(o.ratioMin, o.ratioMax);
    } else {
      alpha = rng.uniform(1.0, std::max(1.0, o.aspectMax));
      beta = rng.uniform(1.0, alpha);
    }
    Vec3 a(alpha, beta, 1.0);
    a /= std::cbrt(alpha * beta);
    s.axes = a * req;
    s.boundR = s.axes.maxCoeff();
    s.minR = s.axes.minCoeff();
  } else {
    const int K = 4;
    for (int t = 0; t < K; ++t) {
      Shape::Term term;
      term.l = 2 + static_cast<int>(rng.uniform() * 3) % 3;
      term.a = rng.uniform(-1.0, 1.0) * o.blobAmplitude / std::sqrt(static_cast<double>(K));
      term.d = rng.unitVector();
      s.terms.push_back(term);
    }
    s.axes = Vec3::Ones();
    // quadrature on a Fibonacci sphere: volume, extremes
    const int M = 3000;
    double v = 0.0, mn = 1e300, mxr = 0.0;
    for (int m = 0; m < M; ++m) {
      double z = 1.0 - (2.0 * m + 1.0) / M, rr = std::sqrt(std::max(0.0, 1 - z * z));
      double phi = m * 2.399963229728653;
      double rad = s.radial(Vec3(rr * std::cos(phi), rr * std::sin(phi), z));
      v += rad * rad * rad;
      mn = std::min(mn, rad);
      mxr = std::max(mxr, rad);
    }
    v *= 4.0 * kPi / M / 3.0;
    double r0 = req / std::cbrt(v * 3.0 / (4.0 * kPi));
    s.axes = Vec3::Constant(r0);
    s.boundR = mxr * r0 * 1.02;
    s.minR = mn * r0;
  }
  return s;
}

double shapeVolume(const Shape& s) {
  if (s.kind == GrainShape::Blob) {
    const int M = 6000;
    double v = 0.0;
    for (int m = 0; m < M; ++m) {
      double z = 1.0 - (2.0 * m + 1.0) / M, rr = std::sqrt(std::max(0.0, 1 - z * z));
      double phi = m * 2.399963229728653;
      double rad = s.radial(Vec3(rr * std::cos(phi), rr * std::sin(phi), z));
      v += rad * rad * rad;
    }
    return v * 4.0 * kPi / M / 3.0;
  }
  return 4.0 / 3.0 * kPi * s.axes.prod();
}

/// Gap along the centre line between two posed shapes (voxels).
double pairGap(const Shape& a, const Vec3& ca, const Mat3& Ra, const Shape& b, const Vec3& cb, const Mat3& Rb, Vec3* dir) {
  Vec3 d = cb - ca;
  double n = d.norm();
  if (n < 1e-9) { if (dir) *dir = Vec3::UnitZ(); return -a.boundR - b.boundR; }
  Vec3 u = d / n;
  if (dir) *dir = u;
  return n - a.radial(Ra.transpose() * u) - b.radial(Rb.transpose() * (-u));
}

}  // namespace

const char* grainShapeName(GrainShape s) {
  switch (s) {
    case GrainShape::Sphere: return "sphere";
    case GrainShape::Ellipsoid: return "ellipsoid";
    case GrainShape::Blob: return "blob";
    case GrainShape::Mixed: return "mixed";
  }
  return "?";
}

GrainShape parseGrainShape(const std::string& s) {
  if (s == "sphere") return GrainShape::Sphere;
  if (s == "ellipsoid") return GrainShape::Ellipsoid;
  if (s == "blob") return GrainShape::Blob;
  if (s == "mixed") return GrainShape::Mixed;
  throwValue({}, "shape", s, "unknown grain shape", "sphere, ellipsoid, blob or mixed");
}

SynthResult synthesizePacking(const SynthOptions& o) {
  requireInRange(o.grainCount, 1, 100000, "grain_count");
  requireInRange(o.radiusMin, 1.5, 1000, "radius_min");
  requireInRange(o.radiusMax, o.radiusMin, 1000, "radius_max");
  requireInRange(o.aspectMax, 1.0, 5.0, "aspect_max");
  if (o.ratioMin != 0.0) {
    requireInRange(o.ratioMin, 1.0, 3.0, "ratio_min");
    requireInRange(o.ratioMax, o.ratioMin, 3.0, "ratio_max");
  }
  requireInRange(o.blobAmplitude, 0.0, 0.5, "blob_amplitude");
  requireInRange(o.margin, 0.0, 1000, "margin");
  requireInRange(o.voxelSize, 1e-12, 1e3, "voxel_size");
  requireInRange(o.supersample, 1, 16, "supersample");
  requireInRange(o.blurSigma, 0.0, 50, "blur_sigma");
  requireInRange(o.contactGap, -1.0, 10.0, "contact_gap");
  requireInRange(o.relaxIterations, 0, 100000, "relax_iterations");
  requireInRange(o.ringAmplitude, 0.0, 10.0, "ring_amplitude");
  requireInRange(o.fragments, 2, 8, "fragments");
  requireInRange(o.splitGrains, 0, 1000, "split_grains");
  requireInRange(o.maxRotationDeg, 0.0, 180.0, "max_rotation_deg");
  requireInRange(o.maxTranslation, 0.0, 100.0, "max_translation");
  requireInRange(o.commonTranslation, 0.0, 100.0, "common_translation");
  requireInRange(o.fragmentSeparation, 0.0, 100.0, "fragment_separation");
  if (std::isnan(o.snr)) throwValue({}, "snr", "nan", "SNR must be a number", "> 0 (or <= 0 / inf for no noise)");
  if (o.nx < 0 || o.ny < 0 || o.nz < 0) throwValue({}, "dims", "negative", "volume dimensions must be >= 0", ">= 0");

  Rng rng(o.seed);
  const int N = o.grainCount;
  // --- shapes -------------------------------------------------------------------------------
  std::vector<Shape> shapes(N);
  double grainVol = 0.0, maxBound = 0.0;
  for (int g = 0; g < N; ++g) {
    double req = rng.uniform(o.radiusMin, o.radiusMax);
    GrainShape kind = o.shape;
    if (kind == GrainShape::Mixed) kind = static_cast<GrainShape>(g % 3);
    shapes[g] = makeShape(kind, req, o, rng);
    grainVol += 4.0 / 3.0 * kPi * req * req * req;
    maxBound = std::max(maxBound, shapes[g].boundR);
  }
  // --- container ----------------------------------------------------------------------------
  const double phi = 0.55;
  double Rc;  // cylinder radius or box half-width (voxels)
  if (o.nx > 0 && o.ny > 0) Rc = 0.5 * (std::min(o.nx, o.ny) - 1) - o.margin;
  else Rc = std::max(std::cbrt(grainVol / (phi * 2.0 * kPi)), 1.25 * maxBound);
  if (Rc < maxBound * 1.01) throwValue({}, "dims", std::to_string(o.nx) + "x" + std::to_string(o.ny),
                                       "volume too narrow for the largest grain", "nx, ny >= 2 (max grain radius + margin)");
  const int nx = o.nx > 0 ? o.nx : static_cast<int>(std::ceil(2 * (Rc + o.margin))) + 1;
  const int ny = o.ny > 0 ? o.ny : nx;
  const double cx = 0.5 * (nx - 1), cy = 0.5 * (ny - 1);
  const double zFloor = o.margin;
  // --- initial positions (random sequential addition in a tall column) -----------------------
  std::vector<Vec3> pos(N);
  std::vector<Mat3> rot(N);
  std::vector<Quat> quat(N);
  double colH = std::max(4.0 * maxBound, grainVol / (kPi * Rc * Rc) / 0.3);
  for (int g = 0; g < N; ++g) {
    quat[g] = shapes[g].kind == GrainShape::Sphere ? Quat::Identity() : rng.rotation();
    rot[g] = quat[g].toRotationMatrix();
    double rb = shapes[g].boundR;
    Vec3 best = Vec3::Zero();
    double bestOv = 1e300;
    for (int t = 0; t < 60; ++t) {
      Vec3 p;
      double lim = Rc - rb;
      if (o.cylinder) {
        double rr = lim * std::sqrt(rng.uniform()), a = rng.uniform(0, 2 * kPi);
        p = Vec3(cx + rr * std::cos(a), cy + rr * std::sin(a), 0);
      } else {
        p = Vec3(cx + rng.uniform(-lim, lim), cy + rng.uniform(-lim, lim), 0);
      }
      p.z() = zFloor + rb + rng.uniform(0, colH);
      double ov = 0.0;
      for (int h = 0; h < g; ++h) ov = std::max(ov, rb + shapes[h].boundR - (p - pos[h]).norm());
      if (ov < bestOv) { bestOv = ov; best = p; }
      if (ov <= 0) break;
    }
    pos[g] = best;
  }
  // --- settle: gravity + overlap projection -------------------------------------------------
  std::vector<int> order(N);
  auto project = [&](double gapTarget) {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return pos[a].z() < pos[b].z(); });
    double maxOv = 0.0;
    for (int ia = 0; ia < N; ++ia) {
      int a = order[ia];
      for (int ib = ia + 1; ib < N; ++ib) {
        int b = order[ib];
        if (pos[b].z() - pos[a].z() > shapes[a].boundR + maxBound + gapTarget) break;
        Vec3 d = pos[b] - pos[a];
        double rsum = shapes[a].boundR + shapes[b].boundR + gapTarget;
        if (d.squaredNorm() >= rsum * rsum) continue;
        Vec3 u;
        double gap = pairGap(shapes[a], pos[a], rot[a], shapes[b], pos[b], rot[b], &u) - gapTarget;
        if (gap < 0) {
          pos[a] += 0.5 * gap * u;
          pos[b] -= 0.5 * gap * u;
          maxOv = std::max(maxOv, -gap);
        }
      }
    }
    for (int g = 0; g < N; ++g) {  // walls and floor
      double hz = shapes[g].support(rot[g].transpose() * Vec3::UnitZ());
      if (pos[g].z() < zFloor + hz) pos[g].z() = zFloor + hz;
      if (o.cylinder) {
        Vec3 rxy(pos[g].x() - cx, pos[g].y() - cy, 0);
        double rr = rxy.norm();
        Vec3 u = rr > 1e-9 ? Vec3(rxy / rr) : Vec3(Vec3::UnitX());
        double h = shapes[g].support(rot[g].transpose() * u);
        if (rr + h > Rc) { double nr = std::max(0.0, Rc - h); pos[g].x() = cx + u.x() * nr; pos[g].y() = cy + u.y() * nr; }
      } else {
        for (int ax = 0; ax < 2; ++ax) {
          double c0 = ax == 0 ? cx : cy;
          Vec3 e = ax == 0 ? Vec3(Vec3::UnitX()) : Vec3(Vec3::UnitY());
          double h = shapes[g].support(rot[g].transpose() * e);
          pos[g][ax] = std::clamp(pos[g][ax], c0 - Rc + h, c0 + Rc - h);
        }
      }
    }
    return maxOv;
  };
  const int iters = o.relaxIterations;
  for (int it = 0; it < iters; ++it) {
    double x = 1.0 - static_cast<double>(it) / iters;
    double g = 1.0 * x * x + 0.03;
    for (int n = 0; n < N; ++n) pos[n].z() -= g;
    for (int p = 0; p < 3; ++p) project(o.contactGap);
  }
  for (int p = 0; p < 200; ++p)
    if (project(o.contactGap) < 1e-3) break;
  // --- trim / size the volume ---------------------------------------------------------------
  double top = 0.0;
  for (int g = 0; g < N; ++g) top = std::max(top, pos[g].z() + shapes[g].support(rot[g].transpose() * Vec3::UnitZ()));
  const int nz = o.nz > 0 ? o.nz : static_cast<int>(std::ceil(top + o.margin)) + 1;
  std::vector<int> keep;
  for (int g = 0; g < N; ++g)
    if (o.nz <= 0 || pos[g].z() + shapes[g].support(rot[g].transpose() * Vec3::UnitZ()) <= nz - 1 - 0.5 * o.margin) keep.push_back(g);
  if (keep.empty()) throwValue({}, "nz", std::to_string(o.nz), "no grain fits in the volume height", "larger nz or 0 (auto)");

  SynthResult res;
  res.requested = N;
  const double h = o.voxelSize;
  res.cylinderRadius = o.cylinder ? Rc * h : 0.0;
  res.cylinderAxisPoint = o.origin + Vec3(cx, cy, 0) * h;
  double moldVol = (o.cylinder ? kPi * Rc * Rc : 4 * Rc * Rc) * std::max(1.0, top - zFloor);
  double keptVol = 0.0;
  for (int g : keep) keptVol += shapeVolume(shapes[g]);
  res.solidFraction = keptVol / moldVol;

  const double noiseSigma = (o.snr > 0 && std::isfinite(o.snr)) ? std::abs(o.grainValue - o.backgroundValue) / o.snr : 0.0;
  // Ring radii fixed once so both scans share the detector defect.
  std::vector<std::pair<double, double>> rings;
  for (int r = 0; r < (o.ringAmplitude > 0 ? o.ringCount : 0); ++r)
    rings.emplace_back(rng.uniform(2.0, Rc + o.margin), (rng.uniform() < 0.5 ? -1 : 1) * o.ringAmplitude * rng.uniform(0.5, 1.0));

  auto render = [&](const std::vector<Body>& bodies, const std::vector<int>& ids, std::uint64_t noiseSeed,
                    std::vector<BodyStats>& stats) {
    Raster r;
    r.labels = LabelVolume(nx, ny, nz, h, o.origin, 0);
    r.occ.assign(r.labels.size(), 0.f);
    r.best.assign(r.labels.size(), 0.f);
    stats.clear();
    for (std::size_t b = 0; b < bodies.size(); ++b) stats.push_back(rasterize(bodies[b], ids[b], r, o.supersample));
    Volume<float> grey(nx, ny, nz, h, o.origin, 0.f);
    const float bg = static_cast<float>(o.backgroundValue), dv = static_cast<float>(o.grainValue - o.backgroundValue);
    for (std::size_t n = 0; n < grey.size(); ++n) grey[n] = bg + dv * std::min(1.f, r.occ[n]);
    if (o.blurSigma > 0) grey = gaussianFilter(grey, o.blurSigma);
    const double contrast = o.grainValue - o.backgroundValue;
    // Counter-based noise: voxel n gets a standard normal from two hashed counters of one key per
    // scan, so every voxel is independent of every other (whatever the thread split) and the two
    // scans are independent. (Seeding one splitmix stream per slice with consecutive seeds made
    // slice k+2 a one-voxel shift of slice k: structured, correlated noise.)
    const std::uint64_t noiseKey = hashMix(noiseSeed ^ 0xD1B54A32D192ED03ull);
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nz; ++k) {
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          double v = grey(i, j, k);
          if (!rings.empty()) {
            double rho = std::hypot(i - cx, j - cy);
            for (const auto& [rr, amp] : rings) v += amp * contrast * std::exp(-0.5 * (rho - rr) * (rho - rr) / 0.49);
          }
          if (noiseSigma > 0) v += noiseSigma * hashedNormal(noiseKey, grey.index(i, j, k));
          grey(i, j, k) = static_cast<float>(v);
        }
    }
    SynthScan scan;
    scan.grey = std::move(grey);
    scan.labels = std::move(r.labels);
    return scan;
  };
  auto toPhys = [&](const Vec3& p) { return Vec3(o.origin + p * h); };

  // --- scan 0 -------------------------------------------------------------------------------
  std::vector<Body> bodies;
  std::vector<int> ids;
  for (std::size_t n = 0; n < keep.size(); ++n) {
    int g = keep[n];
    Body b;
    b.shape = &shapes[g];
    b.c = pos[g];
    b.R = rot[g];
    bodies.push_back(b);
    ids.push_back(static_cast<int>(n) + 1);
  }
  std::vector<BodyStats> stats;
  res.scan0 = render(bodies, ids, (o.noiseSeed ? hashMix(o.noiseSeed ^ 0xA0761D6478BD642Full) : o.seed) * 7 + 1, stats);
  const double h3 = h * h * h;
  for (std::size_t n = 0; n < keep.size(); ++n) {
    const Shape& s = shapes[keep[n]];
    SynthGrain gr;
    gr.id = ids[n];
    gr.shape = s.kind;
    gr.centre = toPhys(pos[keep[n]]);
    gr.centroid = stats[n].frac > 0 ? toPhys(stats[n].moment / stats[n].frac) : gr.centre;
    gr.radii = s.axes * h;
    gr.orientation = quat[keep[n]];
    gr.volume = shapeVolume(s) * h3;
    gr.voxelVolume = stats[n].frac * h3;
    gr.equivalentRadius = std::cbrt(3.0 * gr.volume / (4.0 * kPi));
    gr.inscribedRadius = s.minR * h;
    gr.touchesBoundary = stats[n].touches;
    res.scan0.grains.push_back(gr);
  }
  // truth contacts
  for (std::size_t a = 0; a < keep.size(); ++a)
    for (std::size_t b = a + 1; b < keep.size(); ++b) {
      int ga = keep[a], gb = keep[b];
      if ((pos[gb] - pos[ga]).norm() > shapes[ga].boundR + shapes[gb].boundR + 2.0) continue;
      Vec3 u;
      double gap = pairGap(shapes[ga], pos[ga], rot[ga], shapes[gb], pos[gb], rot[gb], &u);
      if (gap > 2.0) continue;
      SynthContact c;
      c.a = ids[a];
      c.b = ids[b];
      c.gap = gap * h;
      if (shapes[ga].kind == GrainShape::Sphere && shapes[gb].kind == GrainShape::Sphere) {
        c.normal = u;
      } else {  // normal from the implicit-function gradients at the contact point on the centre line
        Vec3 pa = pos[ga] + u * shapes[ga].radial(rot[ga].transpose() * u);
        Vec3 pb = pos[gb] - u * shapes[gb].radial(rot[gb].transpose() * (-u));
        Vec3 p = 0.5 * (pa + pb);
        auto grad = [&](int g) {
          Vec3 gr;
          for (int ax = 0; ax < 3; ++ax) {
            Vec3 e = Vec3::Zero();
            e[ax] = 1e-3;
            gr[ax] = shapes[g].implicit(rot[g].transpose() * (p + e - pos[g])) - shapes[g].implicit(rot[g].transpose() * (p - e - pos[g]));
          }
          return Vec3(gr.normalized());
        };
        Vec3 nrm = grad(ga) - grad(gb);
        c.normal = nrm.norm() > 1e-9 ? Vec3(nrm.normalized()) : u;
      }
      res.contacts.push_back(c);
    }
  if (!o.secondScan) {
    for (const auto& g : res.scan0.grains) { SynthMotion m; m.id = g.id; res.motions.push_back(m); }
    return res;
  }
  // --- motions for scan 1 -------------------------------------------------------------------
  const std::size_t K = keep.size();
  Vec3 common = rng.unitVector() * o.commonTranslation;
  std::vector<Vec3> jitter(K);
  std::vector<Quat> drot(K);
  for (std::size_t n = 0; n < K; ++n) {
    jitter[n] = rng.inBall(o.maxTranslation);
    double ang = rng.uniform(0.4, 1.0) * o.maxRotationDeg * kPi / 180.0;
    drot[n] = Quat(Eigen::AngleAxisd(ang, rng.unitVector()));
  }
  std::vector<double> scale(K, 1.0);
  auto pose1 = [&](std::size_t n, Vec3& c, Mat3& R) {
    Quat q = Quat::Identity().slerp(scale[n], drot[n]);
    c = pos[keep[n]] + common + scale[n] * jitter[n];
    R = q.toRotationMatrix() * rot[keep[n]];
  };
  for (int pass = 0; pass < 8; ++pass) {  // shrink random parts where they would create overlaps
    bool changed = false;
    for (std::size_t a = 0; a < K; ++a)
      for (std::size_t b = a + 1; b < K; ++b) {
        int ga = keep[a], gb = keep[b];
        if ((pos[gb] - pos[ga]).norm() > shapes[ga].boundR + shapes[gb].boundR + 2 * o.maxTranslation + 1) continue;
        double g0 = pairGap(shapes[ga], pos[ga], rot[ga], shapes[gb], pos[gb], rot[gb], nullptr);
        Vec3 c1a, c1b;
        Mat3 R1a, R1b;
        pose1(a, c1a, R1a);
        pose1(b, c1b, R1b);
        double g1 = pairGap(shapes[ga], c1a, R1a, shapes[gb], c1b, R1b, nullptr);
        if (g1 < std::min(g0, 0.0) - 0.25) {
          scale[a] = pass == 7 ? 0.0 : 0.5 * scale[a];
          scale[b] = pass == 7 ? 0.0 : 0.5 * scale[b];
          changed = true;
        }
      }
    if (!changed) break;
  }
  // choose split grains: interior grains with the largest volume
  std::vector<std::size_t> cand;
  for (std::size_t n = 0; n < K; ++n)
    if (!res.scan0.grains[n].touchesBoundary) cand.push_back(n);
  std::sort(cand.begin(), cand.end(), [&](std::size_t a, std::size_t b) { return res.scan0.grains[a].volume > res.scan0.grains[b].volume; });
  std::vector<bool> split(K, false);
  for (int s = 0; s < o.splitGrains && s < static_cast<int>(cand.size()); ++s) split[cand[s]] = true;

  std::vector<Body> bodies1;
  std::vector<int> ids1;
  std::vector<std::pair<std::size_t, int>> owner;  // (grain index, fragment or -1)
  int nextId = static_cast<int>(K) + 1;
  res.motions.resize(K);
  for (std::size_t n = 0; n < K; ++n) {
    Vec3 c;
    Mat3 R;
    pose1(n, c, R);
    SynthMotion& m = res.motions[n];
    m.id = ids[n];
    m.translation = (c - pos[keep[n]]) * h;
    m.rotation = Quat(R * rot[keep[n]].transpose()).normalized();
    m.rotationDeg = Eigen::AngleAxisd(m.rotation).angle() * 180.0 / kPi;
    if (!split[n]) {
      Body b;
      b.shape = &shapes[keep[n]];
      b.c = c;
      b.R = R;
      bodies1.push_back(b);
      ids1.push_back(ids[n]);
      owner.emplace_back(n, -1);
      continue;
    }
    m.fractured = true;
    // break plane: among candidate orientations, the one whose fragments move most freely into
    // the pores (largest minimum gap of the displaced fragments to the other grains)
    Vec3 axis = Vec3::UnitZ(), ref = Vec3::UnitX();
    double bestScore = -1e300;
    for (int cnd = 0; cnd < 48; ++cnd) {
      Vec3 ax = rng.unitVector();
      Vec3 rf = ax.unitOrthogonal();
      rf = Eigen::AngleAxisd(rng.uniform(0, 2 * kPi), ax) * rf;
      double score = 1e300;
      for (int f = 0; f < o.fragments; ++f) {
        double mid = (f + 0.5) * 2 * kPi / o.fragments;
        Vec3 cf = c + R * (std::cos(mid) * rf + std::sin(mid) * ax.cross(rf)) * o.fragmentSeparation;
        for (std::size_t n2 = 0; n2 < K; ++n2) {
          if (n2 == n) continue;
          Vec3 c2;
          Mat3 R2;
          pose1(n2, c2, R2);
          if ((c2 - cf).norm() > shapes[keep[n]].boundR + shapes[keep[n2]].boundR + 2 * o.fragmentSeparation + 2) continue;
          score = std::min(score, pairGap(shapes[keep[n]], cf, R, shapes[keep[n2]], c2, R2, nullptr));
        }
      }
      if (score > bestScore) { bestScore = score; axis = ax; ref = rf; }
    }
    for (int f = 0; f < o.fragments; ++f) {
      Body b;
      b.shape = &shapes[keep[n]];
      b.R = R;
      b.sectors = o.fragments;
      b.sector = f;
      b.axis = axis;
      b.ref = ref;
      double mid = (f + 0.5) * 2 * kPi / o.fragments;
      Vec3 dirBody = std::cos(mid) * ref + std::sin(mid) * axis.cross(ref);
      b.c = c + R * dirBody * o.fragmentSeparation;
      bodies1.push_back(b);
      ids1.push_back(nextId);
      m.fragmentIds.push_back(nextId);
      owner.emplace_back(n, f);
      ++nextId;
    }
  }
  res.scan1 = render(bodies1, ids1, (o.noiseSeed ? hashMix(o.noiseSeed ^ 0xA0761D6478BD642Full) : o.seed) * 7 + 2, stats);
  for (std::size_t b = 0; b < bodies1.size(); ++b) {
    auto [n, f] = owner[b];
    const Shape& s = *bodies1[b].shape;
    SynthGrain gr;
    gr.id = ids1[b];
    gr.shape = s.kind;
    gr.centre = toPhys(bodies1[b].c);
    gr.centroid = stats[b].frac > 0 ? toPhys(stats[b].moment / stats[b].frac) : gr.centre;
    gr.radii = s.axes * h;
    gr.orientation = Quat(bodies1[b].R).normalized();
    gr.voxelVolume = stats[b].frac * h3;
    gr.volume = f < 0 ? shapeVolume(s) * h3 : gr.voxelVolume;
    gr.equivalentRadius = std::cbrt(3.0 * gr.volume / (4.0 * kPi));
    gr.inscribedRadius = f < 0 ? s.minR * h : 0.0;
    gr.touchesBoundary = stats[b].touches;
    gr.parentId = f < 0 ? 0 : ids[n];
    if (f >= 0) res.motions[n].fragmentVolumes.push_back(gr.voxelVolume);
    res.scan1.grains.push_back(gr);
  }
  return res;
}

Table truthTable(const SynthScan& scan, const std::vector<SynthContact>& contacts, double certainGap) {
  Table t({"id", "volume", "equivalent_radius", "x", "y", "z", "inscribed_radius", "coordination_number", "shape",
           "radius_a", "radius_b", "radius_c", "qw", "qx", "qy", "qz", "centroid_x", "centroid_y", "centroid_z",
           "voxel_volume", "touches_boundary", "parent_id"});
  std::vector<int> maxId;
  int mx = 0;
  for (const auto& g : scan.grains) mx = std::max(mx, g.id);
  std::vector<int> coord(mx + 1, 0);
  for (const auto& c : contacts)
    if (c.gap <= certainGap && c.a <= mx && c.b <= mx) { ++coord[c.a]; ++coord[c.b]; }
  for (const auto& g : scan.grains) {
    t.addRow({double(g.id), g.volume, g.equivalentRadius, g.centre.x(), g.centre.y(), g.centre.z(), g.inscribedRadius,
              double(coord[g.id]), double(static_cast<int>(g.shape)), g.radii.x(), g.radii.y(), g.radii.z(),
              g.orientation.w(), g.orientation.x(), g.orientation.y(), g.orientation.z(), g.centroid.x(), g.centroid.y(),
              g.centroid.z(), g.voxelVolume, g.touchesBoundary ? 1.0 : 0.0, double(g.parentId)});
  }
  return t;
}

std::map<int, int> matchLabelsByOverlap(const LabelVolume& truth, const LabelVolume& labels) {
  if (truth.size() != labels.size())
    throwValue("labels", "dimensions", std::to_string(labels.size()) + " voxels", "segmentation and truth differ in size",
               std::to_string(truth.size()) + " voxels");
  std::map<std::pair<int, int>, std::int64_t> overlap;
  std::map<int, std::int64_t> nTruth, nLabel;
  for (std::size_t n = 0; n < truth.size(); ++n) {
    if (truth[n]) nTruth[truth[n]]++;
    if (labels[n]) nLabel[labels[n]]++;
    if (truth[n] && labels[n]) overlap[{truth[n], labels[n]}]++;
  }
  std::map<int, int> m;
  for (const auto& [k, c] : overlap)
    if (2 * c > nTruth[k.first] && 2 * c > nLabel[k.second]) m[k.first] = k.second;
  return m;
}

}  // namespace grainlab::imaging
