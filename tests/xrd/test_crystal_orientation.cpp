// Crystal (B matrix, reflections, rings), orientation (Euler, symmetry, fundamental zone) and geometry.
#include <gtest/gtest.h>

#include <grainlab/core/error.h>
#include <grainlab/xrd/crystal.h>
#include <grainlab/xrd/geometry.h>
#include <grainlab/xrd/orientation.h>

#include <random>

using namespace grainlab;
using namespace grainlab::xrd;

namespace {
constexpr double kD = M_PI / 180;
Mat3 randomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  Quat q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q.toRotationMatrix();
}
Mat3 rot(const Vec3& axis, double deg) { return Eigen::AngleAxisd(deg * kD, axis.normalized()).toRotationMatrix(); }
}  // namespace

TEST(XrdCrystal, QuartzBMatrixAndDSpacings) {
  const Lattice q = quartzLattice();
  const Mat3 B = bMatrix(q);
  // hexagonal closed forms: a* = 2 / (sqrt(3) a), c* = 1 / c, gamma* = 60 deg
  EXPECT_NEAR(B(0, 0), 2 / (std::sqrt(3.0) * 4.916), 1e-12);
  EXPECT_NEAR(B(2, 2), 1 / 5.4054, 1e-12);
  EXPECT_NEAR(B(0, 1), B(0, 0) * 0.5, 1e-12);  // b* cos 60
  EXPECT_NEAR(B(1, 0), 0, 0);
  EXPECT_NEAR(B(0, 2), 0, 1e-15);
  // d(hkl) = 1 / sqrt(4/3 (h^2 + hk + k^2)/a^2 + l^2/c^2)
  for (const Vec3& h : {Vec3(1, 0, 0), Vec3(1, 0, 1), Vec3(1, 1, 0), Vec3(2, -1, 3), Vec3(0, 0, 3)}) {
    const double ref = 1 / std::sqrt(4.0 / 3 * (h[0] * h[0] + h[0] * h[1] + h[1] * h[1]) / (4.916 * 4.916) +
                                     h[2] * h[2] / (5.4054 * 5.4054));
    EXPECT_NEAR(dSpacing(q, h), ref, 1e-12);
  }
  // the first ring {100} of the seed at 2theta = 2.07 deg (80.725 keV)
  const double lambda = energyKeVToWavelength(80.725);
  EXPECT_NEAR(lambda, 0.15358, 1e-5);
  EXPECT_NEAR(2 * std::asin(lambda / (2 * dSpacing(q, Vec3(1, 0, 0)))) / kD, 2.07, 0.005);
  EXPECT_NEAR(wavelengthToEnergyKeV(lambda), 80.725, 1e-9);
  // lattice round trip and a triclinic cell
  const Lattice t{5.1, 6.2, 7.3, 81, 97, 103};
  const Lattice back = latticeFromB(bMatrix(t));
  EXPECT_NEAR(back.a, t.a, 1e-12);
  EXPECT_NEAR(back.alpha, t.alpha, 1e-10);
  EXPECT_NEAR(back.gamma, t.gamma, 1e-10);
  EXPECT_NEAR((directBasis(t).transpose() * bMatrix(t) - Mat3::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(bMatrix(t)(1, 0), 0, 0);
  EXPECT_NEAR(bMatrix(t)(2, 1), 0, 0);
}

TEST(XrdCrystal, Quartz30DegreeFrame) {
  // R maps the real frame x || a onto the Fable frame x || a*: a is 30 degrees from a* about c
  const Lattice q = quartzLattice();
  const Mat3 R = realToReciprocalFrame(q);
  EXPECT_NEAR(rotationAngle(R) / kD, 30.0, 1e-9);
  EXPECT_NEAR(std::abs(Quat(R).vec().normalized().z()), 1.0, 1e-12);
  // x_real (a) expressed in the Fable frame is parallel to the a vector of the direct basis
  EXPECT_NEAR((R.col(0) - directBasis(q).col(0).normalized()).norm(), 0, 1e-12);
  // a* (Fable x) is perpendicular to b
  EXPECT_NEAR(directBasis(q).col(1).dot(Vec3::UnitX()), 0, 1e-12);
}

TEST(XrdCrystal, QuartzReflectionsAndMultiplicities) {
  EXPECT_TRUE(isAllowed(SpaceGroup::P3221, 0, 0, 3));
  EXPECT_FALSE(isAllowed(SpaceGroup::P3221, 0, 0, 1));
  EXPECT_FALSE(isAllowed(SpaceGroup::P3221, 0, 0, 2));
  EXPECT_TRUE(isAllowed(SpaceGroup::P3221, 1, 0, 1));
  EXPECT_FALSE(isAllowed(SpaceGroup::Fm3m, 1, 0, 0));
  EXPECT_TRUE(isAllowed(SpaceGroup::Fm3m, 1, 1, 1));
  EXPECT_TRUE(isAllowed(SpaceGroup::Im3m, 1, 1, 0));
  EXPECT_EQ(properRotations(SpaceGroup::P3221, quartzLattice()).size(), 6u);
  EXPECT_EQ(laueGroup(SpaceGroup::P3221, quartzLattice()).size(), 12u);
  EXPECT_EQ(properRotations(SpaceGroup::Fm3m, Lattice{4, 4, 4, 90, 90, 90}).size(), 24u);
  const double lambda = 0.15358;
  const auto rings = ringList(quartzLattice(), SpaceGroup::P3221, lambda, 6.0);
  ASSERT_GE(rings.size(), 5u);
  // {10-10}: 6 members (h k 0 with Friedel), r{10-11} and z{01-11} share d but are separate families of 6 each
  EXPECT_EQ(rings[0].families.size(), 1u);
  EXPECT_EQ(rings[0].multiplicity(), 6);
  EXPECT_NEAR(rings[0].d, 4.916 * std::sqrt(3.0) / 2, 1e-9);
  EXPECT_EQ(rings[1].families.size(), 2u);  // (1 0 1) and (0 1 1) under -3m1 are not equivalent
  EXPECT_EQ(rings[1].multiplicity(), 12);
  EXPECT_EQ(rings[1].families[0].multiplicity(), 6);
  // general reflections have multiplicity 12 in -3m1; (0 0 3) has 2
  bool found003 = false, found12 = false;
  for (const auto& r : rings)
    for (const auto& f : r.families) {
      if (f.hkl == Vec3(0, 0, 3)) {
        found003 = true;
        EXPECT_EQ(f.multiplicity(), 2);
      }
      if (f.multiplicity() == 12) found12 = true;
      for (const auto& m : f.members) EXPECT_NEAR(dSpacing(quartzLattice(), m), f.d, 1e-9);
      EXPECT_LE(f.tth, 6.0 + 1e-9);
    }
  EXPECT_TRUE(found003);
  EXPECT_TRUE(found12);
  // sorted by increasing 2theta
  for (std::size_t i = 1; i < rings.size(); ++i) EXPECT_GT(rings[i].tth, rings[i - 1].tth);
  // bad arguments
  EXPECT_THROW(ringList(quartzLattice(), SpaceGroup::P3221, -1, 6), Error);
  EXPECT_THROW(ringList(Lattice{0, 1, 1, 90, 90, 90}, SpaceGroup::P1, 0.1, 6), Error);
}

TEST(XrdOrientation, EulerRoundTripAndEq210) {
  // seed Eq. 2.10 = Rz(phi1) Rx(Phi) Rz(phi2)
  const Euler e{0.3, 1.1, 2.5};
  const Mat3 ref = rot(Vec3::UnitZ(), 0.3 / kD) * rot(Vec3::UnitX(), 1.1 / kD) * rot(Vec3::UnitZ(), 2.5 / kD);
  EXPECT_LT((eulerToU(e) - ref).norm(), 1e-14);
  std::mt19937_64 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Mat3 U = randomRotation(rng);
    EXPECT_LT((eulerToU(uToEuler(U)) - U).norm(), 1e-9);
  }
  EXPECT_LT((eulerToU(uToEuler(rot(Vec3::UnitZ(), 40))) - rot(Vec3::UnitZ(), 40)).norm(), 1e-12);  // Phi = 0
  EXPECT_LT((eulerToU(uToEuler(eulerToU({0.4, M_PI, 0.1}))) - eulerToU({0.4, M_PI, 0.1})).norm(), 1e-9);
  Mat3 notRot = Mat3::Identity();
  notRot(0, 0) = 2;
  EXPECT_THROW(uToEuler(notRot), Error);
  // Omega (Eq. 2.9)
  EXPECT_NEAR(omegaMatrix(M_PI / 2)(0, 1), -1, 1e-15);
  EXPECT_NEAR(omegaMatrix(M_PI / 2)(1, 0), 1, 1e-15);
}

TEST(XrdOrientation, TrigonalSymmetryAndFundamentalZone) {
  const Lattice q = quartzLattice();
  const auto sym = properRotations(SpaceGroup::P3221, q);
  std::mt19937_64 rng(9);
  for (int i = 0; i < 50; ++i) {
    const Mat3 U = randomRotation(rng);
    for (const Mat3& O : sym) EXPECT_NEAR(misorientation(U, U * O, sym), 0, 1e-6);  // equivalents: 0
    const Mat3 F = reduceToFundamentalZone(U, sym);
    EXPECT_TRUE(inFundamentalZone(F, sym));
    EXPECT_LT((reduceToFundamentalZone(F, sym) - F).norm(), 1e-12);  // idempotent
    EXPECT_NEAR(misorientation(U, F, sym), 0, 1e-6);
    // FZ planes: |rho . c| <= tan 30, |rho . a_k| <= 1 (2-fold axes along a, b, a+b)
    const Vec3 rho = rodrigues(F);
    EXPECT_LE(std::abs(rho.z()), std::tan(30 * kD) + 1e-9);
    const Mat3 A = directBasis(q);
    for (const Vec3& ax : {Vec3(A.col(0)), Vec3(A.col(1)), Vec3(A.col(0) + A.col(1))})
      EXPECT_LE(std::abs(rho.dot(ax.normalized())), 1 + 1e-9);
    EXPECT_LT((fromRodrigues(rho) - F).norm(), 1e-9);
  }
  // pinned values
  const Mat3 I = Mat3::Identity();
  EXPECT_NEAR(misorientation(I, rot(Vec3::UnitZ(), 70), sym) / kD, 50.0, 1e-9);   // 70 - 120
  EXPECT_NEAR(misorientation(I, rot(Vec3::UnitZ(), 20), sym) / kD, 20.0, 1e-9);
  EXPECT_NEAR(misorientation(I, rot(directBasis(q).col(0), 180), sym) / kD, 0.0, 1e-6);  // diad along a
  EXPECT_NEAR(misorientation(I, rot(Vec3::UnitX(), 180), sym) / kD, 60.0, 1e-6);  // a* is NOT a diad
  EXPECT_NEAR(misorientation(I, rot(Vec3::UnitX(), 10), sym) / kD, 10.0, 1e-9);
  // cubic: 90 degrees about x is symmetric; 50 about z -> 40
  const auto cub = properRotations(SpaceGroup::Fm3m, Lattice{4, 4, 4, 90, 90, 90});
  EXPECT_NEAR(misorientation(I, rot(Vec3::UnitX(), 90), cub), 0, 1e-6);
  EXPECT_NEAR(misorientation(I, rot(Vec3::UnitZ(), 50), cub) / kD, 40, 1e-9);
}

TEST(XrdOrientation, PathAcrossLoadSteps) {
  const auto sym = properRotations(SpaceGroup::P3221, quartzLattice());
  std::mt19937_64 rng(4);
  const Mat3 U0 = randomRotation(rng);
  std::vector<Mat3> Us;
  for (int k = 0; k < 5; ++k) {
    // a steady 0.5 deg per step rotation, reported each time as a different symmetry equivalent
    Us.push_back(rot(Vec3(1, 2, 3), 0.5 * k) * U0 * sym[(2 * k) % 6]);
  }
  const auto path = orientationPath(Us, sym);
  ASSERT_EQ(path.size(), 5u);
  for (int k = 1; k < 5; ++k) {
    EXPECT_NEAR(path[k].fromPrevious / kD, 0.5, 1e-9);
    EXPECT_NEAR(path[k].fromStart / kD, 0.5 * k, 1e-9);
    EXPECT_LT((path[k].rodrigues - path[k - 1].rodrigues).norm(), 0.02);  // no symmetry jump
  }
}

TEST(XrdGeometry, GVectorRoundTripAndDetector) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  const double lambda = 0.15358;
  const Mat3 S = tiltMatrix(0.01, -0.02);
  for (int i = 0; i < 500; ++i) {
    const Vec3 g = Vec3(u(rng), u(rng), u(rng)) * 0.6;
    for (const auto& a : anglesFromG(g, lambda, S)) {
      EXPECT_LT((gSample(a, lambda, S) - g).norm(), 1e-12);
      // Bragg's law
      EXPECT_NEAR(2 * (1 / g.norm()) * std::sin(a.tth / 2), lambda, 1e-12);
    }
  }
  // |g| lambda / 2 > 1 and g along the rotation axis never diffract
  EXPECT_TRUE(anglesFromG(Vec3(0, 0, 0.3), lambda).empty());
  EXPECT_TRUE(anglesFromG(Vec3(20, 0, 0), lambda).empty());
  Detector d = seedDetector();
  d.tiltX = 0.01;
  d.tiltY = -0.004;
  d.tiltZ = 0.003;
  for (int i = 0; i < 200; ++i) {
    const double tth = (1 + 8 * (u(rng) + 1) / 2) * kD, eta = u(rng) * M_PI;
    const Vec3 t(u(rng) * 1e-3, u(rng) * 1e-3, u(rng) * 1e-3);
    const auto px = d.pixel(tth, eta, t);
    ASSERT_TRUE(px);
    const auto back = d.angles((*px)[0], (*px)[1], t);
    EXPECT_NEAR(back[0], tth, 1e-11);
    EXPECT_NEAR(std::remainder(back[1] - eta, 2 * M_PI), 0, 1e-10);
  }
  // untilted closed form: radius on the detector = L tan 2theta
  const Detector d0 = seedDetector();
  const auto p = d0.pixel(5 * kD, 0);
  EXPECT_NEAR(((*p)[1] - d0.zCenter) * d0.zSize, d0.distance * std::tan(5 * kD), 1e-12);
  EXPECT_NEAR((*p)[0], d0.yCenter, 1e-9);
  // eta = 90 deg points to -y
  EXPECT_LT((*d0.pixel(5 * kD, M_PI / 2))[0], d0.yCenter);
}
