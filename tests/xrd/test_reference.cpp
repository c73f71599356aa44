// Third-party reference data with known answers (/work/shared/reference/xrd/README.md), each to its stated
// tolerance. Skipped with a message when the data is absent.
#include <gtest/gtest.h>

#include <grainlab/core/error.h>
#include <grainlab/xrd/crystal.h>
#include <grainlab/xrd/formats.h>
#include <grainlab/xrd/geometry.h>
#include <grainlab/xrd/orientation.h>
#include <grainlab/xrd/stiffness.h>
#include <grainlab/xrd/strain_fit.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace grainlab;
using namespace grainlab::xrd;

namespace {
const std::string kRef = std::string(GRAINLAB_SHARED_DIR) + "/reference/xrd/";
bool have(const std::string& p) { return std::filesystem::exists(kRef + p); }
#define REQUIRE_REF(p) \
  if (!have(p)) GTEST_SKIP() << "reference data " << kRef << p << " absent"

// test.out: 30 header lines, then a names line and one row per grain
std::vector<std::vector<double>> readEpsSigOut(const std::string& path) {
  std::ifstream f(path);
  std::string l;
  std::vector<std::vector<double>> rows;
  int n = 0;
  while (std::getline(f, l)) {
    if (++n <= 30) continue;
    std::stringstream ss(l);
    std::vector<double> r;
    double v;
    while (ss >> v) r.push_back(v);
    if (r.size() == 39) rows.push_back(r);
  }
  return rows;
}
}  // namespace

