// Tests of the grainlab-model/1 reader/writer (dem/model.h).
#include <gtest/gtest.h>

#include <filesystem>

#include "grainlab/core/error.h"
#include "grainlab/dem/model.h"

using namespace grainlab;
using namespace grainlab::dem;

namespace {
ErrorKind parseKind(const std::string& text, std::string* msg = nullptr) {
  try {
    parseModel(text, "m.toml");
  } catch (const Error& e) {
    if (msg) *msg = e.what();
    return e.kind();
  }
  return ErrorKind::Internal;
}
const std::string kHead = "format = \"grainlab-model/1\"\n";
}  // namespace

TEST(Model, Defaults) {
  Model m = parseModel(kHead, "m.toml");
  EXPECT_EQ(m.contactLaw(), "linear");
  EXPECT_DOUBLE_EQ(m.get("contact.normal_stiffness"), 1e5);
  EXPECT_DOUBLE_EQ(m.get("contact.stiffness_ratio"), 2.5);
  EXPECT_DOUBLE_EQ(m.get("contact.friction"), 0.5);
  EXPECT_DOUBLE_EQ(m.get("damping.local"), 0.7);
  EXPECT_DOUBLE_EQ(m.get("time.density_scaling"), 1.0);
  EXPECT_DOUBLE_EQ(m.get("time.safety"), 0.2);
  EXPECT_DOUBLE_EQ(m.get("effects.gravity.g"), 9.81);
  EXPECT_DOUBLE_EQ(m.get("effects.strength_size_effect.d_ref"), 0.7e-3);
  EXPECT_DOUBLE_EQ(m.get("effects.rolling_resistance.k_roll"), 1.0);
  for (const auto& e : modelEffectNames()) EXPECT_FALSE(m.effectEnabled(e)) << e;
  EXPECT_FALSE(m.usesContactModulus());
  EXPECT_FALSE(m.given("contact.friction"));
}

TEST(Model, FullDocumentExample) {
  const std::string text = kHead + R"(
[contact]
law = "linear"
contact_modulus = 1.0e8
stiffness_ratio = 2.5
friction = [0.2, 0.8]
[damping]
local = 0.7
[time]
density_scaling = 1000
safety = 0.2
[effects.wall_friction]
enabled = true
mu_wall = [0.0, 0.5]
[effects.platen_friction]
enabled = false
mu_platen = 0.0
[effects.rolling_resistance]
enabled = true
mu_roll = 0.1
k_roll = 1
[effects.viscous_damping]
enabled = false
beta = 0.0
[effects.gravity]
enabled = true
g = 9.81
[effects.strength_size_effect]
enabled = false
weibull_m = 5.0
d_ref = 0.7e-3
)";
  Model m = parseModel(text, "m.toml");
  EXPECT_TRUE(m.usesContactModulus());
  EXPECT_DOUBLE_EQ(m.get("contact.contact_modulus"), 1e8);
  EXPECT_TRUE(m.value("contact.friction").isRange);
  EXPECT_DOUBLE_EQ(m.value("contact.friction").lo, 0.2);
  EXPECT_DOUBLE_EQ(m.value("contact.friction").hi, 0.8);
  EXPECT_DOUBLE_EQ(m.get("contact.friction"), 0.5);
  EXPECT_TRUE(m.effectEnabled("wall_friction"));
  EXPECT_TRUE(m.effectEnabled("rolling_resistance"));
  EXPECT_TRUE(m.effectEnabled("gravity"));
  EXPECT_FALSE(m.effectEnabled("platen_friction"));
  EXPECT_DOUBLE_EQ(m.get("effects.rolling_resistance.mu_roll"), 0.1);
  EXPECT_DOUBLE_EQ(m.get("time.density_scaling"), 1000.0);
  auto ranges = m.rangeKeys();
  ASSERT_EQ(ranges.size(), 2u);
  EXPECT_EQ(ranges[0], "contact.friction");
  EXPECT_EQ(ranges[1], "effects.wall_friction.mu_wall");

  // writer round trip
  Model r = parseModel(formatModel(m), "round.toml");
  for (const auto& [k, v] : m.values()) {
    EXPECT_DOUBLE_EQ(r.value(k).value, v.value) << k;
    EXPECT_EQ(r.value(k).isRange, v.isRange) << k;
  }
  for (const auto& e : modelEffectNames()) EXPECT_EQ(r.effectEnabled(e), m.effectEnabled(e)) << e;
  EXPECT_TRUE(r.usesContactModulus());
}

