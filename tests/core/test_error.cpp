#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "grainlab/core/error.h"

using namespace grainlab;

TEST(Error, MessageNamesFileFieldValueAndExpectation) {
  try {
    throwValue("a.csv", "radius", "-1", "negative radius", "> 0");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Value);
    EXPECT_EQ(e.file(), "a.csv");
    EXPECT_EQ(e.field(), "radius");
    EXPECT_EQ(e.value(), "-1");
    EXPECT_STREQ(e.what(), "value error: a.csv: field 'radius' = '-1': negative radius; expected > 0");
    EXPECT_EQ(e.exitCode(), 5);
  }
}

TEST(Error, RequireFiniteAndRange) {
  EXPECT_NO_THROW(requireInRange(0.5, 0.0, 1.0, "mu"));
  EXPECT_THROW(requireInRange(1.5, 0.0, 1.0, "mu"), Error);
  EXPECT_THROW(requireFinite(std::nan(""), "x"), Error);
  EXPECT_THROW(requireInRange(INFINITY, 0.0, 1e300, "x"), Error);
}
