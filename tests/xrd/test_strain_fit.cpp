// Round trip (issue 6 "Done when"): simulated spots of 100 random strained quartz grains -> strain, stress,
// orientation; and bad input -> clear errors.
#include <gtest/gtest.h>

#include <grainlab/core/error.h>
#include <grainlab/xrd/crystal.h>
#include <grainlab/xrd/orientation.h>
#include <grainlab/xrd/simulate.h>
#include <grainlab/xrd/stiffness.h>
#include <grainlab/xrd/strain_fit.h>

#include <algorithm>
#include <random>

using namespace grainlab;
using namespace grainlab::xrd;

namespace {
Mat3 randomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  Quat q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q.toRotationMatrix();
}
Mat3 randomStrain(std::mt19937_64& rng, double maxAbs) {
  std::uniform_real_distribution<double> u(-maxAbs, maxAbs);
  Mat3 e;
  e << u(rng), u(rng), u(rng), 0, u(rng), u(rng), 0, 0, u(rng);
  e(1, 0) = e(0, 1);
  e(2, 0) = e(0, 2);
  e(2, 1) = e(1, 2);
  return e;
}
// The seed's chapter 3-4 geometry: 80.725 keV, 1593 mm, 200 um pixels, omega -90..90.
ScanOptions seedScan() {
  ScanOptions o;
  o.wavelength = 0.15358;
  o.detector = seedDetector();
  o.omegaMin = -M_PI / 2;
  o.omegaMax = M_PI / 2;
  o.tthMax = 9.0 * M_PI / 180;
  return o;
}
}  // namespace

TEST(XrdStrainFit, RoundTrip100QuartzGrains) {
  std::mt19937_64 rng(42);
  const Lattice lat = quartzLattice();
  const Mat3 B0 = bMatrix(lat);
  const Mat3 R = realToReciprocalFrame(lat);
  const Stiffness C = quartzHeyliger2003();
  ScanOptions o = seedScan();
  o.sigmaPixel = 0.1;                   // 20 um centroid precision on 200 um pixels
  o.sigmaOmega = 0.02 * M_PI / 180;     // 1 degree frames, centroid to 1/50 frame
  std::uniform_real_distribution<double> pos(-0.4e-3, 0.4e-3);
  std::vector<SimGrain> grains;
  for (int i = 0; i < 100; ++i) {
    SimGrain g;
    g.id = i;
    g.U = randomRotation(rng);
    g.position = Vec3(pos(rng), pos(rng), pos(rng));
    g.strain = randomStrain(rng, 2e-3);
    grains.push_back(g);
  }
  o.seed = 7;
  const auto spots = simulateScan(grains, lat, SpaceGroup::P3221, o);
  double maxStrainErr = 0, maxAngErr = 0, maxStressZ = 0;
  int minN = 1 << 30;
  for (const auto& g : grains) {
    auto obs = spotsToObservations(spots, g.id, g.position, o);
    std::shuffle(obs.begin(), obs.end(), rng);
    ASSERT_GE(obs.size(), 150u) << "grain " << g.id;
    obs.resize(150);
    minN = std::min<int>(minN, static_cast<int>(obs.size()));
    // orientation from the UB fit
    const Mat3 Ufit = orientationFromUB(fitUB(obs), B0);
    maxAngErr = std::max(maxAngErr, rotationAngle(Ufit.transpose() * g.U) * 180 / M_PI);
    StrainFitOptions fo;
    fo.sign = SignConvention::TensionPositive;
    const auto r = fitStrain(obs, Ufit, B0, fo);
    EXPECT_GE(r.nUsed, 140);
    maxStrainErr = std::max(maxStrainErr, (r.strainSample - g.strain).cwiseAbs().maxCoeff());
    // stress within the propagated uncertainty (5 sigma: 600 components compared)
    const auto sFit = stressFromStrain(r.strainSampleVoigt, r.covariance, C, Ufit, R);
    const auto sTrue = stressFromStrain(toVoigt(g.strain), Matrix6::Zero(), C, g.U, R);
    const Vector6 z = (sFit.stress - sTrue.stress).cwiseQuotient(sFit.sigma());
    maxStressZ = std::max(maxStressZ, z.cwiseAbs().maxCoeff());
    // compression-positive fit is the negative to first order
    fo.sign = SignConvention::CompressionPositive;
    const auto rc = fitStrain(obs, Ufit, B0, fo);
    EXPECT_LT((rc.strainSample + g.strain).cwiseAbs().maxCoeff(), 1.2e-4);
  }
  RecordProperty("max_strain_error", std::to_string(maxStrainErr));
  RecordProperty("max_orientation_error_deg", std::to_string(maxAngErr));
  std::printf("round trip: max |strain error| = %.3g, max orientation error = %.3g deg, max |stress z| = %.2f\n",
              maxStrainErr, maxAngErr, maxStressZ);
  EXPECT_LT(maxStrainErr, 1e-4);
  EXPECT_LT(maxAngErr, 0.01);
  EXPECT_LT(maxStressZ, 5.0);
}

