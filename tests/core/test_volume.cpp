#include <gtest/gtest.h>

#include "grainlab/core/volume.h"

using namespace grainlab;

TEST(Volume, XFastestIndexingAndGeometry) {
  Volume<float> v(4, 3, 2, 0.5e-6, Vec3(1, 2, 3));
  EXPECT_EQ(v.size(), 24u);
  EXPECT_EQ(v.index(1, 0, 0), 1u);
  EXPECT_EQ(v.index(0, 1, 0), 4u);
  EXPECT_EQ(v.index(0, 0, 1), 12u);
  v(3, 2, 1) = 7.f;
  EXPECT_EQ(v[23], 7.f);
  Vec3 p = v.position(2, 1, 1);
  EXPECT_DOUBLE_EQ(p.x(), 1 + 1e-6);
  EXPECT_DOUBLE_EQ(p.z(), 3 + 0.5e-6);
  Aabb b = v.bounds();
  EXPECT_NEAR(b.extent().x(), 2e-6, 1e-14);
  EXPECT_TRUE(v.inside(3, 2, 1));
  EXPECT_FALSE(v.inside(4, 0, 0));
  auto l = v.like<int>(1);
  EXPECT_TRUE(l.sameGeometry(v));
  EXPECT_EQ(l(0, 0, 0), 1);
}

TEST(Volume, RejectsBadSizes) {
  EXPECT_THROW(Volume<float>(-1, 2, 2), Error);
  EXPECT_THROW(Volume<float>(2, 2, 2, 0.0), Error);
  try {
    Volume<float> huge(100000, 100000, 100000, 1.0, Vec3::Zero(), 0.f, 1ull << 30);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Resource);
  }
  EXPECT_NO_THROW(Volume<std::uint8_t>(0, 0, 0));
}

TEST(Aabb, ExpandContainsIntersects) {
  Aabb a;
  EXPECT_TRUE(a.empty());
  a.expand(Vec3(0, 0, 0), 1.0);
  EXPECT_FALSE(a.empty());
  EXPECT_DOUBLE_EQ(a.volume(), 8.0);
  EXPECT_TRUE(a.contains(Vec3(0.5, -0.5, 0.9)));
  EXPECT_FALSE(a.contains(Vec3(1.5, 0, 0)));
  EXPECT_TRUE(a.intersects(Aabb(Vec3(0.9, 0.9, 0.9), Vec3(2, 2, 2))));
  EXPECT_FALSE(a.intersects(Aabb(Vec3(1.1, 0, 0), Vec3(2, 2, 2))));
}
