// Tests of random BPM templates, template reuse, whole-specimen builders and agglomerate CSV files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "grainlab/core/error.h"
#include "grainlab/io/vtk.h"
#include "grainlab/packing/agglomerate_io.h"
#include "grainlab/packing/hcp.h"
#include "grainlab/packing/bonds.h"
#include "grainlab/packing/random_packing.h"
#include "grainlab/packing/specimen.h"

using namespace grainlab;
using namespace grainlab::packing;

namespace {
std::vector<int> degrees(const Agglomerate& a) {
  std::vector<int> d(a.size(), 0);
  for (const Bond& b : a.bonds) {
    d[b.i]++;
    d[b.j]++;
  }
  return d;
}
}  // namespace

TEST(PackingRandom, Ssp1TemplateHasThreeContactsEverywhere) {
  RandomPackingOptions o;
  o.rmin = 0.075e-3;  // seed SSP_1
  o.rmax = 1.2 * o.rmin;
  const Shape container = sphereShape(0.35e-3);
  Agglomerate a = packRandom(container, o);
  const double expected = randomPackingExpectedCount(container.volume, o.rmin, o.rmax, 0.35);
  EXPECT_NEAR(double(a.size() + a.fidelity.spheresDropped), expected, 1.0);
  EXPECT_EQ(a.kind, PackingKind::Random);
  for (int d : degrees(a)) EXPECT_GE(d, 3);
  std::vector<int> comp;
  EXPECT_EQ(bondComponents(a.size(), a.bonds, comp), 1);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_LT(container.sdf(a.centers[i]), 0.05 * o.rmin);  // centres inside the shell
    EXPECT_LE(a.radii[i], o.maxFloaterGrowth * o.rmax + 1e-15);
    EXPECT_GT(a.radii[i], 0.5 * o.rmin);
  }
  // largest remaining overlap is small compared with the radii
  double maxOv = 0;
  for (const Bond& b : a.bonds) {
    maxOv = std::max(maxOv, a.radii[b.i] + a.radii[b.j] - (a.centers[b.i] - a.centers[b.j]).norm());
  }
  EXPECT_LT(maxOv, 0.1 * o.rmin);
  // dense: solid fraction (sum of sphere volumes) between random loose and the generation value
  const double solid = a.fidelity.sphereVolume / container.volume;
  EXPECT_GT(solid, 0.45);
  EXPECT_LT(solid, 0.70);
  // deterministic for a seed, different for another
  Agglomerate b = packRandom(container, o);
  ASSERT_EQ(b.size(), a.size());
  EXPECT_EQ((a.centers[0] - b.centers[0]).norm(), 0.0);
  o.seed = 2;
  Agglomerate c = packRandom(container, o);
  EXPECT_GT((a.centers[0] - c.centers[0]).norm(), 0.0);
}

TEST(PackingRandom, SeedCountsWithMinRadiusRule) {
  // seed table 7.2: D = 0.7 mm, Rmax/Rmin = 1.2, n = 0.35 -> 69, 129, 198, 281 spheres
  const double V = 4.0 / 3.0 * std::numbers::pi * std::pow(0.35e-3, 3);
  struct Row { double rmin; double seedCount; };
  const Row rows[] = {{0.075e-3, 69}, {0.06e-3, 129}, {0.052e-3, 198}, {0.045e-3, 281}};
  for (const Row& r : rows) {
    const double nMin = randomPackingExpectedCount(V, r.rmin, 1.2 * r.rmin, 0.35, RandomCountRule::MinRadius);
    const double nMean = randomPackingExpectedCount(V, r.rmin, 1.2 * r.rmin, 0.35, RandomCountRule::MeanSphereVolume);
    EXPECT_NEAR(nMin / r.seedCount, 1.0, 0.09) << r.rmin;
    EXPECT_LT(nMean, nMin);
  }
  EXPECT_EQ(std::llround(randomPackingExpectedCount(V, 0.06e-3, 0.072e-3, 0.35, RandomCountRule::MinRadius)), 129);
  EXPECT_EQ(std::llround(randomPackingExpectedCount(V, 0.052e-3, 0.0624e-3, 0.35, RandomCountRule::MinRadius)), 198);
}

