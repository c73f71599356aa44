#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "grainlab/core/params.h"
#include "grainlab/core/error.h"
#include "grainlab/core/units.h"

using namespace grainlab;

TEST(Params, DeclaredOnceValidatedOnSet) {
  ParamSet p({{"mu_wall", "", 0.0, 0.0, 2.0, "wall friction"}, {"kn", "N/m", 1e5, 1.0, 1e12, "stiffness"}},
             "wall_friction");
  EXPECT_DOUBLE_EQ(p.get("kn"), 1e5);
  p.set("mu_wall", 0.3);
  EXPECT_DOUBLE_EQ(p["mu_wall"], 0.3);
  EXPECT_THROW(p.set("mu_wall", -0.1), Error);
  EXPECT_THROW(p.set("mu_wall", std::nan("")), Error);
  EXPECT_THROW(p.set("nope", 1.0), Error);
  EXPECT_THROW(p.get("nope"), Error);
  try {
    p.set("mu_wall", 5.0, "model.toml");
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "wall_friction.mu_wall");
    EXPECT_EQ(e.file(), "model.toml");
  }
  EXPECT_EQ(p.items().size(), 2u);
  EXPECT_NE(p.markdown().find("| mu_wall |"), std::string::npos);
}

TEST(Units, ParseQuantities) {
  EXPECT_DOUBLE_EQ(units::parseQuantity("12.5um", units::m, "voxel"), 12.5e-6);
  EXPECT_DOUBLE_EQ(units::parseQuantity("0.7 mm", units::m, "d"), 0.7e-3);
  EXPECT_DOUBLE_EQ(units::parseQuantity("150MPa", units::Pa, "s"), 150e6);
  EXPECT_DOUBLE_EQ(units::parseQuantity("3", units::um, "voxel"), 3e-6);
  EXPECT_THROW(units::parseQuantity("abc", 1.0, "x"), Error);
  EXPECT_THROW(units::parseQuantity("3 furlongs", 1.0, "x"), Error);
  EXPECT_THROW(units::parseQuantity("nan", 1.0, "x"), Error);
}
