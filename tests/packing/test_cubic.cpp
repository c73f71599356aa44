// Tests of the cubic (voxel) agglomerate with interior coarsening.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "grainlab/core/error.h"
#include "grainlab/packing/bonds.h"
#include "grainlab/packing/cubic.h"

using namespace grainlab;
using namespace grainlab::packing;

namespace {
Mask ballMask(int n, double R, double h) {
  Mask m(n, n, n, h, Vec3(1e-4, 0, -2e-4), 0);
  const double c = 0.5 * (n - 1);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) m(i, j, k) = (Vec3(i, j, k) - Vec3::Constant(c)).norm() <= R ? 1 : 0;
  return m;
}
std::size_t countSet(const Mask& m) {
  std::size_t n = 0;
  for (auto v : m.values()) n += v != 0;
  return n;
}
int components(const Agglomerate& a) {
  std::vector<int> comp;
  return bondComponents(a.size(), a.bonds, comp);
}
}  // namespace

TEST(PackingCubic, OneSpherePerVoxelIsExactVoxelVolume) {
  const double h = 2e-6;
  Mask m = ballMask(30, 12.3, h);
  CubicOptions o;
  o.levels = 0;
  Agglomerate a = packCubic(m, o);
  const std::size_t nv = countSet(m);
  EXPECT_EQ(a.size(), nv);
  EXPECT_DOUBLE_EQ(a.fidelity.grainVolume, nv * h * h * h);
  EXPECT_NEAR(a.fidelity.volumeError, 0.0, 1e-12);
  for (double r : a.radii) EXPECT_DOUBLE_EQ(r, 0.5 * h);
  // sphere fraction pi/6 -> density factor 6/pi (seed: 2650 -> 5061 kg/m^3)
  EXPECT_NEAR(a.fidelity.densityFactor, 6.0 / std::numbers::pi, 1e-9);
  EXPECT_NEAR(2650.0 * a.fidelity.densityFactor, 5061.0, 1.0);
  // bonds = face-adjacent voxel pairs, each with distance h
  std::size_t faces = 0;
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i)
        if (m(i, j, k)) {
          faces += (m.inside(i + 1, j, k) && m(i + 1, j, k)) + (m.inside(i, j + 1, k) && m(i, j + 1, k)) +
                   (m.inside(i, j, k + 1) && m(i, j, k + 1));
        }
  EXPECT_EQ(a.bonds.size(), faces);
  EXPECT_EQ(components(a), 1);
  EXPECT_NEAR(a.fidelity.meanCoordination, 2.0 * faces / nv, 1e-12);
}

TEST(PackingCubic, CoarseningKeepsVolumeAndBoundary) {
  const double h = 2e-6;
  Mask m = ballMask(32, 14.2, h);
  const std::size_t nv = countSet(m);
  for (int levels : {1, 2}) {
    CubicOptions o;
    o.levels = levels;
    Agglomerate a = packCubic(m, o);
    SCOPED_TRACE(levels);
    EXPECT_LT(a.size(), nv / 2);
    EXPECT_LT(std::abs(a.fidelity.volumeError), 0.02);
    EXPECT_NEAR(a.fidelity.latticeVolume, nv * h * h * h, 1e-9 * nv * h * h * h);  // blocks tile the voxels
    EXPECT_EQ(components(a), 1);
    EXPECT_EQ(a.fidelity.componentsBefore, 1);
    int big = 0, bigger = 0;
    for (double r : a.radii) {
      big += std::abs(r - 1.5 * h) < 1e-12;
      bigger += std::abs(r - 4.5 * h) < 1e-12;
    }
    EXPECT_GT(big, 0);
    if (levels == 2) {
      EXPECT_GT(bigger, 0);
    }
    // boundary voxels keep small spheres: every sphere touching the outside is of voxel size
    for (std::size_t s = 0; s < a.size(); ++s) {
      if (a.radii[s] > h) {
        Vec3 g = (a.centers[s] - m.origin()) / h;
        const int half = static_cast<int>(std::lround(a.radii[s] / h - 0.5));  // block half-size
        const int st[7][3] = {{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        for (int dk = -half; dk <= half; ++dk)
          for (int dj = -half; dj <= half; ++dj)
            for (int di = -half; di <= half; ++di)
              for (auto& t : st) {
                int i = int(std::lround(g.x())) + di + t[0], j = int(std::lround(g.y())) + dj + t[1],
                    k = int(std::lround(g.z())) + dk + t[2];
                ASSERT_TRUE(m.inside(i, j, k) && m(i, j, k)) << "coarse sphere on a boundary voxel";
              }
      }
    }
    // coarse spheres touch the small spheres at their face centres: bonds at distance 2h
    bool bigSmall = false;
    for (const Bond& b : a.bonds) {
      if (std::abs(a.radii[b.i] - a.radii[b.j]) > 0.5 * h) {
        bigSmall = true;
        EXPECT_NEAR((a.centers[b.i] - a.centers[b.j]).norm(), a.radii[b.i] + a.radii[b.j], 1e-12);
      }
    }
    EXPECT_TRUE(bigSmall);
    EXPECT_GT(a.fidelity.hausdorffDistance, 0.0);
    EXPECT_LT(a.fidelity.hausdorffDistance, 1.5 * h);
  }
}

TEST(PackingCubic, DiagonalOnlyVoxelsAreReconnected) {
  Mask m(4, 4, 4, 1e-5, Vec3::Zero(), 0);
  m(0, 0, 0) = 1;
  m(1, 1, 0) = 1;  // edge contact only: spheres do not touch
  m(2, 1, 0) = 1;
  CubicOptions o;
  Agglomerate a = packCubic(m, o);
  EXPECT_EQ(a.fidelity.componentsBefore, 2);
  EXPECT_EQ(a.fidelity.bondsAdded, 1);
  EXPECT_EQ(components(a), 1);
  o.fix = ConnectivityFix::DropSmall;
  Agglomerate b = packCubic(m, o);
  EXPECT_EQ(b.size(), 2u);
  EXPECT_EQ(b.fidelity.spheresDropped, 1);
  o.fix = ConnectivityFix::None;
  Agglomerate c = packCubic(m, o);
  EXPECT_EQ(components(c), 2);
}

TEST(PackingCubic, DegenerateInputs) {
  Mask empty(3, 3, 3, 1e-5, Vec3::Zero(), 0);
  EXPECT_THROW(packCubic(empty), Error);
  Mask one(3, 3, 3, 1e-5, Vec3::Zero(), 0);
  one(2, 0, 1) = 1;
  Agglomerate a = packCubic(one);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(a.bonds.empty());
  EXPECT_NEAR((a.centers[0] - one.position(2, 0, 1)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(a.fidelity.volumeError, 0.0, 1e-12);
  Mask aniso(3, 3, 3, 1e-5, Vec3::Zero(), 1);
  aniso.setVoxelSize(Vec3(1e-5, 1e-5, 2e-5));
  EXPECT_THROW(packCubic(aniso), Error);
  CubicOptions bad;
  bad.factor = 1;
  EXPECT_THROW(packCubic(one, bad), Error);
  LabelVolume l(5, 5, 5, 1e-5, Vec3::Zero(), 0);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i) l(i, j, k) = 4;
  CubicOptions o;
  o.boundaryLayers = 1;
  Agglomerate b = packCubic(l, 4, o);
  EXPECT_EQ(b.grainId, 4);
  // 5^3 block: interior is 3^3 -> one coarse sphere at the centre + 98 boundary voxels
  EXPECT_EQ(b.size(), 1u + 98u);
  EXPECT_THROW(packCubic(l, 9, o), Error);
}