TEST(PackingRandom, GrainShapedContainerAndErrors) {
  RandomPackingOptions o;
  o.rmin = 0.05;
  Shape e = ellipsoidShape(Vec3(0.6, 0.3, 0.3));
  Agglomerate a = packRandom(e, o);
  EXPECT_GT(a.size(), 20u);
  for (int d : degrees(a)) EXPECT_GE(d, 3);
  RandomPackingOptions bad;
  EXPECT_THROW(packRandom(e, bad), Error);  // rmin 0
  bad.rmin = 1.0;  // larger than the grain
  bad.count = 0;
  EXPECT_THROW(packRandom(e, bad), Error);
  bad.rmin = 1e-4;  // too many spheres
  EXPECT_THROW(packRandom(e, bad), Error);
}

TEST(PackingRandom, TemplatesAreReusedRotatedAndScaled) {
  RandomPackingOptions o;
  o.rmin = 0.075e-3;
  RandomTemplate t = makeRandomTemplate(0.7e-3, o);
  ASSERT_GT(t.agglomerate.size(), 10u);
  for (const Vec3& p : t.agglomerate.centers) EXPECT_LE(p.norm(), 1.0 + 1e-9);
  const Vec3 c(1e-3, 2e-3, 3e-3);
  const double R = 0.4e-3;
  Quat q = uniformRotation(0.3, 0.6, 0.9);
  Agglomerate a = placeTemplate(t, c, R, q);
  ASSERT_EQ(a.size(), t.agglomerate.size());
  ASSERT_EQ(a.bonds.size(), t.agglomerate.bonds.size());
  // distances scale by R, bonds unchanged
  for (const Bond& b : a.bonds) {
    const double d0 = (t.agglomerate.centers[b.i] - t.agglomerate.centers[b.j]).norm();
    EXPECT_NEAR((a.centers[b.i] - a.centers[b.j]).norm(), R * d0, 1e-15);
  }
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR((a.centers[i] - c).norm(), R * t.agglomerate.centers[i].norm(), 1e-15);
  // round trip through the template files
  const std::string dir = (std::filesystem::temp_directory_path() / "grainlab_test_packing_template").string();
  std::filesystem::remove_all(dir);
  writeTemplate(dir, t);
  RandomTemplate u = readTemplate(dir);
  ASSERT_EQ(u.agglomerate.size(), t.agglomerate.size());
  ASSERT_EQ(u.agglomerate.bonds.size(), t.agglomerate.bonds.size());
  EXPECT_NEAR((u.agglomerate.centers[3] - t.agglomerate.centers[3]).norm(), 0.0, 1e-9);
  // seed ch. 7: replace rigid spheres
  std::vector<Vec3> centers = {Vec3::Zero(), Vec3(1e-3, 0, 0), Vec3(0, 1e-3, 0)};
  std::vector<double> radii = {0.3e-3, 0.35e-3, 0.4e-3};
  auto spec = replaceSpheresWithTemplates(centers, radii, {t, u}, 7);
  ASSERT_EQ(spec.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    double far = 0;
    for (const Vec3& p : spec[i].centers) far = std::max(far, (p - centers[i]).norm());
    EXPECT_LE(far, radii[i] * (1 + 1e-9));
    EXPECT_GT(far, 0.5 * radii[i]);
  }
  EXPECT_THROW(replaceSpheresWithTemplates(centers, {1.0}, {t}), Error);
  EXPECT_THROW(replaceSpheresWithTemplates(centers, radii, {}), Error);
  std::filesystem::remove_all(dir);
}

TEST(PackingRandom, UniformRotationIsUniform) {
  // mean of R * e_z over many rotations is ~0 and |q| = 1
  Vec3 mean = Vec3::Zero();
  const int n = 20;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c) {
        Quat q = uniformRotation((a + 0.5) / n, (b + 0.5) / n, (c + 0.5) / n);
        EXPECT_NEAR(q.norm(), 1.0, 1e-12);
        mean += q * Vec3::UnitZ();
      }
  EXPECT_LT((mean / (n * n * n)).norm(), 0.02);
}

