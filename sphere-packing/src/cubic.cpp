// Cubic (one sphere per voxel) agglomerate with interior coarsening (seed Agglomerate_1).
#include "grainlab/packing/cubic.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "grainlab/core/error.h"

namespace grainlab::packing {
namespace {

void validate(const CubicOptions& o) {
  if (o.factor < 2 || o.factor > 64) throwValue({}, "factor", std::to_string(o.factor), "coarsening factor out of range", "2..64");
  if (o.levels < 0 || o.levels > 6) throwValue({}, "levels", std::to_string(o.levels), "coarsening levels out of range", "0..6");
  if (o.boundaryLayers < 0) throwValue({}, "boundary_layers", std::to_string(o.boundaryLayers), "negative layer count", ">= 0");
}

Agglomerate packCubicCropped(const Mask& m, const CubicOptions& o, const std::string& source) {
  const Vec3 hv = m.voxelSize3();
  if (std::abs(hv.x() - hv.y()) > 1e-9 * hv.x() || std::abs(hv.x() - hv.z()) > 1e-9 * hv.x()) {
    throwValue(source, "voxel_size", std::to_string(hv.x()) + "," + std::to_string(hv.y()) + "," + std::to_string(hv.z()),
               "cubic packing needs isotropic voxels (one sphere per voxel)", "equal voxel sizes");
  }
  const double h = hv.x();
  const int nx = m.nx(), ny = m.ny(), nz = m.nz();
  // interior = mask eroded boundaryLayers times (6-neighbourhood); outside the grid counts as outside
  std::vector<std::uint8_t> interior(m.values().begin(), m.values().end());
  for (std::size_t n = 0; n < interior.size(); ++n) interior[n] = interior[n] ? 1 : 0;
  for (int layer = 0; layer < o.boundaryLayers; ++layer) {
    std::vector<std::uint8_t> next(interior.size(), 0);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const std::size_t idx = m.index(i, j, k);
          if (!interior[idx]) continue;
          auto in = [&](int a, int b, int c) { return m.inside(a, b, c) && interior[m.index(a, b, c)]; };
          next[idx] = in(i - 1, j, k) && in(i + 1, j, k) && in(i, j - 1, k) && in(i, j + 1, k) && in(i, j, k - 1) &&
                      in(i, j, k + 1);
        }
    interior.swap(next);
  }
  // summed-volume table of the interior indicator: S(i,j,k) = sum over [0,i) x [0,j) x [0,k)
  const std::size_t sx = nx + 1, sy = ny + 1;
  std::vector<std::int64_t> S(sx * sy * (nz + 1), 0);
  auto sat = [&](int i, int j, int k) -> std::int64_t& { return S[i + sx * (j + sy * std::size_t(k))]; };
  for (int k = 1; k <= nz; ++k)
    for (int j = 1; j <= ny; ++j)
      for (int i = 1; i <= nx; ++i) {
        sat(i, j, k) = interior[m.index(i - 1, j - 1, k - 1)] + sat(i - 1, j, k) + sat(i, j - 1, k) + sat(i, j, k - 1) -
                       sat(i - 1, j - 1, k) - sat(i - 1, j, k - 1) - sat(i, j - 1, k - 1) + sat(i - 1, j - 1, k - 1);
      }
  auto boxSum = [&](int i0, int j0, int k0, int b) {
    const int i1 = i0 + b, j1 = j0 + b, k1 = k0 + b;
    return sat(i1, j1, k1) - sat(i0, j1, k1) - sat(i1, j0, k1) - sat(i1, j1, k0) + sat(i0, j0, k1) + sat(i0, j1, k0) +
           sat(i1, j0, k0) - sat(i0, j0, k0);
  };
  std::vector<std::uint8_t> used(m.size(), 0);
  Agglomerate agg;
  agg.kind = PackingKind::Cubic;
  for (int level = o.levels; level >= 1; --level) {
    int b = 1;
    for (int l = 0; l < level; ++l) b *= o.factor;
    if (b > nx || b > ny || b > nz) continue;
    const std::int64_t full = std::int64_t(b) * b * b;
    // blocks start at the first possibly interior voxel so that a grain of width b + 2 * layers
    // gets one; the same origin for every level makes the blocks nest
    const int s0 = std::min(o.boundaryLayers, std::max(0, std::min({nx, ny, nz}) - 1));
    for (int k0 = s0; k0 + b <= nz; k0 += b)
      for (int j0 = s0; j0 + b <= ny; j0 += b)
        for (int i0 = s0; i0 + b <= nx; i0 += b) {
          if (used[m.index(i0, j0, k0)]) continue;  // inside a coarser block (blocks nest)
          if (boxSum(i0, j0, k0, b) != full) continue;
          for (int k = k0; k < k0 + b; ++k)
            for (int j = j0; j < j0 + b; ++j)
              for (int i = i0; i < i0 + b; ++i) used[m.index(i, j, k)] = 1;
          agg.centers.push_back(m.position(i0 + 0.5 * (b - 1), j0 + 0.5 * (b - 1), k0 + 0.5 * (b - 1)));
          agg.radii.push_back(0.5 * b * h);
        }
  }
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t idx = m.index(i, j, k);
        if (m[idx] && !used[idx]) {
          agg.centers.push_back(m.position(i, j, k));
          agg.radii.push_back(0.5 * h);
        }
      }
  agg.bonds = findBonds(agg.centers, agg.radii, {o.bondGapTolerance, o.bondRadiusMultiplier});
  fixConnectivity(agg, o.fix, o.bondRadiusMultiplier);
  return agg;
}

}  // namespace

Agglomerate packCubic(const Mask& grain, const CubicOptions& o) {
  validate(o);
  if (grain.empty()) throwValue("mask", "mask", "0 voxels", "the mask is empty, nothing to pack", "a non-empty mask");
  // align the blocks to the grain's own box (pad 0) so coarsening does not depend on the volume's size
  Mask m = cropMask(grain, 0, "mask");
  Agglomerate agg = packCubicCropped(m, o, "mask");
  FidelityOptions f = o.fidelity;
  if (!o.computeFidelity) f.surfaceDistances = false;
  computeFidelity(agg, maskShape(m, "mask"), f);
  return agg;
}

Agglomerate packCubic(const LabelVolume& labels, std::int32_t id, const CubicOptions& o) {
  validate(o);
  Mask m = cropLabel(labels, id, 0, "labels");
  Agglomerate agg = packCubicCropped(m, o, "labels");
  agg.grainId = id;
  FidelityOptions f = o.fidelity;
  if (!o.computeFidelity) f.surfaceDistances = false;
  computeFidelity(agg, maskShape(m, "labels label " + std::to_string(id)), f);
  return agg;
}

}  // namespace grainlab::packing
