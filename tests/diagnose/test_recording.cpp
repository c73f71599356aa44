#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "grainlab/core/error.h"
#include "grainlab/diagnose/recording.h"
#include "synthetic.h"

using namespace grainlab::diagnose;
namespace fs = std::filesystem;

TEST(Recording, ReadsThePublicDevelopmentCase) {
  std::string dir = std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public";
  if (!fs::exists(dir + "/experiment.json")) GTEST_SKIP() << "shared P1 recording absent: " << dir;
  Recording r = readRecording(dir);
  EXPECT_EQ(r.setup.test, "oedometer");
  EXPECT_EQ(r.scans.size(), 5u);
  EXPECT_EQ(r.scans[0].grains.size(), 200u);
  EXPECT_TRUE(r.scans[1].hasOrientation);
  EXPECT_NEAR(r.setup.radius, 0.00216, 1e-12);
  EXPECT_GT(solidFraction(r), 0.3);
  EXPECT_LT(solidFraction(r), 0.75);
}

TEST(Recording, WriteReadRoundTripAndClearErrors) {
  fs::path dir = fs::temp_directory_path() / "grainlab_diag_rec_test";
  fs::remove_all(dir);
  Recording t = synth::makeRecording(synth::withoutOverlaps(synth::oedometerTemplate(50, 20)), synth::baselineTruth(), 0.0);
  writeRecording(t, dir.string());
  Recording back = readRecording(dir.string());
  EXPECT_EQ(back.scans.size(), t.scans.size());
  EXPECT_EQ(back.load.rows(), t.load.rows());
  EXPECT_NEAR(back.scans[2].grains[7].z, t.scans[2].grains[7].z, 1e-12);
  // duplicate grain id
  {
    std::ofstream f(dir / "scan_001.csv");
    f << "id,x,y,z,radius\n1,0,0,0.001,0.0003\n1,0,0,0.002,0.0003\n";
  }
  try {
    readRecording(dir.string());
    FAIL();
  } catch (const grainlab::Error& e) {
    EXPECT_NE(std::string(e.what()).find("duplicate"), std::string::npos);
  }
  EXPECT_THROW(readRecording((dir / "nope").string()), grainlab::Error);
  fs::remove_all(dir);
}
