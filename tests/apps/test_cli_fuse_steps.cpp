// `grainlab fuse forces` with several load steps (repeated --grains/--contacts/--loads/--out): the
// joint estimate (fusion::solveLoadSteps) from the command line, and its input checks.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_util.h"
#include "grainlab/core/csv.h"

using namespace grainlab;
using grainlab::testing::freshDir;
using grainlab::testing::runGrainlab;
namespace fs = std::filesystem;

namespace {
std::string stepArgs(const fs::path& in, const fs::path& out) {
  return " --grains " + (in / "grains.csv").string() + " --contacts " + (in / "contacts.csv").string() + " --loads " +
         (in / "loads.csv").string() + " --out " + out.string();
}
}  // namespace

// Two load steps of the same 2×2×2 DEM specimen (platen strain 2e-4 and 3e-4, the same grains in the
// same order): both force tables written, each with one row per contact, the fitted load ratio printed.
TEST(CliFuseSteps, TwoLoadStepsJointly) {
  const fs::path d = freshDir("fuse_steps");
  for (const char* s : {"2e-4", "3e-4"}) {
    const auto r = runGrainlab(std::string("--quiet fuse synth --n 2 --noise 2e6 --platen-strain ") + s + " --out " +
                               (d / (std::string("step_") + s)).string());
    ASSERT_EQ(r.code, 0) << r.output;
  }
  const fs::path a = d / "step_2e-4", b = d / "step_3e-4";
  const auto r = runGrainlab("fuse forces --solver dense" + stepArgs(a, d / "f1.csv") + stepArgs(b, d / "f2.csv") +
                             " --vtp " + (d / "n1.vtp").string() + " --vtp " + (d / "n2.vtp").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("2 load steps solved jointly"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("load ratio kappa"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("shared contacts 1.000"), std::string::npos) << r.output;  // same contact set
  for (const char* f : {"f1.csv", "f2.csv", "n1.vtp", "n2.vtp"}) EXPECT_TRUE(fs::exists(d / f)) << f;
  const Table contacts = readCsv((a / "contacts.csv").string());
  const Table f1 = readCsv((d / "f1.csv").string()), f2 = readCsv((d / "f2.csv").string());
  EXPECT_EQ(f1.rows(), contacts.rows());
  EXPECT_EQ(f2.rows(), contacts.rows());
  // The single-step call is unchanged (same flags, one output).
  const auto one = runGrainlab("--quiet fuse forces" + stepArgs(a, d / "single.csv"));
  ASSERT_EQ(one.code, 0) << one.output;
  EXPECT_EQ(readCsv((d / "single.csv").string()).rows(), contacts.rows());
  // The chain smoother and the guard switch are accepted.
  const auto ch = runGrainlab("--quiet fuse forces --joint chain --no-guard" + stepArgs(a, d / "c1.csv") + stepArgs(b, d / "c2.csv"));
  EXPECT_EQ(ch.code, 0) << ch.output;
  // Mismatched counts: one clear error naming the flag, no output written.
  const auto bad = runGrainlab("fuse forces" + stepArgs(a, d / "x1.csv") + " --grains " + (b / "grains.csv").string() +
                               " --contacts " + (b / "contacts.csv").string());
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("--out"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(d / "x1.csv"));
  fs::remove_all(d);
}
