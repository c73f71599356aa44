#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>
#include <cmath>

#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/fusion/fusion_io.h"
#include "grainlab/io/hdf5.h"

using namespace grainlab;
using namespace grainlab::fusion;

namespace {
std::string tmpPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("grainlab_fusion_" + std::to_string(::getpid()) + "_" + name)).string();
}
}  // namespace

TEST(FusionIo, ForceProblemRoundTripAndOutputs) {
  const double R = 1e-3, F = 10.0, V = 4.0 / 3.0 * M_PI * R * R * R;
  std::vector<ForceGrain> g(1);
  g[0].volume = V;
  g[0].radius = R;
  g[0].stress[2] = 2 * F * R / V;
  g[0].covariance = Matrix6d::Identity() * 1e4;
  std::vector<ForceContact> c(2);
  c[0].a = 0; c[0].boundary = 0; c[0].point = Vec3(0, 0, -R); c[0].normal = Vec3::UnitZ();
  c[1].a = 0; c[1].boundary = 1; c[1].point = Vec3(0, 0, R); c[1].normal = -Vec3::UnitZ();
  std::vector<BoundaryLoad> l(2);
  l[0].boundary = 0; l[0].force = Vec3(0, 0, -F);
  l[1].boundary = 1; l[1].force = Vec3(0, 0, F);
  const std::string pg = tmpPath("g.csv"), pc = tmpPath("c.csv"), pl = tmpPath("l.csv");
  writeForceGrainsCsv(pg, g);
  writeContactsCsv(pc, c);
  writeLoadsCsv(pl, l);
  const auto g2 = readForceGrainsCsv(pg);
  const auto c2 = readContactsCsv(pc, g2.size());
  const auto l2 = readLoadsCsv(pl);
  ASSERT_EQ(g2.size(), 1u);
  EXPECT_NEAR(g2[0].stress[2], g[0].stress[2], 1e-8 * g[0].stress[2]);
  EXPECT_NEAR(g2[0].covariance(3, 3), 1e4, 1e-6);
  EXPECT_EQ(c2[1].boundary, 1);
  const ForceSolution s = solveContactForces(g2, c2, l2);
  EXPECT_NEAR(s.force[0].z(), F, 1e-3 * F);
  const std::string ph = tmpPath("f.h5"), pv = tmpPath("n.vtp");
  writeForcesCsv(ph, c2, s);
  io::H5File h(ph, io::H5File::Mode::Read);
  const Table t = h.readTable("/contact_forces");
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_NEAR(t.at(0, "fn"), F, 1e-3 * F);
  writeForceNetworkVtp(pv, g2, c2, s.force, s.identifiable);
  EXPECT_GT(std::filesystem::file_size(pv), 100u);
  // Bad contact index in a file -> Value error naming the column.
  Table bad({"a", "b", "boundary", "px", "py", "pz", "nx", "ny", "nz"});
  bad.addRow({5, -1, 0, 0, 0, 0, 0, 0, 1});
  writeCsv(pc, bad);
  try {
    readContactsCsv(pc, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "a");
  }
  for (const auto& p : {pg, pc, pl, ph, pv}) std::filesystem::remove(p);
}
