// Tests of shapes (EDT / SDF), bonds and hcp agglomerates on analytic and voxel grains.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "grainlab/core/error.h"
#include "grainlab/packing/bonds.h"
#include "grainlab/packing/hcp.h"
#include "grainlab/packing/shape.h"

using namespace grainlab;
using namespace grainlab::packing;

namespace {

/// Voxelised irregular grain: a sphere of radius R (voxels) with a low-order harmonic perturbation.
Mask potatoMask(int n, double R, double voxel) {
  Mask m(n, n, n, voxel, Vec3(0.1, -0.2, 0.3), 0);
  const double c = 0.5 * (n - 1);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        Vec3 p(i - c, j - c, k - c);
        const double rr = p.norm();
        if (rr < 1e-9) {
          m(i, j, k) = 1;
          continue;
        }
        const double ct = p.z() / rr, phi = std::atan2(p.y(), p.x());
        const double rs = R * (1.0 + 0.18 * ct * ct * std::cos(2 * phi) + 0.12 * ct - 0.1 * std::sin(3 * phi) * (1 - ct * ct));
        m(i, j, k) = rr <= rs ? 1 : 0;
      }
  return m;
}

void expectConnected(const Agglomerate& a) {
  std::vector<int> comp;
  EXPECT_EQ(bondComponents(a.size(), a.bonds, comp), 1);
}

}  // namespace

TEST(PackingShape, DistanceTransformMatchesBruteForce) {
  std::mt19937 rng(7);
  Mask m(9, 7, 6, 1.0, Vec3::Zero(), 0);
  m.setVoxelSize(Vec3(1.0, 1.5, 0.7));
  std::bernoulli_distribution b(0.15);
  for (auto& v : m.values()) v = b(rng) ? 1 : 0;
  m(0, 0, 0) = 1;
  Volume<float> d2 = squaredDistanceTransform(m, 1);
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        double best = 1e300;
        for (int c = 0; c < m.nz(); ++c)
          for (int bb = 0; bb < m.ny(); ++bb)
            for (int a = 0; a < m.nx(); ++a)
              if (m(a, bb, c)) best = std::min(best, (m.position(a, bb, c) - m.position(i, j, k)).squaredNorm());
        ASSERT_NEAR(d2(i, j, k), best, 1e-4 * (1 + best)) << i << "," << j << "," << k;
      }
}

TEST(PackingShape, MaskSdfOfVoxelisedSphere) {
  const int n = 41;
  const double h = 1e-5, R = 15.0;
  Mask m(n, n, n, h, Vec3::Zero(), 0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) m(i, j, k) = (Vec3(i, j, k) - Vec3::Constant(20)).norm() <= R ? 1 : 0;
  Shape s = maskShape(m);
  const Vec3 c = m.position(20, 20, 20);
  EXPECT_NEAR((s.centroid - c).norm(), 0.0, 1e-3 * h);
  EXPECT_LT(s.sdf(c), -(R - 1) * h);
  EXPECT_GT(s.sdf(c + Vec3(R + 2, 0, 0) * h), 1.0 * h);
  // on the true surface the field is within a voxel of zero
  for (double a : {0.0, 0.7, 1.9, 2.6}) {
    Vec3 p = c + R * h * Vec3(std::cos(a) * 0.6, std::sin(a) * 0.6, 0.8);
    EXPECT_LT(std::abs(s.sdf(p)), 1.0 * h);
  }
  EXPECT_NEAR(s.volume / (4.0 / 3.0 * std::numbers::pi * std::pow(R * h, 3)), 1.0, 0.03);
}

TEST(PackingShape, EmptyMaskIsAnError) {
  Mask m(5, 5, 5, 1e-5, Vec3::Zero(), 0);
  EXPECT_THROW(maskShape(m), Error);
  HcpOptions o;
  o.radius = 1e-5;
  try {
    packHcp(m, o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Value);
    EXPECT_EQ(e.field(), "mask");
  }
  LabelVolume l(4, 4, 4, 1e-5, Vec3::Zero(), 3);
  EXPECT_THROW(packHcp(l, 7, o), Error);
}