TEST(XrdStrainFit, ExactDataExactAnswer) {
  std::mt19937_64 rng(3);
  const Lattice lat = quartzLattice();
  const Mat3 B0 = bMatrix(lat);
  SimGrain g;
  g.U = randomRotation(rng);
  g.strain = randomStrain(rng, 1e-3);
  g.position = Vec3(0.2e-3, -0.1e-3, 0.05e-3);
  ScanOptions o = seedScan();
  const auto spots = simulateScan({g}, lat, SpaceGroup::P3221, o);
  const auto obs = spotsToObservations(spots, 0, g.position, o);
  StrainFitOptions fo;
  fo.sign = SignConvention::TensionPositive;
  const auto r = fitStrain(obs, g.U, B0, fo);
  // first-order theory: residual error O(eps^2)
  EXPECT_LT((r.strainSample - g.strain).cwiseAbs().maxCoeff(), 3e-6);
  EXPECT_EQ(r.nUsed, r.nInput);
  StrainFitOptions plain = fo;  // the seed's unweighted least squares gives the same exact answer
  plain.weightByG2 = false;
  EXPECT_LT((fitStrain(obs, g.U, B0, plain).strainSample - g.strain).cwiseAbs().maxCoeff(), 3e-6);
  // without the position-offset correction the answer is visibly wrong (the correction matters)
  std::vector<GObservation> raw;
  for (const auto& s : spots) raw.push_back({s.hkl, gSample({s.tth, s.eta, s.omega}, o.wavelength), 1.0});
  const auto rr = fitStrain(raw, g.U, B0, fo);
  EXPECT_GT((rr.strainSample - g.strain).cwiseAbs().maxCoeff(), 2e-5);
  // crystal frame = U^T eps U
  EXPECT_LT((r.strainCrystal - g.U.transpose() * r.strainSample * g.U).norm(), 1e-15);
}

