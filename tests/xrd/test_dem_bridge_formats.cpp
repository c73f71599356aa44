// DEM -> XRD bridge (stress -> lattice strain -> spots -> fitted strain -> back to stress) and the file formats.
#include <gtest/gtest.h>

#include <grainlab/core/error.h>
#include <grainlab/xrd/crystal.h>
#include <grainlab/xrd/dem_bridge.h>
#include <grainlab/xrd/formats.h>
#include <grainlab/xrd/orientation.h>

#include <filesystem>
#include <fstream>

using namespace grainlab;
using namespace grainlab::xrd;

namespace {
std::string tmpPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "grainlab_test_xrd";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}
}  // namespace

TEST(XrdDemBridge, StressToSpotsAndBack) {
  const Lattice q = quartzLattice();
  const Mat3 R = realToReciprocalFrame(q);
  const Mat3 B0 = bMatrix(q);
  const Stiffness C = quartzHeyliger2003();
  const auto Us = randomOrientations(12, 5);
  std::vector<DemGrainStress> dem;
  for (int i = 0; i < 12; ++i) {
    DemGrainStress g;
    g.id = 100 + i;
    // uniaxial compression ~ 40 MPa along z plus some shear (compression positive, as dem/ reports)
    g.stress << 2e6 * (i % 3), 1e6, 0.5e6 * i, 1e6, 4e6, -1e6, 0.5e6 * i, -1e6, 40e6 + 2e6 * i;
    g.stress = Mat3(0.5 * (g.stress + g.stress.transpose()));
    g.position = Vec3(1e-4 * i, -2e-4, 1e-4);
    g.volume = 1e-10;
    g.U = Us[i];
    dem.push_back(g);
  }
  // z-compression gives positive eps_zz in the compression-positive convention
  const Mat3 e0 = predictLatticeStrain(dem[0], C, R);
  EXPECT_GT(e0(2, 2), 0);
  EXPECT_LT((predictLatticeStrain(dem[0], C, R, SignConvention::TensionPositive) + e0).norm(), 1e-18);
  ScanOptions o;
  o.tthMax = 9 * M_PI / 180;
  const auto sims = demToSimGrains(dem, C, R);
  const auto spots = simulateScan(sims, q, SpaceGroup::P3221, o);
  std::vector<MeasuredStrain> meas;
  for (const auto& g : dem) {
    const auto obs = spotsToObservations(spots, g.id, g.position, o);
    ASSERT_GE(obs.size(), 100u);
    const auto r = fitStrain(obs, g.U, B0);
    meas.push_back({g.id, r.strainSampleVoigt, r.covariance, r.sign});
    // back to the stress: recovers the DEM stress (first-order strain theory: < 0.1 MPa)
    const auto s = stressFromStrain(r.strainSampleVoigt, r.covariance, C, g.U, R);
    EXPECT_LT((s.stress - toVoigt(g.stress)).cwiseAbs().maxCoeff(), 0.1e6) << g.id;
  }
  meas.pop_back();
  meas.push_back({999, Vector6::Zero(), Matrix6::Zero(), SignConvention::TensionPositive});
  const auto cmp = compareStrains(dem, meas, C, R);
  EXPECT_EQ(cmp.grains.size(), 11u);
  EXPECT_EQ(cmp.missingMeasured, std::vector<int>{111});
  EXPECT_EQ(cmp.missingPredicted, std::vector<int>{999});
  EXPECT_LT(cmp.rmsDifference.maxCoeff(), 2e-6);
  // a DEM rotation since the start is applied to the crystal orientation
  const Quat r(Eigen::AngleAxisd(0.1, Vec3::UnitZ()));
  EXPECT_LT((currentOrientation(Us[0], r) - r.toRotationMatrix() * Us[0]).norm(), 1e-15);
  DemGrainStress bad = dem[0];
  bad.stress(0, 0) = std::nan("");
  EXPECT_THROW(predictLatticeStrain(bad, C, R), Error);
}