TEST(PackingBonds, TouchingPairsAndConnectivityFixes) {
  std::vector<Vec3> c = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(4.01, 0, 0), Vec3(10, 0, 0), Vec3(0, 2.5, 0)};
  std::vector<double> r(5, 1.0);
  auto b = findBonds(c, r, {0.02, 1.0});
  ASSERT_EQ(b.size(), 2u);  // 0-1 touching, 1-2 gap 0.01 <= 0.02
  EXPECT_EQ(b[0].i, 0);
  EXPECT_EQ(b[0].j, 1);
  EXPECT_EQ(b[1].i, 1);
  EXPECT_EQ(b[1].j, 2);
  EXPECT_TRUE(findBonds(c, r, {0.0, 1.0}).size() == 1u);
  Agglomerate a;
  a.centers = c;
  a.radii = r;
  a.bonds = b;
  Agglomerate drop = a;
  fixConnectivity(drop, ConnectivityFix::DropSmall);
  EXPECT_EQ(drop.fidelity.componentsBefore, 3);
  EXPECT_EQ(drop.size(), 3u);
  EXPECT_EQ(drop.fidelity.spheresDropped, 2);
  expectConnected(drop);
  Agglomerate rec = a;
  fixConnectivity(rec, ConnectivityFix::Reconnect);
  EXPECT_EQ(rec.size(), 5u);
  EXPECT_EQ(rec.fidelity.bondsAdded, 2);
  expectConnected(rec);
  // the floater at (0,2.5) is bridged to sphere 0 (gap 0.5), the one at x=10 to sphere 2
  bool has04 = false, has23 = false;
  for (const Bond& bd : rec.bonds) {
    has04 |= (bd.i == 0 && bd.j == 4);
    has23 |= (bd.i == 2 && bd.j == 3);
  }
  EXPECT_TRUE(has04);
  EXPECT_TRUE(has23);
}

TEST(PackingHcp, BulkLatticeIsHcp) {
  // a big sphere: interior spheres have exactly 12 touching neighbours at distance 2r
  HcpOptions o;
  o.radius = 0.1;
  o.orientation = Orientation::Fixed;
  o.computeFidelity = false;
  Agglomerate a = packHcp(sphereShape(1.0), o);
  int twelve = 0, more = 0;
  std::vector<int> deg(a.size(), 0);
  for (const Bond& b : a.bonds) {
    deg[b.i]++;
    deg[b.j]++;
    EXPECT_NEAR((a.centers[b.i] - a.centers[b.j]).norm(), 0.2, 1e-9);
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a.centers[i].norm() < 0.7) {
      twelve += deg[i] == 12;
      more += deg[i] > 12;
    }
  }
  EXPECT_GT(twelve, 100);
  EXPECT_EQ(more, 0);
  // a site sits at the centroid
  double nearest = 1e9;
  for (const Vec3& p : a.centers) nearest = std::min(nearest, p.norm());
  EXPECT_LT(nearest, 1e-12);
  // the hcp stacking: no sphere overlaps another
  EXPECT_EQ(a.fidelity.bondsAdded, 0);
}

struct AnalyticCase {
  const char* name;
  Shape shape;
  double smallestDiameter;
};

class HcpAnalytic : public ::testing::TestWithParam<int> {};

static AnalyticCase analyticCase(int n) {
  const double mm = 1e-3;
  Mat3 rot = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  switch (n) {
    case 0: return {"sphere", sphereShape(0.35 * mm, Vec3(1, 2, 3) * mm), 0.7 * mm};
    case 1: return {"ellipsoid 2:1:1", ellipsoidShape(Vec3(0.6, 0.3, 0.3) * mm, Vec3::Zero(), rot), 0.6 * mm};
    default: return {"cube", boxShape(Vec3::Constant(0.3 * mm), Vec3(0, 0, 1) * mm, rot), 0.6 * mm};
  }
}

