#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "grainlab/core/error.h"
#include "grainlab/diagnose/column_model.h"
#include "synthetic.h"

using namespace grainlab::diagnose;

TEST(ColumnModel, LinearLawWithoutEffectsIsExact) {
  Recording t = synth::oedometerTemplate();
  ColumnModel cm(t);
  ModelState s = synth::baselineTruth(5e4, 1e6);  // e_h huge: linear
  Recording r = cm.run(s);
  const double chi = 6 * solidFraction(t) / std::numbers::pi, d = meanDiameter(t);
  for (std::size_t i = 0; i < r.load.rows(); ++i) {
    double e = r.load.at(i, "axial_strain");
    double expect = chi * 5e4 / d * e * (1 + e / 1e6);
    EXPECT_NEAR(r.load.at(i, "axial_stress") / expect, 1.0, 1e-6);
    EXPECT_NEAR(r.load.at(i, "bottom_force"), r.load.at(i, "top_force"), 1e-9 * r.load.at(i, "top_force"));
  }
}

TEST(ColumnModel, JanssenRatioMatchesClosedForm) {
  Recording t = synth::oedometerTemplate();
  ColumnModel cm(t);
  ModelState s = synth::baselineTruth(5e4, 1e6);
  s.effects = {"wall_friction"};
  s.params["mu_wall"] = 0.3;
  Recording r = cm.run(s);
  const double K = ColumnModel::jakyK(0.5);
  EXPECT_NEAR(K, 1 - std::sin(std::atan(0.5)), 1e-15);
  for (std::size_t i = 0; i < r.load.rows(); ++i) {
    double e = r.load.at(i, "axial_strain");
    double H = t.setup.height * (1 - e);
    double expect = ColumnModel::janssenRatio(0.3, K, H, t.setup.radius);
    EXPECT_NEAR(r.load.at(i, "bottom_force") / r.load.at(i, "top_force"), expect, 1e-9);
  }
}

TEST(ColumnModel, GravityAddsTheWeight) {
  Recording t = synth::oedometerTemplate();
  ColumnModel cm(t);
  ModelState s = synth::baselineTruth();
  s.effects = {"gravity"};
  s.params["g"] = 9.81;
  Recording r = cm.run(s);
  double rhoB = t.setup.density * solidFraction(t);
  for (std::size_t i = 0; i < r.load.rows(); ++i) {
    double H = t.setup.height;  // weight = ρ_b0 g H0 whatever the compression
    double diff = (r.load.at(i, "bottom_force") - r.load.at(i, "top_force")) / t.setup.area();
    EXPECT_NEAR(diff, rhoB * 9.81 * H, 1e-6 * rhoB * 9.81 * H);
  }
}

TEST(ColumnModel, ShorteningEqualsPlatenDisplacementAndProfileIsAffineWithoutFriction) {
  Recording t = synth::oedometerTemplate();
  ColumnModel cm(t);
  Recording r = cm.run(synth::baselineTruth());
  for (std::size_t k = 1; k < r.scans.size(); ++k) {
    double delta = r.scans[k].axialStrain * t.setup.height;
    for (std::size_t g = 0; g < r.scans[k].grains.size(); ++g) {
      double z0 = t.scans[0].grains[g].z;
      EXPECT_NEAR(r.scans[k].grains[g].z - z0, -delta * z0 / t.setup.height, 1e-6 * delta);
    }
  }
}

TEST(ColumnModel, HertzIsConcaveUpFromTheOrigin) {
  Recording t = synth::oedometerTemplate();
  ColumnModel cm(t);
  ModelState s = synth::baselineTruth(5e4, 1e6);
  s.effects = {"hertz_contact"};
  s.params["shear_modulus"] = 1e8;
  Recording r = cm.run(s);
  // σ ∝ e^{3/2}: doubling strain multiplies stress by 2^{1.5}
  double s1 = r.load.at(9, "axial_stress"), s2 = r.load.at(19, "axial_stress");
  EXPECT_NEAR(s2 / s1, std::pow(2.0, 1.5), 1e-3);
}

TEST(ColumnModel, RefusesTriaxialAndNonPositiveStiffness) {
  Recording t = synth::oedometerTemplate();
  t.setup.test = "triaxial";
  EXPECT_THROW(ColumnModel{t}, grainlab::Error);
  Recording t2 = synth::oedometerTemplate();
  ColumnModel cm(t2);
  ModelState s = synth::baselineTruth(-1.0);
  EXPECT_THROW(cm.run(s), grainlab::Error);
}
