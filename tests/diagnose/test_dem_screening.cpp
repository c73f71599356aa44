// DEM screening (diagnosis.h): candidates the screening model cannot test (rolling resistance: its
// signature is in grain rotations) are probed, fitted and selected with the high-fidelity model. A
// fast stand-in for the DEM: the column model plus a closed-form rotation field that rolling
// resistance damps, so that the stage's logic (probe batch, stiffness rescale, joint LM fit, ΔBIC,
// held-out from reused runs, DEM-only path for tests the column model cannot run) is checked in ms.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grainlab/diagnose/column_model.h"
#include "grainlab/diagnose/diagnosis.h"
#include "grainlab/diagnose/model_file.h"
#include "synthetic.h"

using namespace grainlab::diagnose;

namespace {

/// Column model + rotations θ_i = 0.4 ε (0.5 + z0/H) / (1 + 4 μ_roll) about x (rolling resistance
/// damps them); `expensive` makes diagnose treat it as the DEM.
class RotatingColumn final : public Simulator {
 public:
  RotatingColumn(const Recording& rec, bool expensive) : mCol(rec), mExpensive(expensive), mH(rec.setup.height) {}
  std::string name() const override { return "stand-in DEM (column + rotation field)"; }
  bool expensive() const override { return mExpensive; }
  std::set<std::string> predicts() const override {
    auto p = mCol.predicts();
    p.insert("rotation_mean");
    p.insert("rotation_by_height");
    return p;
  }
  std::set<std::string> supportsEffects() const override {
    auto s = mCol.supportsEffects();
    s.insert("rolling_resistance");
    return s;
  }
  std::map<std::string, ParamRange> baselineParameters() const override { return mCol.baselineParameters(); }
  Recording run(const ModelState& st) const override {
    Recording r = mCol.run(st);
    const double mr = st.effects.count("rolling_resistance") && st.params.count("mu_roll") ? st.params.at("mu_roll") : 0.0;
    const Scan& s0 = r.scans.front();
    for (auto& s : r.scans) {
      s.hasOrientation = true;
      for (std::size_t i = 0; i < s.grains.size(); ++i) {
        const double th = 0.4 * s.axialStrain * (0.5 + s0.grains[i].z / mH) / (1 + 4 * mr);
        s.grains[i].qw = std::cos(0.5 * th), s.grains[i].qx = std::sin(0.5 * th), s.grains[i].qy = 0, s.grains[i].qz = 0;
      }
    }
    return r;
  }

 private:
  ColumnModel mCol;
  bool mExpensive;
  double mH;
};

Recording recordingWith(const Recording& t, const ModelState& truth, unsigned seed) {
  RotatingColumn fake(t, false);
  Recording r = fake.run(truth);
  r.dir.clear();
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  for (const char* c : {"top_force", "bottom_force", "axial_stress", "lateral_stress"})
    for (double& v : r.load.col(c)) v *= 1 + 0.01 * n(rng);
  for (std::size_t k = 1; k < r.scans.size(); ++k)
    for (auto& g : r.scans[k].grains) {  // 1 % noise on the rotation angle
      const double th = 2 * std::acos(std::clamp(g.qw, -1.0, 1.0)) * (1 + 0.01 * n(rng));
      g.qw = std::cos(0.5 * th), g.qx = std::sin(0.5 * th);
    }
  return r;
}

DiagnoseOptions fast() {
  DiagnoseOptions o;
  o.threads = 2;
  o.budgetMinutes = 2;
  o.maxFitEvaluations = 250;
  o.refineIterations = 3;
  o.demScreenIterations = 3;
  return o;
}

}  // namespace

TEST(DemScreening, RollingResistanceNotTestableByColumnIsNamedByTheSecondModel) {
  Recording t = synth::oedometerTemplate();
  ModelState truth = synth::baselineTruth();
  truth.effects = {"rolling_resistance"};
  truth.params["mu_roll"] = 0.3;
  truth.params["k_roll"] = 1.0;
  Recording rec = recordingWith(t, truth, 3);
  ColumnModel col(rec);
  RotatingColumn hf(rec, true);
  Diagnosis d = diagnose(rec, col, baselineModel(), fast(), &hf);
  ASSERT_EQ(d.missing.size(), 1u) << d.summary;
  EXPECT_EQ(d.missing[0].name, "rolling_resistance");
  EXPECT_NEAR(d.missing[0].parameters.at("mu_roll"), 0.3, 0.2 * 0.3) << d.missing[0].selection;
  EXPECT_NE(d.missing[0].selection.find("DEM screening"), std::string::npos);
  EXPECT_NE(d.missing[0].selection.find("ΔBIC"), std::string::npos);
  EXPECT_GT(d.missing[0].misfitBefore / d.missing[0].misfitAfter, 3.0);
  // the column screening marked it not testable; the ranking now carries the DEM screening's verdict
  bool ranked = false;
  for (const auto& r : d.ranking)
    if (r.name == "rolling_resistance") ranked = r.testable && r.kept;
  EXPECT_TRUE(ranked);
}

TEST(DemScreening, ControlWithRotationsGivesEmptyList) {
  Recording t = synth::oedometerTemplate();
  Recording rec = recordingWith(t, synth::baselineTruth(2e4, 0.08), 5);
  ColumnModel col(rec);
  RotatingColumn hf(rec, true);
  Diagnosis d = diagnose(rec, col, baselineModel(), fast(), &hf);
  EXPECT_TRUE(d.missing.empty()) << d.summary;
  EXPECT_TRUE(d.refinement.completed) << d.refinement.note;
}

TEST(DemScreening, ExpensiveModelAloneSkipsNelderMeadAndScreensEveryCandidate) {
  Recording t = synth::oedometerTemplate();
  ModelState truth = synth::baselineTruth();
  truth.effects = {"rolling_resistance"};
  truth.params["mu_roll"] = 0.5;
  truth.params["k_roll"] = 1.0;
  Recording rec = recordingWith(t, truth, 9);
  RotatingColumn hf(rec, true);
  Diagnosis d = diagnose(rec, hf, baselineModel(), fast());
  ASSERT_EQ(d.missing.size(), 1u) << d.summary;
  EXPECT_EQ(d.missing[0].name, "rolling_resistance");
  EXPECT_NEAR(d.missing[0].parameters.at("mu_roll"), 0.5, 0.2 * 0.5);
  EXPECT_TRUE(d.refinement.attempted);
  EXPECT_FALSE(d.ranking.empty());
  for (const auto& r : d.ranking)  // wall friction etc. were screened by the same model
    if (r.name == "wall_friction") {
      EXPECT_TRUE(r.testable);
    }
  EXPECT_LT(d.simulations, 200);  // LM + probes, not hundreds of Nelder–Mead runs
}

TEST(ModelFile, MembraneKeysAreNotFitted) {
  UserModel m = parseModelToml("format = \"grainlab-model/1\"\n[contact]\nfriction = 0.4\n[membrane]\nbond_kn = 6000\n", "m.toml");
  EXPECT_EQ(m.state.params.count("bond_kn"), 0u);
  EXPECT_EQ(m.fixed.count("bond_kn"), 0u);
  EXPECT_DOUBLE_EQ(m.state.params.at("friction"), 0.4);
}
