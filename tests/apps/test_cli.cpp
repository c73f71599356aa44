// CLI contract tests: --version/--help, error lines and exit codes, and the `xrd fit` contract
// (flags, peaks.csv columns, out.json keys) end to end through the real executable.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "cli_util.h"
#include "grainlab/core/atomic_file.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/json.h"

using namespace grainlab;
using grainlab::testing::runGrainlab;
namespace fs = std::filesystem;

TEST(Cli, VersionAndHelp) {
  auto v = runGrainlab("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.output.find("grainlab 0."), std::string::npos);
  auto h = runGrainlab("--help");
  EXPECT_EQ(h.code, 0);
  for (const char* sub : {"demo", "report", "xrd"}) EXPECT_NE(h.output.find(sub), std::string::npos) << sub;
  auto none = runGrainlab("");
  EXPECT_EQ(none.code, 2);
  auto bad = runGrainlab("no-such-command");
  EXPECT_EQ(bad.code, 2);
}

TEST(Cli, ReportOnMissingFolderIsOneIoError) {
  auto r = runGrainlab("report /nonexistent/run");
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.output.find("io error"), std::string::npos);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(Cli, XrdFitContractRecoversSimulatedStrain) {
  auto dir = grainlab::testing::freshDir("xrdfit");
  // one grain, known orientation and (tension-positive) strain
  const double e[6] = {4e-4, -2e-4, -6e-4, 1e-4, -5e-5, 2e-4};
  writeTextFileAtomic((dir / "grains.csv").string(),
                      "id,phi1,Phi,phi2,exx,eyy,ezz,exy,exz,eyz\n"
                      "1,21.5,40.2,77.0," +
                          std::to_string(e[0]) + "," + std::to_string(e[1]) + "," + std::to_string(e[2]) + "," +
                          std::to_string(e[3]) + "," + std::to_string(e[4]) + "," + std::to_string(e[5]) + "\n");
  auto sim = runGrainlab("xrd simulate --grains " + (dir / "grains.csv").string() + " --out " +
                         (dir / "spots.csv").string() + " --wavelength 0.15358 --lattice 4.916,4.916,5.4054,90,90,120");
  ASSERT_EQ(sim.code, 0) << sim.output;
  Table spots = readCsv((dir / "spots.csv").string());
  spots.requireColumns({"h", "k", "l", "tth", "eta", "omega"}, "spots.csv");
  ASSERT_GE(spots.rows(), 6u);
  // peaks.csv with exactly the contract's columns
  Table peaks({"h", "k", "l", "tth", "eta", "omega"});
  for (std::size_t r = 0; r < spots.rows(); ++r)
    peaks.addRow({spots.at(r, "h"), spots.at(r, "k"), spots.at(r, "l"), spots.at(r, "tth"), spots.at(r, "eta"),
                  spots.at(r, "omega")});
  writeCsv((dir / "peaks.csv").string(), peaks);
  std::string common = "xrd fit --peaks " + (dir / "peaks.csv").string() +
                       " --wavelength 0.15358 --lattice 4.916,4.916,5.4054,90,90,120 --euler 21.5,40.2,77.0";
  auto fit = runGrainlab(common + " --json " + (dir / "out.json").string());
  ASSERT_EQ(fit.code, 0) << fit.output;
  Json j = readJsonFile((dir / "out.json").string());
  ASSERT_TRUE(j.contains("strain_sample"));
  ASSERT_TRUE(j.contains("strain_covariance"));
  ASSERT_TRUE(j.contains("n_used"));
  EXPECT_EQ(j["strain_covariance"].size(), 6u);
  EXPECT_EQ(j["n_used"].get<int>(), static_cast<int>(peaks.rows()));
  // default: geotechnical, compression positive -> the negative of the tension-positive truth
  for (int c = 0; c < 6; ++c) EXPECT_NEAR(j["strain_sample"][c].get<double>(), -e[c], 2e-5) << c;
  auto fit2 = runGrainlab(common + " --sign tension-positive --json " + (dir / "out2.json").string());
  ASSERT_EQ(fit2.code, 0) << fit2.output;
  Json j2 = readJsonFile((dir / "out2.json").string());
  for (int c = 0; c < 6; ++c) EXPECT_NEAR(j2["strain_sample"][c].get<double>(), e[c], 2e-5) << c;
  // too few peaks: one clear error, no output file
  Table few({"h", "k", "l", "tth", "eta", "omega"});
  for (std::size_t r = 0; r < 4; ++r) few.addRow({peaks.at(r, "h"), peaks.at(r, "k"), peaks.at(r, "l"), peaks.at(r, "tth"), peaks.at(r, "eta"), peaks.at(r, "omega")});
  writeCsv((dir / "few.csv").string(), few);
  auto bad = runGrainlab("xrd fit --peaks " + (dir / "few.csv").string() +
                         " --wavelength 0.15358 --lattice 4.916,4.916,5.4054,90,90,120 --euler 21.5,40.2,77.0 --json " +
                         (dir / "bad.json").string());
  EXPECT_NE(bad.code, 0);
  EXPECT_FALSE(fs::exists(dir / "bad.json"));
}