TEST(XrdReference, ImageD11EpsSigStrainAndStress) {
  REQUIRE_REF("imaged11_eps_sig/test.out");
  const auto ubis = readUbi(kRef + "imaged11_eps_sig/CuAlBe_scan10.map");
  const auto rows = readEpsSigOut(kRef + "imaged11_eps_sig/test.out");
  const ParFile par = readPar(kRef + "imaged11_eps_sig/test.par");
  ASSERT_EQ(ubis.size(), 101u);
  ASSERT_EQ(rows.size(), 101u);
  const Lattice cell{par.number("cell__a"), par.number("cell__b"), par.number("cell__c"),
                     par.number("cell_alpha"), par.number("cell_beta"), par.number("cell_gamma")};
  const Mat3 B0 = bMatrix(cell);
  // stiffness from test.par in MPa; crystal frame of ImageD11 = Fable (x || a*)
  Stiffness C{cubicStiffness(par.number("c11"), par.number("c12"), par.number("c44")), ElasticFrame::ReciprocalCartesian,
              "CuAlBe"};
  double maxEc = 0, maxEs = 0, maxSigC = 0, maxSigS = 0, maxSigExact = 0, maxCell = 0;
  for (std::size_t g = 0; g < ubis.size(); ++g) {
    const auto& r = rows[g];
    const Mat3 UB = ubis[g].inverse();
    Mat3 Ec, Es;
    ubStrain(UB, B0, Ec, Es);
    const Lattice l = latticeFromB(UB);  // cell of the grain
    maxCell = std::max({maxCell, std::abs(l.a - r[0]), std::abs(l.alpha - r[3]), std::abs(l.gamma - r[5])});
    Mat3 Uref;
    Uref << r[6], r[7], r[8], r[9], r[10], r[11], r[12], r[13], r[14];
    Vector6 ecRef, esRef, scRef, ssRef;
    for (int k = 0; k < 6; ++k) {
      ecRef[k] = r[15 + k];
      esRef[k] = r[21 + k];
      scRef[k] = r[27 + k];
      ssRef[k] = r[33 + k];
    }
    // ImageD11 column order 11 22 33 12 13 23 = our tensor order; strains in percent
    const Vector6 ec = 100 * toVoigt(Ec), es = 100 * toVoigt(Es);
    // ImageD11's own tolerance (test/eps_sig): rtol 0.1, atol 1e-4 on the strain as a fraction
    for (int k = 0; k < 6; ++k) {
      EXPECT_LE(std::abs(ec[k] - ecRef[k]) / 100, 1e-4 + 0.1 * std::abs(ecRef[k]) / 100) << "grain " << g << " eps_c " << k;
      EXPECT_LE(std::abs(es[k] - esRef[k]) / 100, 1e-4 + 0.1 * std::abs(esRef[k]) / 100) << "grain " << g << " eps_s " << k;
    }
    maxEc = std::max(maxEc, (ec - ecRef).cwiseAbs().maxCoeff());
    maxEs = std::max(maxEs, (es - esRef).cwiseAbs().maxCoeff());
    // sigma_c = C [e11 e22 e33 2e23 2e13 2e12] exactly from the file's own strains
    const Vector6 sExact = stressFromStrain(ecRef / 100, Matrix6::Zero(), C, Mat3::Identity(), Mat3::Identity()).stress;
    maxSigExact = std::max(maxSigExact, (sExact - scRef).cwiseAbs().maxCoeff());
    // and from our strain; sample stress through U (ImageD11 U of UB = U B)
    const Vector6 sc = stressFromStrain(toVoigt(Ec), Matrix6::Zero(), C, Mat3::Identity(), Mat3::Identity()).stress;
    Mat3 Uqr, Bqr;
    decomposeUB(UB, Uqr, Bqr);
    EXPECT_LT((Uqr - Uref).cwiseAbs().maxCoeff(), 2e-6) << "grain " << g;
    const Vector6 ss = toVoigt(Uqr * fromVoigt(sc) * Uqr.transpose());
    maxSigC = std::max(maxSigC, (sc - scRef).cwiseAbs().maxCoeff() / std::max(1.0, scRef.cwiseAbs().maxCoeff()));
    maxSigS = std::max(maxSigS, (ss - ssRef).cwiseAbs().maxCoeff() / std::max(1.0, ssRef.cwiseAbs().maxCoeff()));
    if (g == 0) {
      EXPECT_NEAR(sExact[0], 565.2226, 1e-3);
      EXPECT_NEAR(sExact[3], 129.9211, 1e-3);
    }
  }
  std::printf("eps_sig: max |d eps_c| = %.2g %%, max |d eps_s| = %.2g %%, stress from file strains %.2g MPa, "
              "relative stress c/s %.2g/%.2g, cell %.2g\n",
              maxEc, maxEs, maxSigExact, maxSigC, maxSigS, maxCell);
  EXPECT_LT(maxEc / 100, 5e-5);  // Biot strain matches to 2.3e-5 (README: ~1e-5; file from an older definition)
  EXPECT_LT(maxEs / 100, 5e-5);
  EXPECT_LT(maxSigExact, 1e-3);
  EXPECT_LT(maxSigC, 0.01);
  EXPECT_LT(maxSigS, 0.01);
  EXPECT_LT(maxCell, 1e-5 + 2e-6 * 90);
}