TEST_P(HcpAnalytic, VolumeErrorBelowFivePercentAtTenSpheresPerDiameter) {
  AnalyticCase c = analyticCase(GetParam());
  for (KeepRule keep : {KeepRule::CentreInside, KeepRule::VolumeInside}) {
    for (Orientation orient : {Orientation::PrincipalAxes, Orientation::Fixed}) {
      HcpOptions o;
      o.radius = c.smallestDiameter / 20.0;  // 10 spheres per smallest diameter
      o.keep = keep;
      o.orientation = orient;
      o.rotation = Quat(Eigen::AngleAxisd(0.3, Vec3(0, 1, 1).normalized()));
      Agglomerate a = packHcp(c.shape, o);
      SCOPED_TRACE(std::string(c.name) + (keep == KeepRule::CentreInside ? " centre" : " volume") +
                   (orient == Orientation::Fixed ? " fixed" : " principal"));
      EXPECT_LT(std::abs(a.fidelity.volumeError), 0.05) << "spheres " << a.size();
      EXPECT_NEAR(a.fidelity.latticeVolume, a.size() * 4 * std::sqrt(2.0) * std::pow(o.radius, 3), 1e-20);
      EXPECT_NEAR(a.fidelity.densityFactor, a.fidelity.grainVolume / a.fidelity.sphereVolume, 1e-12);
      expectConnected(a);
      EXPECT_GT(a.fidelity.hausdorffDistance, 0.0);
      EXPECT_LT(a.fidelity.hausdorffDistance, 2.5 * o.radius);
      EXPECT_LT(a.fidelity.meanSurfaceDistance, 0.8 * o.radius);
      EXPECT_EQ(a.fidelity.sphereCount, a.size());
      int histSum = 0;
      for (int h : a.fidelity.coordinationHistogram) histSum += h;
      EXPECT_EQ(histSum, static_cast<int>(a.size()));
    }
  }
}
INSTANTIATE_TEST_SUITE_P(Shapes, HcpAnalytic, ::testing::Values(0, 1, 2));

TEST(PackingHcp, PerfectFillHasDensityFactorOfHcp) {
  // a fully filled lattice: the density factor tends to 1 / 0.7405 = 1.3505 (seed: 3581 / 2650)
  HcpOptions o;
  o.radius = 0.02;
  o.orientation = Orientation::Fixed;
  o.fidelity.surfaceDistances = false;
  Agglomerate a = packHcp(sphereShape(1.0), o);
  EXPECT_NEAR(a.fidelity.densityFactor, 3.0 * std::sqrt(2.0) / std::numbers::pi, 0.01);
  EXPECT_NEAR(a.fidelity.densityFactor * 2650.0, 3581.0, 30.0);
  EXPECT_LT(std::abs(a.fidelity.volumeError), 0.005);
}

TEST(PackingHcp, IrregularVoxelGrain) {
  const double h = 2e-6;
  Mask m = potatoMask(64, 22.0, h);
  Shape s = maskShape(m);
  // smallest width from the voxel extent along the minor principal axis
  double lo = 1e9, hi = -1e9;
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i)
        if (m(i, j, k)) {
          const double t = s.principalAxes.col(2).dot(m.position(i, j, k));
          lo = std::min(lo, t);
          hi = std::max(hi, t);
        }
  const double dmin = hi - lo + h;
  HcpOptions o;
  o.radius = dmin / 20.0;
  Agglomerate a = packHcp(m, o);
  EXPECT_LT(std::abs(a.fidelity.volumeError), 0.05) << a.size() << " spheres";
  expectConnected(a);
  EXPECT_LT(a.fidelity.hausdorffDistance, 2.5 * o.radius + h);
  // every kept centre is inside the mask's voxels (up to the interpolated boundary)
  for (const Vec3& p : a.centers) {
    Vec3 g = (p - m.origin()) / h;
    int i = int(std::lround(g.x())), j = int(std::lround(g.y())), k = int(std::lround(g.z()));
    ASSERT_TRUE(m.inside(i, j, k));
  }
  LabelVolume labels(m.nx(), m.ny(), m.nz(), h, m.origin(), 0);
  for (std::size_t n = 0; n < m.size(); ++n) labels[n] = m[n] ? 5 : 2;
  labels(0, 0, 0) = 2;
  Agglomerate b = packHcp(labels, 5, o);
  EXPECT_EQ(b.grainId, 5);
  EXPECT_EQ(b.size(), a.size());
}

