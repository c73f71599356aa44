// The plug-in registry: names (read by diagnose/ and the model file), declared parameters, errors.
#include <gtest/gtest.h>

#include "dem_test_util.h"

using namespace demtest;

TEST(Registry, NamesMatchModelFile) {
  const auto& reg = Registry::instance();
  for (const char* e : {"wall_friction", "platen_friction", "rolling_resistance", "viscous_damping", "gravity",
                        "strength_size_effect"})
    EXPECT_TRUE(reg.has(PluginKind::Effect, e)) << e;
  EXPECT_TRUE(reg.has(PluginKind::ContactLaw, "linear"));
  EXPECT_TRUE(reg.has(PluginKind::ContactLaw, "hertz"));
  EXPECT_TRUE(reg.has(PluginKind::BondLaw, "parallel_bond"));
  EXPECT_TRUE(reg.defaults(PluginKind::Effect, "wall_friction").has("mu_wall"));
  EXPECT_TRUE(reg.defaults(PluginKind::Effect, "platen_friction").has("mu_platen"));
  auto rr = reg.defaults(PluginKind::Effect, "rolling_resistance");
  EXPECT_TRUE(rr.has("mu_roll") && rr.has("k_roll"));
  EXPECT_TRUE(reg.defaults(PluginKind::Effect, "viscous_damping").has("beta"));
  EXPECT_DOUBLE_EQ(reg.defaults(PluginKind::Effect, "gravity")["g"], 9.81);
  auto se = reg.defaults(PluginKind::Effect, "strength_size_effect");
  EXPECT_DOUBLE_EQ(se["weibull_m"], 5.0);
  EXPECT_DOUBLE_EQ(se["d_ref"], 0.7e-3);
}

TEST(Registry, EveryEntryCreatesItsPlugin) {
  const auto& reg = Registry::instance();
  for (const auto& e : reg.entries()) {
    ParamSet p = e.declare();
    EXPECT_FALSE(p.specs().empty()) << e.name;
    EXPECT_FALSE(e.doc.empty()) << e.name;
    switch (e.kind) {
      case PluginKind::ContactLaw: EXPECT_EQ(reg.makeContactLaw(e.name, p)->name(), e.name); break;
      case PluginKind::BondLaw: EXPECT_EQ(reg.makeBondLaw(e.name, p)->name(), e.name); break;
      case PluginKind::Effect: {
        auto eff = reg.makeEffect(e.name, p, false);
        EXPECT_EQ(eff->name(), e.name);
        EXPECT_FALSE(eff->enabled());
        break;
      }
    }
  }
  EXPECT_EQ(reg.entries(PluginKind::Effect).size(), 7u);  // + membrane_pressure
}

TEST(Registry, UnknownNamesAndBadValues) {
  const auto& reg = Registry::instance();
  try {
    reg.makeEffect("magic", ParamSet{});
    FAIL();
  } catch (const grainlab::Error& e) {
    EXPECT_NE(std::string(e.what()).find("rolling_resistance"), std::string::npos);  // lists known names
  }
  ParamSet p = reg.defaults(PluginKind::ContactLaw, "linear");
  EXPECT_THROW(p.set("friction", -1.0), grainlab::Error);
  EXPECT_THROW(p.set("no_such", 1.0), grainlab::Error);
}