TEST(XrdFormats, RoundTripsAndErrors) {
  // .ubi
  std::vector<Mat3> ubis{Mat3::Identity() * 4.9, (Mat3() << 1, 2, 0, 0, 3, 1, 1, 0, 2).finished()};
  writeUbi(tmpPath("a.ubi"), ubis);
  const auto back = readUbi(tmpPath("a.ubi"));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_LT((back[1] - ubis[1]).norm(), 1e-6);
  // .gve
  GveFile g;
  g.cell = quartzLattice();
  g.wavelength = 0.15358;
  g.rings.push_back({0.2349, 1, 0, 0});
  g.peaks = Table({"xr", "yr", "zr", "xc", "yc", "ds", "eta", "omega"});
  g.peaks.addRow({0.1, 0.2, 0.3, 10, 20, 0.374, 45, -30});
  writeGve(tmpPath("a.gve"), g);
  const GveFile gb = readGve(tmpPath("a.gve"));
  EXPECT_NEAR(gb.cell.c, 5.4054, 1e-9);
  EXPECT_NEAR(gb.wavelength, 0.15358, 1e-9);
  ASSERT_EQ(gb.peaks.rows(), 1u);
  EXPECT_NEAR(gb.peaks.at(0, "omega"), -30, 1e-9);
  ASSERT_EQ(gb.rings.size(), 1u);
  // .flt and .par
  writeFlt(tmpPath("a.flt"), g.peaks);
  EXPECT_NEAR(readFlt(tmpPath("a.flt")).at(0, "eta"), 45, 1e-9);
  ParFile p;
  p.values["distance"] = "1593000.0";
  p.values["wavelength"] = "0.15358";
  writePar(tmpPath("a.par"), p);
  EXPECT_NEAR(readPar(tmpPath("a.par")).number("distance"), 1593000.0, 1e-9);
  EXPECT_THROW(readPar(tmpPath("a.par")).number("tilt_x"), Error);
  // peaks CSV
  std::vector<IndexedPeak> peaks{{Vec3(1, 0, 1), 0.05, 0.3, -0.2}};
  writePeaksCsv(tmpPath("p.csv"), peaks);
  const auto pb = readPeaksCsv(tmpPath("p.csv"));
  ASSERT_EQ(pb.size(), 1u);
  EXPECT_NEAR(pb[0].tth, 0.05, 1e-10);
  // malformed
  {
    std::ofstream(tmpPath("bad.ubi")) << "1 2 3\n4 5 6\n";
    EXPECT_THROW(readUbi(tmpPath("bad.ubi")), Error);
    std::ofstream(tmpPath("bad.gve")) << "4.9 4.9 5.4 90 90 120 P\n# xr yr zr\n0.1 0.2\n";
    EXPECT_THROW(readGve(tmpPath("bad.gve")), Error);
    std::ofstream(tmpPath("bad.csv")) << "h,k,l,tth,eta\n1,0,0,2,3\n";
    EXPECT_THROW(readPeaksCsv(tmpPath("bad.csv")), Error);
    std::ofstream(tmpPath("bad2.csv")) << "h,k,l,tth,eta,omega\n1.5,0,0,2,3,4\n";
    EXPECT_THROW(readPeaksCsv(tmpPath("bad2.csv")), Error);
    std::ofstream(tmpPath("bad3.csv")) << "h,k,l,tth,eta,omega\n1,0,0,nan,3,4\n";
    EXPECT_THROW(readPeaksCsv(tmpPath("bad3.csv")), Error);
  }
  EXPECT_THROW(readUbi(tmpPath("does_not_exist.ubi")), Error);
}

#include <grainlab/xrd/hdf5_formats.h>

TEST(XrdFormats, Hdf5SpotsAndGrains) {
  ScanOptions o;
  SimGrain g;
  g.U = randomOrientations(1, 3)[0];
  const auto spots = simulateScan({g}, quartzLattice(), SpaceGroup::P3221, o);
  ASSERT_FALSE(spots.empty());
  writeSpotsH5(tmpPath("spots.h5"), spots, o.wavelength);
  double lambda = 0;
  const auto back = readSpotsH5(tmpPath("spots.h5"), &lambda);
  ASSERT_EQ(back.size(), spots.size());
  EXPECT_DOUBLE_EQ(lambda, o.wavelength);
  EXPECT_NEAR(back[3].omega, spots[3].omega, 1e-12);
  EXPECT_EQ(back[3].hkl, spots[3].hkl);
  GrainStrainRecord rec;
  rec.id = 7;
  rec.fit = fitStrain(spotsToObservations(spots, 0, g.position, o), g.U, bMatrix(quartzLattice()));
  writeGrainStrainsH5(tmpPath("grains.h5"), {rec});
  EXPECT_TRUE(std::filesystem::exists(tmpPath("grains.h5")));
  EXPECT_THROW(readSpotsH5(tmpPath("a.ubi")), Error);
}
