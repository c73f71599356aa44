// Chung & Ooi (2011) benchmark tests 3, 6, 7 and 8 (tests 1, 2 and 4 are in test_contact_law.cpp),
// against the closed forms and the Kratos-digitised curves in ../shared/reference/dem/kratos_chung_ooi
// (README section 3). Hertz-Mindlin law. Test 5 is not here: the reference gives only the material
// names (steel, polyethylene), not their E, nu, rho and e, and its curves are material dependent.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "dem_test_util.h"

using namespace demtest;

namespace {
const std::string kKratosDir = std::string(GRAINLAB_SHARED_DIR) + "/reference/dem/kratos_chung_ooi/";

struct Material { const char* name; double E, nu, rho; };
const Material kAlOxide{"Al oxide", 3.8e11, 0.23, 4000};
const Material kCastIron{"cast iron", 1.0e11, 0.25, 7000};
const Material kAlAlloy{"Al alloy", 7.0e10, 0.33, 2700};
const Material kNylon{"nylon", 2.5e9, 0.40, 1000};
const Material kCopper{"copper", 1.2e11, 0.35, 8900};

/// Hertz dashpot ratio for restitution e: grainlab's Hertz dashpot is 2 beta sqrt(m_eff k_n(delta)) with
/// the tangent stiffness k_n = 2 E* sqrt(R* delta); beta = sqrt(5/6) x the linear-law ratio
/// |ln e| / sqrt(pi^2 + ln^2 e) gives exactly e (the Tsuji-type form used by LIGGGHTS/EDEM; verified
/// numerically by test ChungOoi.Test3NormalRestitution below).
double hertzBeta(double e) { return std::sqrt(5.0 / 6.0) * dampingRatioFromRestitution(e); }

std::vector<std::pair<double, double>> kratosSeries(const std::string& file, int series) {
  std::ifstream in(file);
  std::vector<std::pair<double, double>> out;
  std::string line;
  int cur = -1;
  bool sawHeader = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') { ++cur; sawHeader = true; continue; }
    if (!sawHeader) cur = 0;  // files without '#' headers hold one series
    if (cur != series) continue;
    for (auto& ch : line) if (ch == ',') ch = ' ';
    std::istringstream ls(line);
    double x, y;
    if (ls >> x >> y) out.emplace_back(x, y);
  }
  return out;
}

/// Runs until the contact ends (after it started).
void runImpact(Simulation& sim, long maxSteps = 5000000) {
  bool started = false;
  for (long k = 0; k < maxSteps; ++k) {
    sim.step();
    if (sim.contactCount() > 0) started = true;
    else if (started) return;
  }
  FAIL() << "impact did not finish in " << maxSteps << " steps";
}

/// Hertz contact time ~ 2.87 (m*^2 / (R* E*^2 V))^(1/5); a step of 1/2000 of it.
double hertzStep(double mstar, double rstar, double estar, double v) {
  return 2.87 * std::pow(mstar * mstar / (rstar * estar * estar * v), 0.2) / 2000;
}

/// Sphere R 0.1 m at v_n 0.2 m/s with spin w0 (about y) hits a plane (test 6) or a heavy sphere
/// (test 8-like); returns beta = -v_c'/v_c (Kratos sign) of the contact-point tangential velocity.
double spinImpactBeta(const Material& mat, double chi, bool heavyPartner) {
  const double R = 0.1, vn = 0.2, mu = 0.4, e = 0.5;
  const double w0 = 7 * mu * (1 + e) * vn / (2 * chi * R);  // chi = 7 mu (1+e) v_n / (2 v_st), v_st = R w0
  Scene sc;
  sc.addSphere(sphere({0, 0, R + 1e-9}, R, mat.rho, {0, 0, -vn}, {0, w0, 0}));
  double rstar = R, estar = mat.E / (1 - mat.nu * mat.nu), mstar = sphereMass(R, mat.rho);
  const double R2 = 0.5, rho2 = 2.7e6;  // LAMMPS dem06-mindlin-spin-heavy partner (d 1 m)
  if (heavyPartner) {
    sc.addSphere(sphere({0, 0, -R2}, R2, rho2));
    rstar = R * R2 / (R + R2);
    estar = mat.E / (2 * (1 - mat.nu * mat.nu));
    const double M = sphereMass(R2, rho2);
    mstar = mstar * M / (mstar + M);
  } else {
    sc.addWall(Wall::plane("plane", {0, 0, 0}, {0, 0, 1}));
  }
  Simulation sim(std::move(sc), hertzLaw(mat.E, mat.nu, mu, hertzBeta(e)), opts(hertzStep(mstar, rstar, estar, vn)));
  const auto slip = [&] {
    const auto& P = sim.scene().particles;
    double v = P.vx[0] - R * P.wy[0];                 // contact point at -R z of sphere 0
    if (heavyPartner) v -= P.vx[1] + R2 * P.wy[1];    // contact point at +R2 z of the partner
    return v;
  };
  const double vc0 = slip();
  runImpact(sim);
  return -slip() / vc0;
}