TEST(PackingHcp, DegenerateInputs) {
  HcpOptions o;
  o.radius = 2.0;
  // radius larger than the grain: clear error naming the radius
  try {
    HcpOptions p = o;
    p.offset = Vec3(0.9, 0.9, 0.9);  // no site at the centre either
    packHcp(sphereShape(1.0), p);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "radius");
  }
  // a site at the centroid is inside, but one sphere of radius 2 holds more than the grain
  try {
    packHcp(sphereShape(1.0), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "radius");
  }
  o.offset = Vec3(0.9, 0.9, 0.9);
  o.singleSphereFallback = true;
  Agglomerate a = packHcp(sphereShape(1.0), o);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_NEAR(a.radii[0], 1.0, 1e-12);
  // one voxel: one sphere at the voxel centre
  Mask one(3, 3, 3, 1e-5, Vec3::Zero(), 0);
  one(1, 2, 1) = 1;
  HcpOptions q;
  q.radius = 0.3e-5;
  Agglomerate b = packHcp(one, q);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NEAR((b.centers[0] - one.position(1, 2, 1)).norm(), 0.0, 1e-12);
  // invalid options
  HcpOptions bad;
  EXPECT_THROW(packHcp(sphereShape(1.0), bad), Error);  // radius 0
  bad.radius = 0.1;
  bad.keep = KeepRule::VolumeInside;
  bad.minVolumeFraction = 1.5;
  EXPECT_THROW(packHcp(sphereShape(1.0), bad), Error);
}

TEST(PackingHcp, NonManifoldGrainIsReconnected) {
  // two voxel cubes sharing only an edge: the hcp spheres of the two halves are reconnected
  const double h = 1e-5;
  Mask m(24, 24, 12, h, Vec3::Zero(), 0);
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 12; ++i) {
        m(i, j, k) = 1;
        m(i + 12, j + 12, k) = 1;
      }
  HcpOptions o;
  o.radius = 0.6 * h;
  o.orientation = Orientation::Fixed;
  Agglomerate a = packHcp(m, o);
  expectConnected(a);
  HcpOptions d = o;
  d.fix = ConnectivityFix::DropSmall;
  Agglomerate b = packHcp(m, d);
  expectConnected(b);
  EXPECT_LE(b.size(), a.size());
  EXPECT_EQ(b.fidelity.spheresDropped + b.size(), a.size());
}

TEST(PackingHcp, IrregularAnalyticGrainAndStrictVolumeRule) {
  // union of three overlapping balls (a peanut with a knob), volume by sampling
  const Vec3 a(0, 0, 0), b(0.9, 0.2, 0), c(0.3, 0.7, 0.4);
  auto sdf = [=](const Vec3& p) {
    return std::min({(p - a).norm() - 0.7, (p - b).norm() - 0.55, (p - c).norm() - 0.45});
  };
  Shape s = functionShape(sdf, Aabb(Vec3(-0.75, -0.75, -0.75), Vec3(1.5, 1.2, 0.9)), 0, 100, "peanut");
  // the smallest width is at least the smallest ball's diameter
  HcpOptions o;
  o.radius = 0.9 / 20.0;
  Agglomerate g = packHcp(s, o);
  EXPECT_LT(std::abs(g.fidelity.volumeError), 0.05) << g.size();
  std::vector<int> comp;
  EXPECT_EQ(bondComponents(g.size(), g.bonds, comp), 1);
  EXPECT_LT(g.fidelity.hausdorffDistance, 2.5 * o.radius);
  // strict rule: only spheres wholly inside (all samples inside): centres at least ~r deep
  o.keep = KeepRule::VolumeInside;
  o.minVolumeFraction = 1.0;
  Agglomerate h = packHcp(s, o);
  EXPECT_LT(h.size(), g.size());
  for (const Vec3& p : h.centers) EXPECT_LT(sdf(p), -0.7 * o.radius);  // samples reach 0.96 r
  EXPECT_LT(h.fidelity.volumeError, 0.0);
}