TEST(PackingSpecimen, EveryLabelInParallel) {
  const double h = 1e-5;
  LabelVolume l(40, 20, 20, h, Vec3::Zero(), 0);
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 40; ++i) {
        if ((Vec3(i, j, k) - Vec3(9.5, 9.5, 9.5)).norm() < 8) l(i, j, k) = 3;
        if ((Vec3(i, j, k) - Vec3(29.5, 9.5, 9.5)).norm() < 6) l(i, j, k) = 8;
      }
  l(0, 0, 0) = 11;  // a one-voxel grain: single-sphere fallback
  SpecimenOptions o;
  o.kind = PackingKind::Hcp;
  o.hcp.fidelity.surfaceDistances = false;
  // default radius: 10 spheres per smallest width, so both balls get about the same count
  auto aggs = packAllLabels(l, o);
  ASSERT_EQ(aggs.size(), 3u);
  EXPECT_EQ(aggs[0].grainId, 3);
  EXPECT_EQ(aggs[1].grainId, 8);
  EXPECT_EQ(aggs[2].grainId, 11);
  EXPECT_GT(aggs[0].radii[0], aggs[1].radii[0]);
  EXPECT_NEAR(double(aggs[0].size()) / double(aggs[1].size()), 1.0, 0.15);
  EXPECT_LT(std::abs(aggs[0].fidelity.volumeError), 0.05);
  EXPECT_LT(std::abs(aggs[1].fidelity.volumeError), 0.05);
  // documented: a one-voxel grain is the trilinear SDF's octahedron |x|+|y|+|z| < h/2 (volume h^3/6)
  EXPECT_NEAR(aggs[2].fidelity.latticeVolume / (h * h * h), 1.0 / 6.0, 0.05);
  // a fixed radius of 1.5 voxels: the one-voxel grain gets the single-sphere fallback
  o.hcp.radius = 1.5 * h;
  auto fixed = packAllLabels(l, o);
  ASSERT_EQ(fixed.size(), 3u);
  EXPECT_GT(fixed[0].size(), fixed[1].size());
  ASSERT_EQ(fixed[2].size(), 1u);
  EXPECT_NEAR(fixed[2].radii[0], std::cbrt(3.0 / (4.0 * std::numbers::pi)) * h, 1e-12);
  EXPECT_NEAR((fixed[2].centers[0] - l.position(0, 0, 0)).norm(), 0.0, 1e-15);
  o.kind = PackingKind::Cubic;
  auto cubic = packAllLabels(l, o);
  ASSERT_EQ(cubic.size(), 3u);
  EXPECT_NEAR(cubic[1].fidelity.volumeError, 0.0, 1e-12);
}

TEST(PackingIo, CsvRoundTripAndValidation) {
  Agglomerate a;
  a.centers = {Vec3(0, 0, 0), Vec3(2e-6, 0, 0)};
  a.radii = {1e-6, 1e-6};
  a.bonds = {{0, 1, 1.0}};
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "grainlab_test_packing_csv";
  std::filesystem::remove_all(dir);
  writeAgglomerateCsv(dir.string(), a);
  {
    std::ifstream f(dir / "spheres.csv");
    std::string header;
    std::getline(f, header);
    EXPECT_EQ(header, "x,y,z,radius");
    std::ifstream g(dir / "bonds.csv");
    std::getline(g, header);
    EXPECT_EQ(header, "i,j");
    std::string row;
    std::getline(g, row);
    EXPECT_EQ(row, "0,1");
  }
  Agglomerate b = readAgglomerateCsv((dir / "spheres.csv").string(), (dir / "bonds.csv").string());
  ASSERT_EQ(b.size(), 2u);
  ASSERT_EQ(b.bonds.size(), 1u);
  EXPECT_NEAR(b.centers[1].x(), 2e-6, 1e-15);
  {
    std::ofstream g(dir / "bonds.csv");
    g << "i,j\n0,5\n";
  }
  try {
    readAgglomerateCsv((dir / "spheres.csv").string(), (dir / "bonds.csv").string());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "i,j");
  }
  std::filesystem::remove_all(dir);
}

TEST(PackingIo, AllFourFilesWithHdf5AndVtkRoundTrip) {
  HcpOptions o;
  o.radius = 0.1;
  Agglomerate a = packHcp(sphereShape(0.5), o);
  a.grainId = 12;
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "grainlab_test_packing_all";
  std::filesystem::remove_all(dir);
  writeAgglomerate(dir.string(), a);
  for (const char* f : {"agglomerate.h5", "agglomerate.vtp", "spheres.csv", "bonds.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  Agglomerate b = readAgglomerateH5((dir / "agglomerate.h5").string());
  EXPECT_EQ(b.kind, PackingKind::Hcp);
  EXPECT_EQ(b.grainId, 12);
  ASSERT_EQ(b.size(), a.size());
  ASSERT_EQ(b.bonds.size(), a.bonds.size());
  EXPECT_NEAR((b.centers.back() - a.centers.back()).norm(), 0.0, 1e-15);
  io::VtkSummary v = io::readVtkSummary((dir / "agglomerate.vtp").string());
  EXPECT_EQ(v.points, a.size());
  EXPECT_EQ(v.cells, a.bonds.size());
  EXPECT_NE(std::find(v.pointArrays.begin(), v.pointArrays.end(), "radius"), v.pointArrays.end());
  std::filesystem::remove_all(dir);
}
