/// @file grain_table.cpp
/// @brief Per-label measurements (see grain_table.h).
#include "grainlab/imaging/grain_table.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "grainlab/core/error.h"
#include "grainlab/imaging/filters.h"
#include "grainlab/imaging/segment.h"

namespace grainlab::imaging {

namespace {
constexpr double kPi = 3.14159265358979323846;

struct Acc {
  std::int64_t n = 0;
  double s[3] = {0, 0, 0};
  double ss[6] = {0, 0, 0, 0, 0, 0};  // xx yy zz xy xz yz
  int lo[3] = {1 << 30, 1 << 30, 1 << 30}, hi[3] = {-1, -1, -1};
  bool touches = false;
  double crofton = 0.0;  // sum of c_d a_d N_d
  void add(const Acc& o) {
    n += o.n;
    for (int t = 0; t < 3; ++t) { s[t] += o.s[t]; lo[t] = std::min(lo[t], o.lo[t]); hi[t] = std::max(hi[t], o.hi[t]); }
    for (int t = 0; t < 6; ++t) ss[t] += o.ss[t];
    touches = touches || o.touches;
    crofton += o.crofton;
  }
};

// 13 forward lattice directions with Crofton weights (fraction of the sphere's solid angle per
// direction, Voronoi cells on the sphere; axis, face diagonal, body diagonal) times the area per lattice line, 1/|v|.
struct Dir { int d[3]; double w; };
std::vector<Dir> croftonDirs() {
  const double cAxis = 0.04577789, cFace = 0.03698062, cBody = 0.03519563;
  std::vector<Dir> dirs;
  for (int c = -1; c <= 1; ++c)
    for (int b = -1; b <= 1; ++b)
      for (int a = -1; a <= 1; ++a) {
        bool forward = c > 0 || (c == 0 && b > 0) || (c == 0 && b == 0 && a > 0);
        if (!forward) continue;
        int l1 = std::abs(a) + std::abs(b) + std::abs(c);
        double w = l1 == 1 ? cAxis : l1 == 2 ? cFace / std::sqrt(2.0) : cBody / std::sqrt(3.0);
        dirs.push_back({{a, b, c}, 4.0 * w});
      }
  return dirs;
}
}  // namespace

namespace {
/// Grey mass per label: label voxels plus pore voxels within `shell` (grown by 6-neighbour rings).
std::vector<double> greyMass(const LabelVolume& L, const Volume<float>& g, double pore, double grain, int shell, int maxId) {
  const int nx = L.nx(), ny = L.ny(), nz = L.nz();
  LabelVolume own = L;
  std::vector<std::size_t> front;
  for (std::size_t n = 0; n < L.size(); ++n)
    if (L[n] > 0) front.push_back(n);
  const std::size_t sy = nx, sz = static_cast<std::size_t>(nx) * ny;
  for (int ring = 0; ring < shell; ++ring) {
    std::vector<std::pair<std::size_t, std::int32_t>> next;
    for (std::size_t n : front) {
      const int i = static_cast<int>(n % nx), j = static_cast<int>((n / sy) % ny), k = static_cast<int>(n / sz);
      const bool ok[6] = {i > 0, i < nx - 1, j > 0, j < ny - 1, k > 0, k < nz - 1};
      const std::size_t nb[6] = {n - 1, n + 1, n - sy, n + sy, n - sz, n + sz};
      for (int t = 0; t < 6; ++t)
        if (ok[t] && own[nb[t]] == 0) next.emplace_back(nb[t], own[n]);
    }
    front.clear();
    for (auto [n, l] : next)
      if (own[n] == 0) { own[n] = -l; front.push_back(n); }  // negative: grown (pore) voxel
  }
  std::vector<double> mass(maxId + 1, 0.0);
  const double inv = 1.0 / (grain - pore);
  for (std::size_t n = 0; n < L.size(); ++n) {
    std::int32_t l = own[n] < 0 ? -own[n] : own[n];
    if (l > 0 && std::isfinite(g[n])) mass[l] += (g[n] - pore) * inv;
  }
  return mass;
}
}  // namespace

std::vector<GrainRecord> measureGrains(const LabelVolume& L, const GrainTableOptions& o, const Volume<float>* grey) {
  if (grey && grey->dims() != L.dims())
    throwValue({}, "grey", "dims", "grey volume and label volume dimensions differ", "same dimensions");
  std::int32_t maxId = 0;
  for (auto l : L.values()) {
    if (l < 0) throwValue({}, "label", std::to_string(l), "negative label in label volume", ">= 0");
    maxId = std::max(maxId, l);
  }
  if (maxId > 50'000'000) throwValue({}, "label", std::to_string(maxId), "label id too large", "<= 5e7 (relabel)");
  const int nx = L.nx(), ny = L.ny(), nz = L.nz();
  const auto dirs = croftonDirs();
  std::vector<Acc> acc(maxId + 1);
#pragma omp parallel
  {
    std::vector<Acc> local(maxId + 1);
#pragma omp for schedule(static)
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const std::int32_t a = L(i, j, k);
          if (a) {
            Acc& A = local[a];
            A.n++;
            const double x = i, y = j, z = k;
            A.s[0] += x; A.s[1] += y; A.s[2] += z;
            A.ss[0] += x * x; A.ss[1] += y * y; A.ss[2] += z * z; A.ss[3] += x * y; A.ss[4] += x * z; A.ss[5] += y * z;
            A.lo[0] = std::min(A.lo[0], i); A.lo[1] = std::min(A.lo[1], j); A.lo[2] = std::min(A.lo[2], k);
            A.hi[0] = std::max(A.hi[0], i); A.hi[1] = std::max(A.hi[1], j); A.hi[2] = std::max(A.hi[2], k);
            if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) A.touches = true;
          }
          for (const auto& d : dirs) {  // transitions along +d and, at the low border, from outside
            int p = i + d.d[0], q = j + d.d[1], r = k + d.d[2];
            std::int32_t b = (p >= 0 && q >= 0 && r >= 0 && p < nx && q < ny && r < nz) ? L(p, q, r) : 0;
            if (b != a) {
              if (a) local[a].crofton += d.w;
              if (b) local[b].crofton += d.w;
            }
            int pm = i - d.d[0], qm = j - d.d[1], rm = k - d.d[2];
            if (a && !(pm >= 0 && qm >= 0 && rm >= 0 && pm < nx && qm < ny && rm < nz)) local[a].crofton += d.w;
          }
        }
#pragma omp critical
    for (std::int32_t l = 1; l <= maxId; ++l)
      if (local[l].n || local[l].crofton > 0) acc[l].add(local[l]);
  }
  const double h = L.voxelSize(), h2 = h * h, h3 = h2 * h;
  std::vector<double> mass;
  if (grey) {
    double pore = o.poreLevel, grain = o.grainLevel;
    if (std::isnan(pore) || std::isnan(grain)) {
      auto lv = phaseLevels(*grey, L);
      if (std::isnan(pore)) pore = lv.first;
      if (std::isnan(grain)) grain = lv.second;
    }
    if (std::isfinite(pore) && std::isfinite(grain) && grain != pore) mass = greyMass(L, *grey, pore, grain, o.shell, maxId);
  }
  std::vector<GrainRecord> out;
  for (std::int32_t l = 1; l <= maxId; ++l) {
    const Acc& A = acc[l];
    if (!A.n) continue;
    GrainRecord g;
    g.id = l;
    g.voxels = A.n;
    g.voxelVolume = A.n * h3;
    g.volume = mass.empty() ? g.voxelVolume : std::max(0.0, mass[l]) * h3;
    g.equivalentRadius = std::cbrt(3.0 * g.volume / (4.0 * kPi));
    Vec3 c(A.s[0] / A.n, A.s[1] / A.n, A.s[2] / A.n);
    g.centroid = L.position(c.x(), c.y(), c.z());
    Mat3 C;
    C(0, 0) = A.ss[0] / A.n - c.x() * c.x() + 1.0 / 12;
    C(1, 1) = A.ss[1] / A.n - c.y() * c.y() + 1.0 / 12;
    C(2, 2) = A.ss[2] / A.n - c.z() * c.z() + 1.0 / 12;
    C(0, 1) = C(1, 0) = A.ss[3] / A.n - c.x() * c.y();
    C(0, 2) = C(2, 0) = A.ss[4] / A.n - c.x() * c.z();
    C(1, 2) = C(2, 1) = A.ss[5] / A.n - c.y() * c.z();
    Eigen::SelfAdjointEigenSolver<Mat3> es(C);
    for (int t = 0; t < 3; ++t) {  // descending
      g.axisLengths[t] = std::sqrt(std::max(0.0, 5.0 * es.eigenvalues()[2 - t])) * h;
      g.axes.col(t) = es.eigenvectors().col(2 - t);
    }
    if (g.axes.determinant() < 0) g.axes.col(2) *= -1.0;
    g.surfaceArea = A.crofton * h2;
    g.sphericity = g.surfaceArea > 0 ? std::cbrt(kPi) * std::pow(6.0 * g.volume, 2.0 / 3.0) / g.surfaceArea : 0.0;
    g.bboxMin = Vec3i(A.lo[0], A.lo[1], A.lo[2]);
    g.bboxMax = Vec3i(A.hi[0], A.hi[1], A.hi[2]);
    g.touchesBoundary = A.touches;
    out.push_back(g);
  }
  if (o.inscribed) {
#pragma omp parallel for schedule(dynamic, 1)
    for (std::size_t n = 0; n < out.size(); ++n) {
      GrainRecord& g = out[n];
      Vec3i lo = (g.bboxMin - Vec3i::Ones()).cwiseMax(Vec3i::Zero());
      Vec3i hi = (g.bboxMax + Vec3i::Ones()).cwiseMin(L.dims() - Vec3i::Ones());
      Vec3i d = hi - lo + Vec3i::Ones();
      Mask m(d.x(), d.y(), d.z(), 1.0, Vec3::Zero(), 0);
      m.setVoxelSize(L.voxelSize3());
      for (int k = 0; k < d.z(); ++k)
        for (int j = 0; j < d.y(); ++j)
          for (int i = 0; i < d.x(); ++i) m(i, j, k) = L(lo.x() + i, lo.y() + j, lo.z() + k) == g.id;
      Volume<float> D = distanceTransform(m, false);
      std::size_t best = 0;
      float bv = -1.f;
      for (std::size_t t = 0; t < D.size(); ++t)
        if (std::isfinite(D[t]) && D[t] > bv) { bv = D[t]; best = t; }
      if (bv <= 0.f) continue;
      int i = static_cast<int>(best % d.x()), j = static_cast<int>((best / d.x()) % d.y()), k = static_cast<int>(best / (static_cast<std::size_t>(d.x()) * d.y()));
      // Sub-voxel refinement: near its maximum the distance map of a rounded grain is a cone,
      // D(p) = R - |p - c|; fit (c, R) to the 3x3x3 neighbourhood by Gauss-Newton.
      Vec3 pos(i, j, k);
      double peak = bv;
      {
        std::vector<Vec3> pts;
        std::vector<double> val;
        for (int c3 = -1; c3 <= 1; ++c3)
          for (int b3 = -1; b3 <= 1; ++b3)
            for (int a3 = -1; a3 <= 1; ++a3) {
              int a = i + a3, b = j + b3, c = k + c3;
              if (a < 0 || b < 0 || c < 0 || a >= d.x() || b >= d.y() || c >= d.z()) continue;
              if (!std::isfinite(D(a, b, c)) || D(a, b, c) <= 0) continue;
              pts.emplace_back(a, b, c);
              val.push_back(D(a, b, c));
            }
        Vec3 cc = pos;
        double R = bv;
        bool ok = pts.size() >= 10;
        for (int it = 0; it < 10 && ok; ++it) {
          Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
          Eigen::Vector4d Jtr = Eigen::Vector4d::Zero();
          for (std::size_t t = 0; t < pts.size(); ++t) {
            Vec3 dv = pts[t] - cc;
            double dist = std::max(dv.norm(), 1e-6);
            double r = val[t] - (R - dist);
            Eigen::Vector4d J;
            // r = val - R + |p - c|: dr/dc = -(p - c)/|p - c|, dr/dR = -1
            J << -dv.x() / dist, -dv.y() / dist, -dv.z() / dist, -1.0;
            JtJ += J * J.transpose();
            Jtr += J * r;
          }
          Eigen::Vector4d step = JtJ.ldlt().solve(-Jtr);
          if (!step.allFinite()) { ok = false; break; }
          cc += step.head<3>();
          R += step[3];
          if (step.norm() < 1e-6) break;
        }
        double ss = 0;
        for (std::size_t t = 0; t < pts.size() && ok; ++t) {
          double r = val[t] - (R - (pts[t] - cc).norm());
          ss += r * r;
        }
        const double rms = ok ? std::sqrt(ss / pts.size()) : 1e9;
        // accept only a cone-like neighbourhood (a ridge, e.g. along an ellipsoid's long axis, is not)
        if (ok && rms < o.coneFitTolerance && (cc - pos).norm() <= 1.0 && R >= bv - 1e-6 && R <= bv + 1.0) { pos = cc; peak = R; }
      }
      g.inscribedRadius = std::max(0.0, peak - o.inscribedOffset) * h;
      g.inscribedCentre = L.position(lo.x() + pos.x(), lo.y() + pos.y(), lo.z() + pos.z());
    }
  }
  return out;
}

