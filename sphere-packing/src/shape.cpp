// Shapes given by signed distance functions: analytic primitives and voxel masks (exact EDT).
#include "grainlab/packing/shape.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "grainlab/core/error.h"

namespace grainlab::packing {
namespace {

/// Principal axes (columns, descending eigenvalue) of a covariance matrix; right-handed.
Mat3 axesFromCovariance(const Mat3& cov, Vec3* semi = nullptr) {
  Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
  Mat3 v = es.eigenvectors();  // ascending eigenvalues
  if (semi) {
    const Vec3 ev = es.eigenvalues().cwiseMax(0.0);
    *semi = Vec3(std::sqrt(5.0 * ev[2]), std::sqrt(5.0 * ev[1]), std::sqrt(5.0 * ev[0]));
  }
  Mat3 axes;
  axes.col(0) = v.col(2);
  axes.col(1) = v.col(1);
  axes.col(2) = axes.col(0).cross(axes.col(1));
  return axes;
}

/// 1-D squared distance transform of f (length n) with sample spacing s, into d. Work buffers v, z.
void edt1d(const double* f, double* d, int n, double s, std::vector<int>& v, std::vector<double>& z) {
  v.resize(n);
  z.resize(n + 1);
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  const double s2 = s * s;
  for (int q = 1; q < n; ++q) {
    auto intersect = [&](int p) {
      return ((f[q] + s2 * double(q) * q) - (f[p] + s2 * double(p) * p)) / (2.0 * s2 * (q - p));
    };
    double sq = intersect(v[k]);
    while (sq <= z[k]) {  // z[0] = -inf stops the loop at k = 0
      --k;
      sq = intersect(v[k]);
    }
    ++k;
    v[k] = q;
    z[k] = sq;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = s * (q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

/// Trilinear interpolation of a voxel-centre field; outside the grid the value at the clamped point
/// plus the distance to the grid (a valid over-estimate of the distance for points outside the shape).
class GridSdf {
 public:
  explicit GridSdf(Volume<float> phi) : mPhi(std::move(phi)) {
    mInv = mPhi.voxelSize3().cwiseInverse();
  }
  double operator()(const Vec3& p) const {
    Vec3 g = (p - mPhi.origin()).cwiseProduct(mInv);  // continuous voxel index
    const Vec3 hi(mPhi.nx() - 1, mPhi.ny() - 1, mPhi.nz() - 1);
    Vec3 gc = g.cwiseMax(Vec3::Zero()).cwiseMin(hi);
    double extra = 0;
    if (gc != g) extra = (g - gc).cwiseProduct(mPhi.voxelSize3()).norm();
    int i = std::min(static_cast<int>(gc.x()), std::max(mPhi.nx() - 2, 0));
    int j = std::min(static_cast<int>(gc.y()), std::max(mPhi.ny() - 2, 0));
    int k = std::min(static_cast<int>(gc.z()), std::max(mPhi.nz() - 2, 0));
    const double fx = gc.x() - i, fy = gc.y() - j, fz = gc.z() - k;
    const int i1 = std::min(i + 1, mPhi.nx() - 1), j1 = std::min(j + 1, mPhi.ny() - 1),
              k1 = std::min(k + 1, mPhi.nz() - 1);
    auto at = [&](int a, int b, int c) { return static_cast<double>(mPhi(a, b, c)); };
    const double c00 = at(i, j, k) * (1 - fx) + at(i1, j, k) * fx;
    const double c10 = at(i, j1, k) * (1 - fx) + at(i1, j1, k) * fx;
    const double c01 = at(i, j, k1) * (1 - fx) + at(i1, j, k1) * fx;
    const double c11 = at(i, j1, k1) * (1 - fx) + at(i1, j1, k1) * fx;
    const double c0 = c00 * (1 - fy) + c10 * fy;
    const double c1 = c01 * (1 - fy) + c11 * fy;
    return c0 * (1 - fz) + c1 * fz + extra;
  }

 private:
  Volume<float> mPhi;
  Vec3 mInv;
};

}  // namespace

Volume<float> squaredDistanceTransform(const Mask& mask, std::uint8_t target) {
  const int nx = mask.nx(), ny = mask.ny(), nz = mask.nz();
  Volume<float> out = mask.like<float>(0.0f);
  if (mask.empty()) return out;
  const double big = 1e30;
  const Vec3 h = mask.voxelSize3();
  const bool want = target != 0;
  float* w = out.data();
  // pass 1 along x: exact 1-D distance to the nearest target voxel in the row (two sweeps)
  tbb::parallel_for(tbb::blocked_range<int>(0, ny * nz), [&](const tbb::blocked_range<int>& range) {
    for (int line = range.begin(); line < range.end(); ++line) {
      const std::size_t base = static_cast<std::size_t>(line) * nx;
      const std::uint8_t* m = mask.data() + base;
      float* o = w + base;
      int last = -1;
      for (int i = 0; i < nx; ++i) {
        if ((m[i] != 0) == want) last = i;
        o[i] = last < 0 ? float(big) : float(double(i - last) * double(i - last) * h.x() * h.x());
      }
      last = -1;
      for (int i = nx - 1; i >= 0; --i) {
        if ((m[i] != 0) == want) last = i;
        if (last >= 0) o[i] = std::min(o[i], float(double(last - i) * double(last - i) * h.x() * h.x()));
      }
    }
  });
  // passes 2 and 3 along y and z: lower envelope of parabolas; lanes of 16 consecutive x values are
  // gathered together so each cache line read serves 16 lines
  constexpr int kLanes = 16;
  auto pass = [&](int n, std::size_t stride, double spacing, int outer, auto baseOf) {
    const int blocksX = (nx + kLanes - 1) / kLanes;
    tbb::parallel_for(tbb::blocked_range<int>(0, outer * blocksX), [&](const tbb::blocked_range<int>& range) {
      std::vector<double> f(std::size_t(n) * kLanes), d(n), line(n);
      std::vector<int> v;
      std::vector<double> z;
      for (int job = range.begin(); job < range.end(); ++job) {
        const int o = job / blocksX, i0 = (job % blocksX) * kLanes;
        const int lanes = std::min(kLanes, nx - i0);
        const std::size_t base = baseOf(o) + i0;
        for (int q = 0; q < n; ++q) {
          const float* src = w + base + q * stride;
          for (int l = 0; l < lanes; ++l) f[std::size_t(q) * kLanes + l] = src[l];
        }
        for (int l = 0; l < lanes; ++l) {
          for (int q = 0; q < n; ++q) line[q] = f[std::size_t(q) * kLanes + l];
          edt1d(line.data(), d.data(), n, spacing, v, z);
          for (int q = 0; q < n; ++q) f[std::size_t(q) * kLanes + l] = std::min(d[q], big);
        }
        for (int q = 0; q < n; ++q) {
          float* dst = w + base + q * stride;
          for (int l = 0; l < lanes; ++l) dst[l] = static_cast<float>(f[std::size_t(q) * kLanes + l]);
        }
      }
    });
  };
  const std::size_t sxy = std::size_t(nx) * ny;
  pass(ny, std::size_t(nx), h.y(), nz, [&](int k) { return std::size_t(k) * sxy; });
  pass(nz, sxy, h.z(), ny, [&](int j) { return std::size_t(j) * nx; });
  return out;
}

Volume<float> signedDistanceField(const Mask& mask) {
  Volume<float> toOutside = squaredDistanceTransform(mask, 0);  // meaningful for inside voxels
  Volume<float> toInside = squaredDistanceTransform(mask, 1);   // meaningful for outside voxels
  const double half = 0.5 * mask.voxelSize3().minCoeff();
  for (std::size_t n = 0; n < mask.size(); ++n) {
    if (mask[n]) {
      toOutside[n] = static_cast<float>(-(std::sqrt(double(toOutside[n])) - half));
    } else {
      toOutside[n] = static_cast<float>(std::sqrt(double(toInside[n])) - half);
    }
  }
  return toOutside;
}

Mask cropMask(const Mask& mask, int pad, const std::string& source) {
  int lo[3] = {mask.nx(), mask.ny(), mask.nz()}, hi[3] = {-1, -1, -1};
  for (int k = 0; k < mask.nz(); ++k)
    for (int j = 0; j < mask.ny(); ++j)
      for (int i = 0; i < mask.nx(); ++i)
        if (mask(i, j, k)) {
          lo[0] = std::min(lo[0], i); hi[0] = std::max(hi[0], i);
          lo[1] = std::min(lo[1], j); hi[1] = std::max(hi[1], j);
          lo[2] = std::min(lo[2], k); hi[2] = std::max(hi[2], k);
        }
  if (hi[0] < 0) {
    throwValue(source, "mask", "empty", "the mask has no set voxel, nothing to pack", "at least one voxel != 0");
  }
  Mask out(hi[0] - lo[0] + 1 + 2 * pad, hi[1] - lo[1] + 1 + 2 * pad, hi[2] - lo[2] + 1 + 2 * pad, 1.0,
           mask.position(lo[0] - pad, lo[1] - pad, lo[2] - pad), 0);
  out.setVoxelSize(mask.voxelSize3());
  out.setOrigin(mask.origin() + Vec3(lo[0] - pad, lo[1] - pad, lo[2] - pad).cwiseProduct(mask.voxelSize3()));
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i)
        if (mask(i, j, k)) out(i - lo[0] + pad, j - lo[1] + pad, k - lo[2] + pad) = 1;
  return out;
}

Mask cropLabel(const LabelVolume& labels, std::int32_t id, int pad, const std::string& source) {
  int lo[3] = {labels.nx(), labels.ny(), labels.nz()}, hi[3] = {-1, -1, -1};
  for (int k = 0; k < labels.nz(); ++k)
    for (int j = 0; j < labels.ny(); ++j)
      for (int i = 0; i < labels.nx(); ++i)
        if (labels(i, j, k) == id) {
          lo[0] = std::min(lo[0], i); hi[0] = std::max(hi[0], i);
          lo[1] = std::min(lo[1], j); hi[1] = std::max(hi[1], j);
          lo[2] = std::min(lo[2], k); hi[2] = std::max(hi[2], k);
        }
  if (hi[0] < 0) {
    throwValue(source, "grain", std::to_string(id), "no voxel carries this label", "a label present in the volume");
  }
  Mask out(hi[0] - lo[0] + 1 + 2 * pad, hi[1] - lo[1] + 1 + 2 * pad, hi[2] - lo[2] + 1 + 2 * pad, 1.0,
           Vec3::Zero(), 0);
  out.setVoxelSize(labels.voxelSize3());
  out.setOrigin(labels.origin() + Vec3(lo[0] - pad, lo[1] - pad, lo[2] - pad).cwiseProduct(labels.voxelSize3()));
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i)
        if (labels(i, j, k) == id) out(i - lo[0] + pad, j - lo[1] + pad, k - lo[2] + pad) = 1;
  return out;
}

Shape maskShape(const Mask& maskIn, const std::string& source) {
  if (maskIn.empty()) throwValue(source, "mask", "0 voxels", "the mask is empty, nothing to pack", "a non-empty mask");
  Mask mask = cropMask(maskIn, 2, source);
  Shape s;
  s.name = source;
  const Vec3 h = mask.voxelSize3();
  const double vv = h.x() * h.y() * h.z();
  std::size_t count = 0;
  Vec3 sum = Vec3::Zero();
  for (int k = 0; k < mask.nz(); ++k)
    for (int j = 0; j < mask.ny(); ++j)
      for (int i = 0; i < mask.nx(); ++i)
        if (mask(i, j, k)) {
          ++count;
          sum += Vec3(i, j, k);
        }
  const Vec3 meanIdx = sum / double(count);
  Mat3 cov = Mat3::Zero();
  for (int k = 0; k < mask.nz(); ++k)
    for (int j = 0; j < mask.ny(); ++j)
      for (int i = 0; i < mask.nx(); ++i)
        if (mask(i, j, k)) {
          Vec3 d = (Vec3(i, j, k) - meanIdx).cwiseProduct(h);
          cov += d * d.transpose();
        }
  s.volume = double(count) * vv;
  s.centroid = mask.origin() + meanIdx.cwiseProduct(h);
  // a voxel's own second moment h^2/12 per axis makes a single voxel a ball-like shape of width h
  Mat3 self = Mat3::Zero();
  for (int a = 0; a < 3; ++a) self(a, a) = h[a] * h[a] / 12.0;
  s.principalAxes = axesFromCovariance(cov / double(count) + self, &s.principalSemiAxes);
  s.bounds = mask.bounds();
  s.minFeature = h.minCoeff();
  auto grid = std::make_shared<GridSdf>(signedDistanceField(mask));
  s.sdf = [grid](const Vec3& p) { return (*grid)(p); };
  return s;
}

Shape labelShape(const LabelVolume& labels, std::int32_t id, const std::string& source) {
  Mask m = cropLabel(labels, id, 2, source);
  return maskShape(m, source + " label " + std::to_string(id));
}

Shape sphereShape(double radius, const Vec3& center) {
  if (!(radius > 0) || !std::isfinite(radius)) throwValue({}, "radius", std::to_string(radius), "sphere radius must be positive", "> 0");
  Shape s;
  s.name = "sphere";
  s.sdf = [radius, center](const Vec3& p) { return (p - center).norm() - radius; };
  s.bounds = Aabb(center - Vec3::Constant(radius), center + Vec3::Constant(radius));
  s.volume = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  s.centroid = center;
  s.principalSemiAxes = Vec3::Constant(radius);
  return s;
}

Shape ellipsoidShape(const Vec3& semi, const Vec3& center, const Mat3& rotation) {
  if (!(semi.minCoeff() > 0) || !semi.allFinite()) {
    throwValue({}, "semi_axes", std::to_string(semi.minCoeff()), "ellipsoid semi-axes must be positive", "> 0");
  }
  Shape s;
  s.name = "ellipsoid";
  const Mat3 rt = rotation.transpose();
  // first-order distance (Quilez): k0 (k0 - 1) / k1 with k0 = |p/r|, k1 = |p/r^2|; exact sign and zero set
  s.sdf = [semi, center, rt](const Vec3& pw) {
    const Vec3 p = rt * (pw - center);
    const double k0 = p.cwiseQuotient(semi).norm();
    const double k1 = p.cwiseQuotient(semi.cwiseProduct(semi)).norm();
    if (k1 < 1e-300) return -semi.minCoeff();
    return k0 * (k0 - 1.0) / k1;
  };
  // bounds of the rotated ellipsoid: half extent along world axis i = |R_i . diag(semi)|
  Vec3 ext;
  for (int i = 0; i < 3; ++i) ext[i] = rotation.row(i).cwiseProduct(semi.transpose()).norm();
  s.bounds = Aabb(center - ext, center + ext);
  s.volume = 4.0 / 3.0 * std::numbers::pi * semi.prod();
  s.centroid = center;
  // principal axes sorted by semi-axis length
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return semi[a] > semi[b]; });
  s.principalAxes.col(0) = rotation.col(order[0]);
  s.principalAxes.col(1) = rotation.col(order[1]);
  s.principalAxes.col(2) = s.principalAxes.col(0).cross(s.principalAxes.col(1));
  s.principalSemiAxes = Vec3(semi[order[0]], semi[order[1]], semi[order[2]]);
  return s;
}