/// Σ|sim - ref| / Σ|ref| over the reference points with x in [xlo, xhi] (old Kratos harness measure).
template <class F>
double kratosError(const std::vector<std::pair<double, double>>& ref, double xlo, double xhi, F sim, const char* tag) {
  double err = 0, sum = 0;
  for (const auto& [x, y] : ref) {
    if (x < xlo || x > xhi) continue;
    const double s = sim(x);
    std::printf("%s x %.4f: sim %.4f ref %.4f\n", tag, x, s, y);
    err += std::abs(s - y);
    sum += std::abs(y);
  }
  return sum > 0 ? err / sum : 1e300;
}
}  // namespace

// Test 3: normal impact of a sphere (R 2.5 mm, 3.9 m/s) on a rigid plane with e = 0.2 ... 1.0, Al oxide
// and cast iron: v_out / v_in = e. Tolerance: LAMMPS collision/wall restitution 2 %; we use 0.5 %.
TEST(ChungOoi, Test3NormalRestitution) {
  const double R = 2.5e-3, V = 3.9;
  for (const Material& mat : {kAlOxide, kCastIron}) {
    const double m = sphereMass(R, mat.rho), estar = mat.E / (1 - mat.nu * mat.nu);
    for (double e : {0.2, 0.4, 0.6, 0.8, 1.0}) {
      Scene sc;
      sc.addSphere(sphere({0, 0, R + 1e-9}, R, mat.rho, {0, 0, -V}));
      sc.addWall(Wall::plane("plane", {0, 0, 0}, {0, 0, 1}));
      Simulation sim(std::move(sc), hertzLaw(mat.E, mat.nu, 0.35, hertzBeta(e)), opts(hertzStep(m, R, estar, V)));
      runImpact(sim);
      const double eSim = sim.scene().particles.vz[0] / V;
      EXPECT_NEAR(eSim, e, 0.005 * e) << mat.name << " e=" << e;
      std::printf("C&O test 3 %s e %.1f: v_out/v_in %.5f\n", mat.name, e, eSim);
    }
  }
}

// Test 6: sphere (R 0.1 m, v_n 0.2 m/s, mu 0.4, e 0.5) with spin hitting a plane; beta vs chi. In gross
// sliding (chi < 1) beta = chi - 1 exactly (rigid body); the gross-sliding points of the Kratos-digitised
// curves (Al alloy, nylon) within the old harness's 3 %.
TEST(ChungOoi, Test6SpinningSphereOnPlane) {
  const auto al = kratosSeries(kKratosDir + "benchmark6_graph1.dat", 0);
  const auto ny = kratosSeries(kKratosDir + "benchmark6_graph1.dat", 1);
  for (double chi : {0.2, 0.5, 0.8}) {
    const double b = spinImpactBeta(kAlAlloy, chi, false);
    EXPECT_NEAR(b, chi - 1, 0.01 * (1 - chi)) << "chi=" << chi;
  }
  if (al.empty() || ny.empty()) GTEST_SKIP() << "Kratos reference absent: " << kKratosDir << "benchmark6_graph1.dat";
  const double eAl = kratosError(al, 0, 0.98, [](double x) { return spinImpactBeta(kAlAlloy, x, false); }, "C&O 6 Al");
  const double eNy = kratosError(ny, 0, 0.98, [](double x) { return spinImpactBeta(kNylon, x, false); }, "C&O 6 nylon");
  std::printf("C&O test 6 sliding-regime error: Al alloy %.4f, nylon %.4f\n", eAl, eNy);
  EXPECT_LT(eAl, 0.03);
  EXPECT_LT(eNy, 0.03);
}

