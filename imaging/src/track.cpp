/// @file track.cpp
/// @brief Grain matching, rigid motion estimation and fracture detection (see track.h).
#include "grainlab/imaging/track.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <map>

#include "grainlab/core/error.h"
#include "grainlab/imaging/filters.h"
#include "grainlab/imaging/grain_table.h"

namespace grainlab::imaging {

namespace {
constexpr double kPi = 3.14159265358979323846;

/// A float image with an index offset (a local box of a bigger volume, or the whole volume).
struct Image {
  Vec3i lo = Vec3i::Zero();
  const Volume<float>* v = nullptr;
  Volume<float> own;
  double at(const Vec3& p) const {  // trilinear, clamped at the border
    const Volume<float>& V = v ? *v : own;
    Vec3 q = p - lo.cast<double>();
    double x = std::clamp(q.x(), 0.0, V.nx() - 1.0), y = std::clamp(q.y(), 0.0, V.ny() - 1.0), z = std::clamp(q.z(), 0.0, V.nz() - 1.0);
    int i = std::min(static_cast<int>(x), std::max(0, V.nx() - 2)), j = std::min(static_cast<int>(y), std::max(0, V.ny() - 2)),
        k = std::min(static_cast<int>(z), std::max(0, V.nz() - 2));
    double fx = x - i, fy = y - j, fz = z - k;
    auto g = [&](int a, int b, int c) {
      return static_cast<double>(V(std::min(a, V.nx() - 1), std::min(b, V.ny() - 1), std::min(c, V.nz() - 1)));
    };
    double c00 = g(i, j, k) * (1 - fx) + g(i + 1, j, k) * fx, c10 = g(i, j + 1, k) * (1 - fx) + g(i + 1, j + 1, k) * fx;
    double c01 = g(i, j, k + 1) * (1 - fx) + g(i + 1, j, k + 1) * fx, c11 = g(i, j + 1, k + 1) * (1 - fx) + g(i + 1, j + 1, k + 1) * fx;
    return (c00 * (1 - fy) + c10 * fy) * (1 - fz) + (c01 * (1 - fy) + c11 * fy) * fz;
  }
  Vec3 grad(const Vec3& p) const {
    Vec3 g;
    for (int a = 0; a < 3; ++a) {
      Vec3 e = Vec3::Zero();
      e[a] = 0.5;
      g[a] = at(p + e) - at(p - e);
    }
    return g;
  }
};

/// Smoothed indicator of label `id` in its bounding box padded by `pad`.
Image indicatorImage(const LabelVolume& L, int id, const Vec3i& bmin, const Vec3i& bmax, int pad) {
  Image im;
  im.lo = (bmin - Vec3i::Constant(pad)).cwiseMax(Vec3i::Zero());
  Vec3i hi = (bmax + Vec3i::Constant(pad)).cwiseMin(L.dims() - Vec3i::Ones());
  Vec3i d = hi - im.lo + Vec3i::Ones();
  Volume<float> v(d.x(), d.y(), d.z(), 1.0, Vec3::Zero(), 0.f);
  for (int k = 0; k < d.z(); ++k)
    for (int j = 0; j < d.y(); ++j)
      for (int i = 0; i < d.x(); ++i) v(i, j, k) = L(im.lo.x() + i, im.lo.y() + j, im.lo.z() + k) == id ? 1.f : 0.f;
  im.own = gaussianFilter(v, 1.0);
  return im;
}

Mat3 expRot(const Vec3& w) {
  double a = w.norm();
  if (a < 1e-15) return Mat3::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Mat3 axesRotation(const GrainRecord& a, const GrainRecord& b) {
  const double s[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  Mat3 best = Mat3::Identity();
  double bestAng = 1e9;
  for (const auto& sg : s) {
    Mat3 S = Vec3(sg[0], sg[1], sg[2]).asDiagonal();
    Mat3 R = b.axes * S * a.axes.transpose();
    double ang = Eigen::AngleAxisd(R).angle();
    if (ang < bestAng) { bestAng = ang; best = R; }
  }
  return best;
}

bool axesReliable(const GrainRecord& g, double minGap) {
  Vec3 l = g.axisLengths.cwiseProduct(g.axisLengths);
  return l[0] > 0 && (l[0] - l[1]) / l[0] > minGap && (l[1] - l[2]) / l[1] > minGap;
}
}  // namespace

TrackResult trackGrains(const LabelVolume& L0, const LabelVolume& L1, const TrackOptions& o, const Volume<float>* grey0,
                        const Volume<float>* grey1) {
  if (std::abs(L0.voxelSize() - L1.voxelSize()) > 1e-9 * L0.voxelSize())
    throwValue({}, "voxel_size", std::to_string(L1.voxelSize()), "scans have different voxel sizes", std::to_string(L0.voxelSize()));
  if (grey0 && grey0->dims() != L0.dims()) throwValue({}, "grey0", "dims", "grey and label dims differ", "same dimensions");
  if (grey1 && grey1->dims() != L1.dims()) throwValue({}, "grey1", "dims", "grey and label dims differ", "same dimensions");
  const double h = L0.voxelSize();
  GrainTableOptions go;
  go.inscribed = false;
  auto g0 = measureGrains(L0, go), g1 = measureGrains(L1, go);
  TrackResult res;
  if (g0.empty()) return res;
  auto vox = [&](const LabelVolume& L, const Vec3& p) { return Vec3((p - L.origin()).cwiseQuotient(L.voxelSize3())); };
  std::vector<Vec3> c0(g0.size()), c1(g1.size());
  for (std::size_t a = 0; a < g0.size(); ++a) c0[a] = vox(L0, g0[a].centroid);
  for (std::size_t b = 0; b < g1.size(); ++b) c1[b] = vox(L1, g1[b].centroid);
  auto relVol = [&](std::size_t a, std::size_t b) { return std::abs(double(g1[b].voxels) - double(g0[a].voxels)) / double(g0[a].voxels); };
  auto shapeDiff = [&](std::size_t a, std::size_t b) {
    Vec3 s0 = g0[a].axisLengths / std::max(1e-30, g0[a].axisLengths.x()), s1 = g1[b].axisLengths / std::max(1e-30, g1[b].axisLengths.x());
    return (s0 - s1).norm();
  };
  // --- global displacement: median of nearest-neighbour displacements of similar volume -------
  Vec3 shift = Vec3::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> dx[3];
    for (std::size_t a = 0; a < g0.size(); ++a) {
      double best = 1e30;
      std::size_t bb = 0;
      for (std::size_t b = 0; b < g1.size(); ++b) {
        if (relVol(a, b) > o.volumeTolerance) continue;
        double d = (c1[b] - c0[a] - shift).norm();
        if (d < best) { best = d; bb = b; }
      }
      if (best < (pass == 0 ? 1e29 : o.searchRadius))
        for (int t = 0; t < 3; ++t) dx[t].push_back(c1[bb][t] - c0[a][t]);
    }
    if (dx[0].empty()) break;
    for (int t = 0; t < 3; ++t) {
      std::nth_element(dx[t].begin(), dx[t].begin() + dx[t].size() / 2, dx[t].end());
      shift[t] = dx[t][dx[t].size() / 2];
    }
  }
  res.globalTranslation = shift * h;
  // --- one-to-one matching, greedy by cost --------------------------------------------------
  struct Cand { double cost; std::size_t a, b; };
  std::vector<Cand> cand;
  for (std::size_t a = 0; a < g0.size(); ++a) {
    const double r = std::max(1.0, g0[a].equivalentRadius / h);
    for (std::size_t b = 0; b < g1.size(); ++b) {
      double dev = (c1[b] - c0[a] - shift).norm();
      if (dev > o.searchRadius) continue;
      double dv = relVol(a, b);
      if (dv > o.volumeTolerance) continue;
      cand.push_back({dev / r + dv + shapeDiff(a, b), a, b});
    }
  }
  std::sort(cand.begin(), cand.end(), [](const Cand& x, const Cand& y) { return x.cost < y.cost; });
  std::vector<int> m0(g0.size(), -1), m1(g1.size(), -1);
  std::vector<double> cost0(g0.size(), 0.0);
  for (const auto& c : cand)
    if (m0[c.a] < 0 && m1[c.b] < 0) { m0[c.a] = static_cast<int>(c.b); m1[c.b] = static_cast<int>(c.a); cost0[c.a] = c.cost; }
  res.tracks.resize(g0.size());
  // Pre-smoothing: makes the variance of trilinearly interpolated noise nearly independent of the
  // sub-voxel position (otherwise SSD is biased towards half-voxel shifts) and denoises.
  Volume<float> s0, s1;
  if (o.refine && grey0 && grey1) {
    s0 = gaussianFilter(*grey0, o.registrationSigma);
    s1 = gaussianFilter(*grey1, o.registrationSigma);
  }
  // --- motions --------------------------------------------------------------------------------
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t a = 0; a < g0.size(); ++a) {
    GrainTrack& t = res.tracks[a];
    t.id0 = g0[a].id;
    if (m0[a] < 0) continue;
    const std::size_t b = static_cast<std::size_t>(m0[a]);
    t.id1 = g1[b].id;
    t.cost = cost0[a];
    Vec3 tr = c1[b] - c0[a];
    t.rotationReliable = axesReliable(g0[a], o.anisotropyMin) && axesReliable(g1[b], o.anisotropyMin);
    Mat3 R = t.rotationReliable ? axesRotation(g0[a], g1[b]) : Mat3::Identity();
    if (o.refine) {
      Image I0, I1;
      if (grey0 && grey1) { I0.v = &s0; I1.v = &s1; }
      else {
        I0 = indicatorImage(L0, g0[a].id, g0[a].bboxMin, g0[a].bboxMax, 4);
        I1 = indicatorImage(L1, g1[b].id, g1[b].bboxMin, g1[b].bboxMax, 4);
      }
      // samples: grain voxels and pore voxels within 2 voxels (Chebyshev) of the grain
      std::vector<Vec3> xs;
      std::vector<double> v0;
      const Vec3i lo = (g0[a].bboxMin - Vec3i::Constant(2)).cwiseMax(Vec3i::Zero());
      const Vec3i hi = (g0[a].bboxMax + Vec3i::Constant(2)).cwiseMin(L0.dims() - Vec3i::Ones());
      for (int k = lo.z(); k <= hi.z(); ++k)
        for (int j = lo.y(); j <= hi.y(); ++j)
          for (int i = lo.x(); i <= hi.x(); ++i) {
            std::int32_t l = L0(i, j, k);
            if (l != g0[a].id) {
              if (l != 0) continue;
              bool near = false;
              for (int c = std::max(lo.z(), k - 2); c <= std::min(hi.z(), k + 2) && !near; ++c)
                for (int bb = std::max(lo.y(), j - 2); bb <= std::min(hi.y(), j + 2) && !near; ++bb)
                  for (int aa = std::max(lo.x(), i - 2); aa <= std::min(hi.x(), i + 2); ++aa)
                    if (L0(aa, bb, c) == g0[a].id) { near = true; break; }
              if (!near) continue;
            }
            xs.emplace_back(i, j, k);
            v0.push_back(I0.at(Vec3(i, j, k)));
          }
      const Vec3 cen = c0[a];
      double lastRms = 0;
      for (int it = 0; it < o.registrationIterations; ++it) {
        Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
        Eigen::Matrix<double, 6, 1> gv = Eigen::Matrix<double, 6, 1>::Zero();
        double ss = 0;
        std::vector<double> res(xs.size());
        for (std::size_t s = 0; s < xs.size(); ++s) res[s] = I1.at(R * (xs[s] - cen) + cen + tr) - v0[s];
        // Tukey biweight on the residuals: neighbours moving differently near contacts are outliers
        std::vector<double> ab(res.size());
        for (std::size_t s = 0; s < res.size(); ++s) ab[s] = std::abs(res[s]);
        std::nth_element(ab.begin(), ab.begin() + ab.size() / 2, ab.end());
        const double cT = o.robust ? std::max(1e-6, 4.685 * 1.4826 * ab[ab.size() / 2]) : 1e300;
        for (std::size_t s = 0; s < xs.size(); ++s) {
          Vec3 v = R * (xs[s] - cen);
          Vec3 y = v + cen + tr;
          double r = res[s];
          double u = r / cT;
          if (std::abs(u) >= 1) continue;
          double w = (1 - u * u) * (1 - u * u);
          Vec3 gr = I1.grad(y);
          Eigen::Matrix<double, 6, 1> J;
          J.head<3>() = v.cross(gr);  // d/d(omega) of gr . (omega x v) = (v x gr) . omega
          J.tail<3>() = gr;
          H += w * J * J.transpose();
          gv += w * J * r;
          ss += r * r;
        }
        lastRms = std::sqrt(ss / std::max<std::size_t>(1, xs.size()));
        H.diagonal() *= 1.0 + 1e-6;
        Eigen::Matrix<double, 6, 1> step = H.ldlt().solve(-gv);
        if (!step.allFinite()) break;
        if (step.tail<3>().norm() > 2.0) step *= 2.0 / step.tail<3>().norm();
        R = expRot(step.head<3>()) * R;
        tr += step.tail<3>();
        if (step.head<3>().norm() < 1e-5 && step.tail<3>().norm() < 1e-4) break;
      }
      t.residual = lastRms;
    }
    t.translation = tr * h;
    t.rotation = Quat(R).normalized();
    t.rotationDeg = Eigen::AngleAxisd(t.rotation).angle() * 180.0 / kPi;
  }
  // --- fracture: unmatched scan-0 grains covering >= 2 unmatched scan-1 labels ----------------
  std::map<int, std::size_t> idx1;
  for (std::size_t b = 0; b < g1.size(); ++b) idx1[g1[b].id] = b;
  std::vector<bool> fragmentUsed(g1.size(), false);
  for (std::size_t a = 0; a < g0.size(); ++a) {
    if (m0[a] >= 0) continue;
    Vec3 local = shift;
    std::vector<std::size_t> frags;
    for (int pass = 0; pass < 2; ++pass) {
      const Vec3i sh(static_cast<int>(std::lround(local.x())), static_cast<int>(std::lround(local.y())), static_cast<int>(std::lround(local.z())));
      std::map<int, std::int64_t> ov;
      for (int k = g0[a].bboxMin.z(); k <= g0[a].bboxMax.z(); ++k)
        for (int j = g0[a].bboxMin.y(); j <= g0[a].bboxMax.y(); ++j)
          for (int i = g0[a].bboxMin.x(); i <= g0[a].bboxMax.x(); ++i) {
            if (L0(i, j, k) != g0[a].id) continue;
            int p = i + sh.x(), q = j + sh.y(), r = k + sh.z();
            if (!L1.inside(p, q, r)) continue;
            std::int32_t l = L1(p, q, r);
            if (l > 0) ov[l]++;
          }
      frags.clear();
      const double need = pass == 0 ? 0.5 * o.fragmentMinOverlap : o.fragmentMinOverlap;
      for (auto [l, n] : ov) {
        std::size_t b = idx1.at(l);
        if (m1[b] >= 0 || fragmentUsed[b]) continue;
        if (static_cast<double>(n) >= need * g1[b].voxels) frags.push_back(b);
      }
      if (frags.empty()) break;
      Vec3 sum = Vec3::Zero();
      double vs = 0;
      for (auto b : frags) { sum += c1[b] * double(g1[b].voxels); vs += double(g1[b].voxels); }
      local = sum / vs - c0[a];
    }
    if (frags.size() >= 2) {
      GrainTrack& t = res.tracks[a];
      t.fractured = true;
      t.translation = local * h;
      for (auto b : frags) {
        fragmentUsed[b] = true;
        t.fragments.push_back(g1[b].id);
        t.fragmentVolumes.push_back(g1[b].volume);
      }
    } else {
      res.lost.push_back(g0[a].id);
    }
  }
  for (std::size_t b = 0; b < g1.size(); ++b)
    if (m1[b] < 0 && !fragmentUsed[b]) res.appeared.push_back(g1[b].id);
  return res;
}

Table trackTable(const TrackResult& r) {
  Table t({"id0", "id1", "dx", "dy", "dz", "rotation_deg", "qw", "qx", "qy", "qz", "rotation_reliable", "cost", "residual",
           "fractured", "fragment_count", "fragment_volume_sum"});
  for (const auto& g : r.tracks) {
    double fv = 0;
    for (double v : g.fragmentVolumes) fv += v;
    t.addRow({double(g.id0), double(g.id1), g.translation.x(), g.translation.y(), g.translation.z(), g.rotationDeg,
              g.rotation.w(), g.rotation.x(), g.rotation.y(), g.rotation.z(), g.rotationReliable ? 1.0 : 0.0, g.cost,
              g.residual, g.fractured ? 1.0 : 0.0, double(g.fragments.size()), fv});
  }
  return t;
}

}  // namespace grainlab::imaging