Shape boxShape(const Vec3& half, const Vec3& center, const Mat3& rotation) {
  if (!(half.minCoeff() > 0) || !half.allFinite()) {
    throwValue({}, "half_extents", std::to_string(half.minCoeff()), "box half extents must be positive", "> 0");
  }
  Shape s;
  s.name = "box";
  const Mat3 rt = rotation.transpose();
  s.sdf = [half, center, rt](const Vec3& pw) {
    const Vec3 q = (rt * (pw - center)).cwiseAbs() - half;
    return q.cwiseMax(Vec3::Zero()).norm() + std::min(q.maxCoeff(), 0.0);
  };
  Vec3 ext = rotation.cwiseAbs() * half;
  s.bounds = Aabb(center - ext, center + ext);
  s.volume = 8.0 * half.prod();
  s.centroid = center;
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return half[a] > half[b]; });
  s.principalAxes.col(0) = rotation.col(order[0]);
  s.principalAxes.col(1) = rotation.col(order[1]);
  s.principalAxes.col(2) = s.principalAxes.col(0).cross(s.principalAxes.col(1));
  // equal second moments: a box of half extent a has variance a^2/3 -> semi-axis sqrt(5/3) a
  s.principalSemiAxes = std::sqrt(5.0 / 3.0) * Vec3(half[order[0]], half[order[1]], half[order[2]]);
  return s;
}