// Test 7: two identical spheres (R 0.1 m) at +-0.2 m/s with equal and opposite spin w0 = (v_n/R) tan(theta),
// zero contact-point slip: the final tangential velocity stays 0 and w' = w0 (old harness: 1 %); the
// Kratos curves (benchmark7_graph1/2) hold exactly these values.
TEST(ChungOoi, Test7EqualOppositeSpin) {
  const auto vt = kratosSeries(kKratosDir + "benchmark7_graph1.dat", 0);
  const auto wf = kratosSeries(kKratosDir + "benchmark7_graph2.dat", 0);
  std::vector<double> w0s;
  if (!wf.empty()) for (const auto& p : wf) w0s.push_back(p.first);
  else for (double th = 5; th < 90; th += 20) w0s.push_back(2.0 * std::tan(th * std::numbers::pi / 180));
  const double R = 0.1, vn = 0.2;
  for (const Material& mat : {kAlAlloy, kCopper}) {
    for (double w0 : w0s) {
      Scene sc;
      sc.addSphere(sphere({-R - 1e-9, 0, 0}, R, mat.rho, {vn, 0, 0}, {0, w0, 0}));
      sc.addSphere(sphere({R + 1e-9, 0, 0}, R, mat.rho, {-vn, 0, 0}, {0, -w0, 0}));
      const double m = sphereMass(R, mat.rho), estar = mat.E / (2 * (1 - mat.nu * mat.nu));
      Simulation sim(std::move(sc), hertzLaw(mat.E, mat.nu, 0.4, hertzBeta(0.5)), opts(hertzStep(m / 2, R / 2, estar, 2 * vn)));
      runImpact(sim);
      const auto& P = sim.scene().particles;
      EXPECT_LT(std::abs(P.vz[0]) + std::abs(P.vy[0]), 1e-6 * vn) << mat.name << " w0=" << w0;
      EXPECT_NEAR(P.wy[0] / w0, 1.0, 0.01) << mat.name << " w0=" << w0;
      EXPECT_NEAR(P.wy[1] / -w0, 1.0, 0.01) << mat.name << " w0=" << w0;
      EXPECT_NEAR(-P.vx[0] / vn, 0.5, 0.005) << "normal restitution " << mat.name;
    }
  }
  if (vt.empty()) GTEST_SKIP() << "Kratos reference absent: " << kKratosDir << "benchmark7_graph1.dat";
  for (const auto& p : vt) EXPECT_EQ(p.second, 0.0);  // the reference's final tangential velocity
}

// Test 8-like: the same spinning sphere against a heavy sphere (d 1 m, rho 2.7e6; LAMMPS
// dem06-mindlin-spin-heavy), which tends to test 6: gross-sliding points against the Kratos-digitised
// two-sphere curve (case A) within 3 %.
TEST(ChungOoi, Test8SpinningSphereOnHeavySphere) {
  for (double chi : {0.3, 0.7}) EXPECT_NEAR(spinImpactBeta(kAlAlloy, chi, true), chi - 1, 0.02 * (1 - chi)) << chi;
  const auto caseA = kratosSeries(kKratosDir + "benchmark8_graph1.dat", 0);
  if (caseA.empty()) GTEST_SKIP() << "Kratos reference absent: " << kKratosDir << "benchmark8_graph1.dat";
  const double err = kratosError(caseA, 0, 0.98, [](double x) { return spinImpactBeta(kAlAlloy, x, true); }, "C&O 8 A");
  std::printf("C&O test 8-like sliding-regime error: %.4f\n", err);
  EXPECT_LT(err, 0.03);
}
