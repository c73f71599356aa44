// Tests for grainlab/imaging/motion_bound.h: the Cramer-Rao bound of a grain's rigid motion.
#include <gtest/gtest.h>

#include <cmath>

#include "grainlab/core/error.h"
#include "grainlab/imaging/motion_bound.h"

using namespace grainlab;
using namespace grainlab::imaging;

TEST(MotionBound, SphereTranslationMatchesClosedForm) {
  // sphere of radius R: int_S n n^T dA = (4 pi R^2 / 3) I, so var(t_i) = 2 / F with
  // F = C^2 / (2 sqrt(pi) sigmaE sigmaN^2) * 4 pi R^2 / 3
  const double pi = 3.14159265358979323846, R = 12, C = 1.0, sn = 0.2, se = 0.85;
  const auto cov = ellipsoidMotionBound(Vec3(R, R, R), C, sn, se);
  const double F = C * C / (2 * std::sqrt(pi) * se * sn * sn) * 4 * pi * R * R / 3;
  for (int i = 3; i < 6; ++i) EXPECT_NEAR(cov(i, i), 2.0 / F, 1e-3 * 2.0 / F);
  EXPECT_NEAR(cov(3, 4), 0.0, 1e-6 * 2.0 / F);
  // a sphere carries no rotation information
  EXPECT_GT(cov(0, 0), 1e6);
}

TEST(MotionBound, ScalesWithNoiseSizeAndAnisotropy) {
  const Vec3 ax(18, 15, 12.5);
  const auto a = ellipsoidMotionBound(ax, 1.0, 0.2, 0.85);
  const auto noisier = ellipsoidMotionBound(ax, 1.0, 0.4, 0.85);
  const auto bigger = ellipsoidMotionBound(2.0 * ax, 1.0, 0.2, 0.85);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(noisier(i, i) / a(i, i), 4.0, 1e-6);                  // sigma linear in the noise
    EXPECT_NEAR(bigger(i, i) / a(i, i), i < 3 ? 1.0 / 16 : 0.25, 1e-6);  // rotation ~ R^-2, translation ~ R^-1
  }
  // the rotation about the longest axis (b vs c) is the least determined of the three... unless b/c
  // exceeds a/b; here a/b = 1.2 and b/c = 1.2: about the middle axis it is the best determined
  EXPECT_LT(a(1, 1), a(0, 0));
  EXPECT_LT(a(1, 1), a(2, 2));
  // a more anisotropic grain is better determined
  const auto elongated = ellipsoidMotionBound(Vec3(22, 15, 10), 1.0, 0.2, 0.85);
  EXPECT_LT(elongated(0, 0), a(0, 0));
  // r = 10, ratios 1.15 / 1.15 at SNR 5, PSF 0.8: about 1.1 degrees per axis (docs/imaging.md)
  const double c = 10 / std::cbrt(1.15 * 1.15 * 1.15);
  const auto small = ellipsoidMotionBound(Vec3(c * 1.15 * 1.15, c * 1.15, c), 1.0, 0.2, std::sqrt(0.64 + 1.0 / 12));
  EXPECT_NEAR(std::sqrt(small(0, 0)) * 180 / 3.14159265358979323846, 1.12, 0.03);
}

TEST(MotionBound, RejectsBadArguments) {
  EXPECT_THROW(ellipsoidMotionBound(Vec3(1, 0, 1), 1, 0.2, 0.8), Error);
  EXPECT_THROW(ellipsoidMotionBound(Vec3(1, 1, 1), 0, 0.2, 0.8), Error);
  EXPECT_THROW(ellipsoidMotionBound(Vec3(1, 1, 1), 1, 0, 0.8), Error);
  EXPECT_THROW(ellipsoidMotionBound(Vec3(1, 1, 1), 1, 0.2, std::nan("")), Error);
  EXPECT_THROW(ellipsoidMotionBound(Vec3(1, 1, 1), 1, 0.2, 0.8, 2), Error);
}