Shape functionShape(std::function<double(const Vec3&)> sdf, const Aabb& bounds, double volume, int n,
                    std::string name) {
  if (!sdf) throwValue({}, "sdf", "null", "no signed distance function given");
  if (bounds.empty()) throwValue({}, "bounds", "empty", "shape bounds are empty", "min <= max");
  n = std::clamp(n, 8, 512);
  Shape s;
  s.name = std::move(name);
  s.sdf = sdf;
  s.bounds = bounds;
  const Vec3 step = bounds.extent() / double(n);
  std::size_t count = 0;
  Vec3 sum = Vec3::Zero();
  std::vector<Vec3> pts;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        Vec3 p = bounds.min + Vec3(i + 0.5, j + 0.5, k + 0.5).cwiseProduct(step);
        if (sdf(p) < 0) {
          ++count;
          sum += p;
          pts.push_back(p);
        }
      }
  if (count == 0) throwValue({}, "sdf", s.name, "the shape has no inside point on the sampling grid", "a shape with volume");
  s.centroid = sum / double(count);
  Mat3 cov = Mat3::Zero();
  for (const Vec3& p : pts) cov += (p - s.centroid) * (p - s.centroid).transpose();
  s.principalAxes = axesFromCovariance(cov / double(count), &s.principalSemiAxes);
  s.volume = volume > 0 ? volume : double(count) * step.prod();
  return s;
}

}  // namespace grainlab::packing
