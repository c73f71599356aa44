// CLI contract of `grainlab pack`: DIR/agglomerate.h5, DIR/agglomerate.vtp, DIR/spheres.csv (x,y,z,radius)
// and DIR/bonds.csv (i,j; zero-based rows of spheres.csv); clear errors for degenerate masks.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "cli_util.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/volume.h"
#include "grainlab/io/volume_io.h"

using namespace grainlab;
using grainlab::testing::runGrainlab;
namespace fs = std::filesystem;

namespace {
std::string sphereMask(const fs::path& dir, double radiusVoxels, double h) {
  const int n = static_cast<int>(2 * radiusVoxels) + 6;
  Volume<std::uint8_t> m(n, n, n, h, Vec3(1e-3, 2e-3, 3e-3), 0);
  const double c = 0.5 * (n - 1);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        if ((Vec3(i, j, k) - Vec3(c, c, c)).norm() <= radiusVoxels) m(i, j, k) = 1;
  std::string p = (dir / ("sphere_" + std::to_string(static_cast<int>(radiusVoxels)) + ".nrrd")).string();
  io::writeVolume(p, m);
  return p;
}
}  // namespace

TEST(CliPack, HcpWritesContractFiles) {
  auto dir = grainlab::testing::freshDir("pack");
  const double h = 10e-6, R = 15.0;
  std::string mask = sphereMask(dir, R, h);
  auto r = runGrainlab("pack " + mask + " --packing hcp --radius " + std::to_string(1.5 * h) + " --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"agglomerate.h5", "agglomerate.vtp", "spheres.csv", "bonds.csv"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  Table s = readCsv((dir / "out/spheres.csv").string());
  Table b = readCsv((dir / "out/bonds.csv").string());
  ASSERT_EQ(s.columns(), (std::vector<std::string>{"x", "y", "z", "radius"}));
  ASSERT_EQ(b.columns(), (std::vector<std::string>{"i", "j"}));
  ASSERT_GT(s.rows(), 100u);
  ASSERT_GT(b.rows(), s.rows());
  // SI, in the volume's physical frame: centred on the mask's centre
  Vec3 c = Vec3::Zero();
  for (std::size_t k = 0; k < s.rows(); ++k) {
    c += Vec3(s.at(k, "x"), s.at(k, "y"), s.at(k, "z"));
    EXPECT_NEAR(s.at(k, "radius"), 1.5 * h, 1e-12);
  }
  c /= static_cast<double>(s.rows());
  const double mid = 0.5 * (static_cast<int>(2 * R) + 6 - 1) * h;
  EXPECT_NEAR(c.x(), 1e-3 + mid, 2 * h);
  EXPECT_NEAR(c.z(), 3e-3 + mid, 2 * h);
  // hcp lattice volume 4 sqrt(2) r^3 per sphere ~ the grain volume
  const double r0 = 1.5 * h, vGrain = 4.0 / 3.0 * M_PI * std::pow(R * h, 3);
  EXPECT_NEAR(s.rows() * 4.0 * std::sqrt(2.0) * r0 * r0 * r0 / vGrain, 1.0, 0.08);
  for (std::size_t k = 0; k < b.rows(); ++k) {
    EXPECT_GE(b.at(k, "i"), 0);
    EXPECT_LT(b.at(k, "j"), static_cast<double>(s.rows()));
    EXPECT_NE(b.at(k, "i"), b.at(k, "j"));
  }
}

TEST(CliPack, DegenerateInputsGiveOneClearError) {
  auto dir = grainlab::testing::freshDir("pack_bad");
  Volume<std::uint8_t> empty(8, 8, 8, 1e-5, Vec3::Zero(), 0);
  io::writeVolume((dir / "empty.nrrd").string(), empty);
  auto r = runGrainlab("pack " + (dir / "empty.nrrd").string() + " --packing hcp --radius 1e-5 --out " + (dir / "o1").string());
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o1" / "spheres.csv"));
  std::string mask = sphereMask(dir, 3.0, 1e-5);
  auto big = runGrainlab("pack " + mask + " --packing hcp --radius 1e-3 --out " + (dir / "o2").string());
  EXPECT_NE(big.code, 0) << big.output;
  EXPECT_FALSE(fs::exists(dir / "o2" / "spheres.csv"));
  auto missing = runGrainlab("pack " + (dir / "nope.nrrd").string() + " --out " + (dir / "o3").string());
  EXPECT_NE(missing.code, 0) << missing.output;
  EXPECT_NE(missing.output.find("nope.nrrd"), std::string::npos) << missing.output;
}
