// Wall geometry: planes, discs, rectangles, cylinder (inside contact).
#include <gtest/gtest.h>

#include "dem_test_util.h"

using namespace demtest;

TEST(Walls, PlaneDistance) {
  Wall w = Wall::plane("p", {0, 0, 1}, {0, 0, 1});
  double ov; Vec3 n, c;
  ASSERT_TRUE(w.distance({0.3, 0, 1.5}, 0.6, 0, ov, n, c));
  EXPECT_NEAR(ov, 0.1, 1e-12);
  EXPECT_EQ(n, Vec3(0, 0, 1));
  EXPECT_NEAR((c - Vec3(0.3, 0, 1)).norm(), 0, 1e-12);
  EXPECT_FALSE(w.distance({0, 0, 2}, 0.5, 0.1, ov, n, c));
  EXPECT_TRUE(w.distance({0, 0, 2}, 0.5, 0.6, ov, n, c));  // within margin
}

TEST(Walls, DiscFaceAndRim) {
  Wall w = Wall::disc("d", {0, 0, 0}, {0, 0, 1}, 1.0);
  double ov; Vec3 n, c;
  ASSERT_TRUE(w.distance({0.5, 0, -0.2}, 0.3, 0, ov, n, c));  // two-sided, below
  EXPECT_NEAR(ov, 0.1, 1e-12);
  EXPECT_NEAR(n.z(), -1, 1e-12);
  ASSERT_TRUE(w.distance({1.2, 0, 0.1}, 0.3, 0, ov, n, c));  // rim
  EXPECT_NEAR(ov, 0.3 - std::hypot(0.2, 0.1), 1e-12);
  EXPECT_FALSE(w.distance({2, 0, 0}, 0.3, 0, ov, n, c));
}

TEST(Walls, RectangleEdges) {
  Wall w = Wall::rectangle("r", {0, 0, 0}, {0, 0, 1}, {1, 0, 0}, 1.0, 0.5);
  double ov; Vec3 n, c;
  ASSERT_TRUE(w.distance({0.9, 0.4, 0.1}, 0.2, 0, ov, n, c));
  EXPECT_NEAR(ov, 0.1, 1e-12);
  EXPECT_FALSE(w.distance({0.0, 0.8, 0.0}, 0.2, 0, ov, n, c));
  ASSERT_TRUE(w.distance({0.0, 0.6, 0.0}, 0.2, 0, ov, n, c));
  EXPECT_NEAR(ov, 0.1, 1e-12);
  EXPECT_NEAR(n.y(), 1, 1e-12);
}

TEST(Walls, CylinderInsideContact) {
  Wall w = Wall::cylinder("mold", {0, 0, 0}, {0, 0, 1}, 1.0, 0, 2);
  double ov; Vec3 n, c;
  ASSERT_TRUE(w.distance({0.8, 0, 1}, 0.3, 0, ov, n, c));
  EXPECT_NEAR(ov, 0.1, 1e-12);
  EXPECT_NEAR(n.x(), -1, 1e-12);  // points inward, towards the sphere
  EXPECT_NEAR(c.x(), 1.0, 1e-12);
  EXPECT_FALSE(w.distance({0.5, 0, 1}, 0.3, 0, ov, n, c));
  EXPECT_FALSE(w.distance({0.8, 0, 3}, 0.3, 0, ov, n, c));  // outside the axial range
  EXPECT_NEAR(w.servoArea(), 2 * std::numbers::pi * 2, 1e-12);
}

TEST(Walls, ValidationNamesTheWall) {
  Wall w = Wall::disc("platen_top", {0, 0, 0}, {0, 0, 1}, -1.0);
  try {
    w.validate();
    FAIL();
  } catch (const grainlab::Error& e) {
    EXPECT_NE(std::string(e.what()).find("platen_top"), std::string::npos);
  }
  Wall p = Wall::plane("servo", {0, 0, 0}, {0, 0, 1});
  p.servo.enabled = true;
  EXPECT_THROW(p.validate(), grainlab::Error);  // plane servo needs an area
}

TEST(Walls, MovingWallCompressesSphere) {
  Scene s;
  SphereSpec p = sphere({0, 0, 0}, 1e-3, 2650);
  p.fixed = FixAll;
  s.addSphere(p);
  Wall top = Wall::plane("top", {0, 0, 1e-3}, {0, 0, -1}, WallRole::Platen);
  top.velocity = Vec3(0, 0, -1e-3);
  s.addWall(top);
  Simulation sim(std::move(s), linearLaw(1e5, 4e4, 0.5), opts(1e-6));
  sim.run(101);
  // walls move in "predict", before the force evaluation: overlap = 101 steps × 1e-9 m
  EXPECT_NEAR(sim.wallForces()[0].normalForce, 1e5 * 101e-9, 1e-9);
  EXPECT_NEAR(sim.wallForces()[0].force.z(), 1e5 * 101e-9, 1e-9);  // the sphere pushes the platen up  // the sphere pushes the platen up
}