TEST(XrdReference, ImageD11KenSimulIndexing) {
  REQUIRE_REF("imaged11_ken_simul/simAl.gve");
  const GveFile gve = readGve(kRef + "imaged11_ken_simul/simAl.gve");
  const auto ubis = readUbi(kRef + "imaged11_ken_simul/test.ubi");
  ASSERT_EQ(ubis.size(), 20u);
  ASSERT_EQ(gve.peaks.rows(), 1805u);
  EXPECT_NEAR(gve.wavelength, 0.153636, 1e-9);
  std::vector<std::vector<GObservation>> perGrain(20);
  double worst = 0;
  for (std::size_t i = 0; i < gve.peaks.rows(); ++i) {
    const Vec3 g(gve.peaks.at(i, "xr"), gve.peaks.at(i, "yr"), gve.peaks.at(i, "zr"));
    double best = 1e9;
    int bestGrain = -1;
    for (int k = 0; k < 20; ++k) {
      const Vec3 h = ubis[k] * g;
      const double e = (h - h.array().round().matrix()).cwiseAbs().maxCoeff();
      if (e < best) {
        best = e;
        bestGrain = k;
      }
    }
    worst = std::max(worst, best);
    const Vec3 h = (ubis[bestGrain] * g).array().round();
    perGrain[bestGrain].push_back({h, g, 1.0});
  }
  std::printf("ken_simul: every g indexed, worst |h - round(h)| = %.2g\n", worst);
  EXPECT_LT(worst, 2e-5);
  for (int k = 0; k < 20; ++k) {
    EXPECT_GE(perGrain[k].size(), 87u);
    EXPECT_LE(perGrain[k].size(), 94u);
    // refitting UB from the indexed peaks returns the grain's UBI
    const Mat3 ubi = fitUB(perGrain[k]).inverse();
    EXPECT_LT((ubi - ubis[k]).cwiseAbs().maxCoeff(), 1e-4) << "grain " << k;
    // and its cell is Al (a = 4.04975) within the 6-digit rounding of the file
    const Lattice l = latticeFromB(ubis[k].inverse());
    EXPECT_NEAR(l.a, 4.04975, 2e-4);
  }
}