Table grainTable(const std::vector<GrainRecord>& grains, const LabelVolume& L) {
  Table t({"id", "volume", "equivalent_radius", "x", "y", "z", "inscribed_radius", "coordination_number", "voxels",
           "voxel_volume", "inscribed_x", "inscribed_y", "inscribed_z", "axis_a", "axis_b", "axis_c", "axis1_x", "axis1_y", "axis1_z",
           "axis2_x", "axis2_y", "axis2_z", "axis3_x", "axis3_y", "axis3_z", "surface_area", "sphericity",
           "bbox_min_x", "bbox_min_y", "bbox_min_z", "bbox_max_x", "bbox_max_y", "bbox_max_z", "touches_boundary"});
  const Vec3 hv = L.voxelSize3();
  for (const auto& g : grains) {
    Vec3 bl = L.position(g.bboxMin.x(), g.bboxMin.y(), g.bboxMin.z()) - 0.5 * hv;
    Vec3 bh = L.position(g.bboxMax.x(), g.bboxMax.y(), g.bboxMax.z()) + 0.5 * hv;
    t.addRow({double(g.id), g.volume, g.equivalentRadius, g.centroid.x(), g.centroid.y(), g.centroid.z(), g.inscribedRadius,
              double(g.coordination), double(g.voxels), g.voxelVolume, g.inscribedCentre.x(), g.inscribedCentre.y(), g.inscribedCentre.z(),
              g.axisLengths.x(), g.axisLengths.y(), g.axisLengths.z(), g.axes(0, 0), g.axes(1, 0), g.axes(2, 0), g.axes(0, 1),
              g.axes(1, 1), g.axes(2, 1), g.axes(0, 2), g.axes(1, 2), g.axes(2, 2), g.surfaceArea, g.sphericity, bl.x(),
              bl.y(), bl.z(), bh.x(), bh.y(), bh.z(), g.touchesBoundary ? 1.0 : 0.0});
  }
  return t;
}

void writeGrainCsv(const std::string& path, const std::vector<GrainRecord>& grains, const LabelVolume& labels) {
  writeCsv(path, grainTable(grains, labels));
}

}  // namespace grainlab::imaging