TEST(XrdStrainFit, OutliersAndFriedelPairs) {
  std::mt19937_64 rng(11);
  const Lattice lat = quartzLattice();
  const Mat3 B0 = bMatrix(lat);
  SimGrain g;
  g.U = randomRotation(rng);
  g.strain = randomStrain(rng, 1.5e-3);
  ScanOptions o = seedScan();
  o.omegaMin = -M_PI;  // full turn: every reflection and its Friedel mate
  o.omegaMax = M_PI;
  o.sigmaPixel = 0.1;
  const auto spots = simulateScan({g}, lat, SpaceGroup::P3221, o);
  auto obs = spotsToObservations(spots, 0, g.position, o);
  obs.resize(150);
  // 15 mis-indexed g-vectors: wrong length (a neighbouring ring) or a wrong hkl
  for (int i = 0; i < 14; ++i) obs[7 * i].g *= (1 + 4e-3 * (i % 2 ? 1 : -1));
  obs[101].hkl = Vec3(7, 0, 0);
  StrainFitOptions fo;
  fo.sign = SignConvention::TensionPositive;
  const auto r = fitStrain(obs, g.U, B0, fo);
  EXPECT_LE(r.nUsed, r.nInput - 15);
  EXPECT_LT((r.strainSample - g.strain).cwiseAbs().maxCoeff(), 1e-4);
  fo.outlierSigma = 0;
  fo.maxAngleDeg = 0;
  fo.maxAbsStrain = 1;
  EXPECT_ANY_THROW({
    auto bad = fitStrain(obs, g.U, B0, fo);
    if ((bad.strainSample - g.strain).cwiseAbs().maxCoeff() > 1e-4) throw std::runtime_error("outliers hurt");
  });
  // Friedel averaging merges pairs and keeps the answer
  auto clean = spotsToObservations(spots, 0, g.position, o);
  StrainFitOptions ff;
  ff.sign = SignConvention::TensionPositive;
  ff.friedelAverage = true;
  const auto rf = fitStrain(clean, g.U, B0, ff);
  EXPECT_LE(rf.nInput, static_cast<int>(clean.size()) / 2 + 10);
  EXPECT_LT((rf.strainSample - g.strain).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(XrdStrainFit, CovarianceMatchesScatter) {
  // the 6x6 covariance predicts the scatter of repeated noisy fits
  std::mt19937_64 rng(5);
  const Lattice lat = quartzLattice();
  const Mat3 B0 = bMatrix(lat);
  SimGrain g;
  g.U = randomRotation(rng);
  ScanOptions o = seedScan();
  o.sigmaPixel = 0.3;
  Vector6 sum2 = Vector6::Zero(), pred = Vector6::Zero();
  const int n = 60;
  for (int k = 0; k < n; ++k) {
    o.seed = 100 + k;
    const auto obs = spotsToObservations(simulateScan({g}, lat, SpaceGroup::P3221, o), 0, g.position, o);
    StrainFitOptions fo;
    fo.outlierSigma = 0;
    const auto r = fitStrain(obs, g.U, B0, fo);
    sum2 += r.strainSampleVoigt.cwiseAbs2();
    pred += r.covariance.diagonal();
  }
  for (int c = 0; c < 6; ++c) {
    const double ratio = std::sqrt(sum2[c] / pred[c]);
    EXPECT_GT(ratio, 0.7) << c;
    EXPECT_LT(ratio, 1.4) << c;
  }
}

TEST(XrdStrainFit, BadInputGivesClearErrors) {
  const Mat3 B0 = bMatrix(quartzLattice());
  const Mat3 U = Mat3::Identity();
  std::vector<GObservation> obs;
  for (const Vec3& h : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 3), Vec3(1, 0, 1), Vec3(0, 1, 1)})
    obs.push_back({h, B0 * h, 1.0});
  // fewer than 6
  try {
    fitStrain(obs, U, B0);
    FAIL() << "no error for 5 g-vectors";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Value);
    EXPECT_NE(std::string(e.what()).find("fewer than 6"), std::string::npos) << e.what();
  }
  // collinear: 10 multiples of one direction (Friedel mates and harmonics)
  std::vector<GObservation> col;
  for (int k = 1; k <= 5; ++k)
    for (int s : {1, -1}) col.push_back({Vec3(k * s, 0, 0), B0 * Vec3(k * s, 0, 0), 1.0});
  try {
    fitStrain(col, U, B0);
    FAIL() << "no error for collinear g-vectors";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Numerical);
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
  // coplanar: all in the a*-b* plane
  std::vector<GObservation> cop;
  for (const Vec3& h : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(2, -1, 0), Vec3(1, -2, 0), Vec3(2, 0, 0),
                        Vec3(3, 1, 0)})
    cop.push_back({h, B0 * h, 1.0});
  EXPECT_THROW(fitStrain(cop, U, B0), Error);
  // NaN
  auto nan = obs;
  nan.push_back({Vec3(1, 1, 1), Vec3(std::nan(""), 0, 0), 1.0});
  nan.push_back({Vec3(2, 1, 1), B0 * Vec3(2, 1, 1), 1.0});
  try {
    fitStrain(nan, U, B0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Value);
    EXPECT_EQ(e.field(), "g[5]");
  }
  // wrong lattice: data from quartz, reference from a cubic 5 A cell
  std::vector<GObservation> good;
  for (int h = -2; h <= 2; ++h)
    for (int k = -2; k <= 2; ++k)
      for (int l = 1; l <= 2; ++l) good.push_back({Vec3(h, k, l), B0 * Vec3(h, k, l), 1.0});
  EXPECT_NO_THROW(fitStrain(good, U, B0));
  const Mat3 Bwrong = bMatrix(Lattice{5, 5, 5, 90, 90, 90});
  try {
    fitStrain(good, U, Bwrong);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "lattice");
    EXPECT_NE(std::string(e.what()).find("wrong lattice"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Lattice::parse("4.9,4.9,5.4,90,90"), Error);
  EXPECT_THROW(Lattice::parse("4.9,4.9,-5.4,90,90,120"), Error);
  EXPECT_THROW(Lattice::parse("4.9,4.9,5.4,90,90,200"), Error);
  EXPECT_THROW(Lattice::parse("4.9,4.9,5.4,10,10,170"), Error);
}