namespace {
void checkPolyXSim(const std::string& dir, const std::string& stem, std::size_t nRefl) {
  const ParFile res = readPar(kRef + dir + "/" + stem + ".res");
  const Table ref = readFlt(kRef + dir + "/" + stem + "_gr0001_set0000.ref");
  ASSERT_EQ(ref.rows(), nRefl);
  std::stringstream us(res.values.at("U_grains_1")), ps(res.values.at("pos_grains_1"));
  Mat3 U;
  for (int i = 0; i < 9; ++i) us >> U(i / 3, i % 3);
  Vec3 pos;
  ps >> pos.x() >> pos.y() >> pos.z();
  pos *= 1e-3;  // mm -> m
  const double lambda = res.number("wavelength");
  Detector det;
  det.distance = res.number("distance") * 1e-3;
  det.ySize = res.number("y_size") * 1e-3;
  det.zSize = res.number("z_size") * 1e-3;
  det.yCenter = res.number("dety_center");
  det.zCenter = res.number("detz_center");
  det.tiltX = res.number("tilt_x");
  det.tiltY = res.number("tilt_y");
  det.tiltZ = res.number("tilt_z");
  det.nY = static_cast<int>(res.number("dety_size"));
  det.nZ = static_cast<int>(res.number("detz_size"));
  const double a = std::stod(res.values.at("unit_cell"));
  const Mat3 B = bMatrix(Lattice{a, a, a, 90, 90, 90});
  const double d2r = M_PI / 180;
  double eG = 0, eUB = 0, ePix = 0, eInv = 0, eBack = 0;
  for (std::size_t i = 0; i < ref.rows(); ++i) {
    const Vec3 h(ref.at(i, "h"), ref.at(i, "k"), ref.at(i, "l"));
    const Vec3 gv = Vec3(ref.at(i, "gv1"), ref.at(i, "gv2"), ref.at(i, "gv3")) / (2 * M_PI);  // file has 2pi
    const SpotAngles sa{ref.at(i, "tth") * d2r, ref.at(i, "eta") * d2r, ref.at(i, "omega") * d2r};
    eG = std::max(eG, (gSample(sa, lambda) - gv).norm() * 2 * M_PI);
    eUB = std::max(eUB, (U * B * h - gv).norm() * 2 * M_PI);
    const auto px = det.pixel(sa.tth, sa.eta, omegaMatrix(sa.omega) * pos);
    ASSERT_TRUE(px.has_value());
    ePix = std::max({ePix, std::abs((*px)[0] - ref.at(i, "dety")), std::abs((*px)[1] - ref.at(i, "detz"))});
    // pixel -> angles
    const auto ang = det.angles(ref.at(i, "dety"), ref.at(i, "detz"), omegaMatrix(sa.omega) * pos);
    eBack = std::max({eBack, std::abs(ang[0] - sa.tth), std::abs(std::remainder(ang[1] - sa.eta, 2 * M_PI))});
    // inverse problem: U B h -> one of the two (tth, eta, omega) solutions is the file's
    double best = 1e9;
    for (const auto& s : anglesFromG(U * B * h, lambda)) {
      const double e = std::max({std::abs(s.tth - sa.tth), std::abs(std::remainder(s.eta - sa.eta, 2 * M_PI)),
                                 std::abs(std::remainder(s.omega - sa.omega, 2 * M_PI))});
      best = std::min(best, e);
    }
    eInv = std::max(eInv, best);
  }
  std::printf("%s: |g - g_ref| %.2g 1/A (2pi), |UBh - g_ref| %.2g, pixel %.2g px, angles back %.2g rad, inverse %.2g "
              "rad\n",
              stem.c_str(), eG, eUB, ePix, eBack, eInv);
  EXPECT_LT(eG, 2e-6);
  EXPECT_LT(eUB, 2e-6);
  EXPECT_LT(ePix, 1e-4);
  EXPECT_LT(eBack, 1e-7);
  EXPECT_LT(eInv, 1e-6 * d2r * 100);
  // .gve / .ubi of the same simulation: every g indexed to 1e-5
  const GveFile gve = readGve(kRef + dir + "/" + stem + ".gve");
  const auto ubi = readUbi(kRef + dir + "/" + stem + ".ubi");
  ASSERT_EQ(ubi.size(), 1u);
  double worst = 0;
  for (std::size_t i = 0; i < gve.peaks.rows(); ++i) {
    const Vec3 hh = ubi[0] * Vec3(gve.peaks.at(i, "xr"), gve.peaks.at(i, "yr"), gve.peaks.at(i, "zr"));
    worst = std::max(worst, (hh - hh.array().round().matrix()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 2e-5);
  // the ImageD11 .par holds the same geometry with o11 = o22 = -1 flips
  const ParFile par = readPar(kRef + dir + "/" + stem + "_detector.par");
  EXPECT_NEAR(par.number("y_center"), det.nY - 1 - det.yCenter, 1e-9);
  EXPECT_NEAR(par.number("z_center"), det.nZ - 1 - det.zCenter, 1e-9);
  EXPECT_NEAR(par.number("distance") * 1e-6, det.distance, 1e-12);
  if (det.tiltX == 0) {
    // the .par converted to a Detector reproduces the .ref pixels
    const Detector dp = detectorFromImageD11Par(par, det.nY, det.nZ);
    double e = 0;
    for (std::size_t i = 0; i < ref.rows(); ++i) {
      const double w = ref.at(i, "omega") * d2r;
      const auto px = dp.pixel(ref.at(i, "tth") * d2r, ref.at(i, "eta") * d2r, omegaMatrix(w) * pos);
      ASSERT_TRUE(px.has_value());
      e = std::max({e, std::abs((*px)[0] - ref.at(i, "dety")), std::abs((*px)[1] - ref.at(i, "detz"))});
    }
    EXPECT_LT(e, 1e-4);
  } else {
    EXPECT_THROW(detectorFromImageD11Par(par, det.nY, det.nZ), Error);
  }
}
}  // namespace

TEST(XrdReference, PolyXSimNoTilts) {
  REQUIRE_REF("polyxsim_Al_no_tilts/Al_no_tilts.res");
  checkPolyXSim("polyxsim_Al_no_tilts", "Al_no_tilts", 266);
}
TEST(XrdReference, PolyXSimAllTilts5deg) {
  REQUIRE_REF("polyxsim_Al_all-tilts_5deg/Al_all-tilts_5deg.res");
  checkPolyXSim("polyxsim_Al_all-tilts_5deg", "Al_all-tilts_5deg", 264);
}