TEST(Model, Extensions) {
  Model m = parseModel(kHead + "[contact]\nlaw = \"hertz\"\nshear_modulus = 2e10\npoisson = 0.3\n"
                               "[bond]\nnormal_stiffness = 7e14\ntensile_strength_mean = 475e6\n"
                               "[specimen]\ngrains = \"agglomerates\"\ntemplate = \"cubic\"\n"
                               "[time]\nstrain_rate = 5\n",
                       "m.toml");
  EXPECT_EQ(m.contactLaw(), "hertz");
  EXPECT_TRUE(m.effectEnabled("hertz_contact"));
  EXPECT_EQ(m.grains(), "agglomerates");
  EXPECT_EQ(m.agglomerateTemplate(), "cubic");
  EXPECT_DOUBLE_EQ(m.get("bond.tensile_strength_mean"), 475e6);
  EXPECT_DOUBLE_EQ(m.get("time.strain_rate"), 5.0);
  EXPECT_DOUBLE_EQ(m.get("contact.poisson"), 0.3);
}

TEST(Model, BadInputs) {
  std::string msg;
  EXPECT_EQ(parseKind("[contact]\nfriction = 0.5\n", &msg), ErrorKind::Format);  // no format
  EXPECT_NE(msg.find("format"), std::string::npos);
  EXPECT_EQ(parseKind("format = \"grainlab-model/9\"\n"), ErrorKind::Format);
  EXPECT_EQ(parseKind(kHead + "[contact]\nfricton = 0.5\n", &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("contact.fricton"), std::string::npos);
  EXPECT_EQ(parseKind(kHead + "[contacts]\nfriction = 0.5\n", &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("contacts"), std::string::npos);
  EXPECT_EQ(parseKind(kHead + "[effects.magnetism]\nenabled = true\n", &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("magnetism"), std::string::npos);
  EXPECT_EQ(parseKind(kHead + "[effects.wall_friction]\nmu = 0.2\n", &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("effects.wall_friction.mu"), std::string::npos);
  EXPECT_EQ(parseKind(kHead + "[effects.wall_friction]\nenabled = 1\n"), ErrorKind::Format);
  EXPECT_EQ(parseKind(kHead + "[contact]\nfriction = \"high\"\n"), ErrorKind::Format);
  EXPECT_EQ(parseKind(kHead + "[contact]\nfriction = -0.1\n", &msg), ErrorKind::Value);
  EXPECT_NE(msg.find("-0.1"), std::string::npos);
  EXPECT_EQ(parseKind(kHead + "[contact]\nfriction = nan\n"), ErrorKind::Value);
  EXPECT_EQ(parseKind(kHead + "[contact]\nfriction = [0.8, 0.2]\n", &msg), ErrorKind::Value);
  EXPECT_NE(msg.find("reversed"), std::string::npos);
  EXPECT_EQ(parseKind(kHead + "[contact]\nfriction = [0.1, 0.2, 0.3]\n"), ErrorKind::Format);
  EXPECT_EQ(parseKind(kHead + "[contact]\nlaw = \"plastic\"\n"), ErrorKind::Value);
  EXPECT_EQ(parseKind(kHead + "[contact]\nnormal_stiffness = 1e5\ncontact_modulus = 1e8\n"), ErrorKind::Value);
  EXPECT_EQ(parseKind(kHead + "[damping]\nlocal = 1.5\n"), ErrorKind::Value);
  EXPECT_EQ(parseKind(kHead + "[time]\nsafety = 0\n"), ErrorKind::Value);
  EXPECT_EQ(parseKind(kHead + "[contact\nfriction = 0.5\n", &msg), ErrorKind::Format);  // TOML syntax
  EXPECT_NE(msg.find("line"), std::string::npos);
  EXPECT_EQ(parseKind(kHead + "contact = 3\n"), ErrorKind::Format);
  EXPECT_EQ(parseKind(kHead + "friction = 0.5\n"), ErrorKind::Format);
  EXPECT_THROW(readModel("/nonexistent/model.toml"), Error);
  Model m;
  EXPECT_THROW(m.set("contact.nothing", 1.0), Error);
  EXPECT_THROW(m.get("contact.nothing"), Error);
  EXPECT_THROW(m.enableEffect("magnetism"), Error);
}

// fuzz/fuzz_model_toml found that toml++ 3.x reaches TOML_UNREACHABLE for U+FCD6..U+FEFE outside
// strings ("f\uFEBF B"): parseModel refuses them first with a Format error naming line and column.
TEST(Model, RefusesCodePointsThatBreakTheTomlLibrary) {
  for (const char* text : {"f\xEF\xBA\xBF" "B", "format = \"grainlab-model/1\"\n[contact]\n x\xEF\xB3\x96 = 1\n",
                           "[effects.wall_friction]\n88\xC8\xBF" "88enabled = true\n", "# caf\xC3\xA9\n"}) {
    try {
      grainlab::dem::parseModel(text, "fuzz.toml");
      FAIL() << "accepted";
    } catch (const grainlab::Error& e) {
      EXPECT_EQ(e.kind(), grainlab::ErrorKind::Format);
      EXPECT_NE(std::string(e.what()).find("fuzz.toml"), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("U+"), std::string::npos) << e.what();
    }
  }
  // outside the range the text goes to toml++ as before (U+FEFF in a comment is fine)
  EXPECT_NO_THROW(grainlab::dem::parseModel("format = \"grainlab-model/1\"\n# \xEF\xBB\xBF\n", "ok.toml"));
}
