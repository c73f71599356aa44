// Closed-form checks of the contact laws: two-sphere impact, restitution, sliding, MFiX DEM01/DEM04,
// LAMMPS granular analytic cases, Chung & Ooi tests 1-4 (Hertz peaks and Kratos curves).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "dem_test_util.h"

using namespace demtest;

namespace {
struct ImpactResult { double duration = 0; double vOut = 0; double maxOverlap = 0; double maxForce = 0; };

// two equal spheres approaching at ±v along x (or one sphere on the floor if wall)
ImpactResult twoSphereImpact(std::unique_ptr<ContactLaw> law, double r, double rho, double v, double dt) {
  Scene s;
  s.addSphere(sphere({-r - 1e-9, 0, 0}, r, rho, {v, 0, 0}));
  s.addSphere(sphere({r + 1e-9, 0, 0}, r, rho, {-v, 0, 0}));
  Simulation sim(std::move(s), std::move(law), opts(dt));
  ImpactResult res;
  bool started = false;
  for (int k = 0; k < 10000000; ++k) {
    sim.step();
    const auto& P = sim.scene().particles;
    const double ov = 2 * r - (P.x[1] - P.x[0]);
    if (sim.contactCount() > 0) {
      started = true;
      res.duration += dt;
      res.maxForce = std::max(res.maxForce, std::abs(P.fx[1]));
    } else if (started) {
      break;
    }
    res.maxOverlap = std::max(res.maxOverlap, ov);
  }
  res.vOut = sim.scene().particles.vx[1];
  return res;
}
}  // namespace

TEST(ContactLaw, TwoSphereNormalImpactDurationLinear) {
  const double r = 0.01, rho = 2500, kn = 1e5, v = 0.1;
  const double meff = sphereMass(r, rho) / 2;
  const double tc = std::numbers::pi / std::sqrt(kn / meff);
  auto res = twoSphereImpact(linearLaw(kn, kn / 2.5, 0.0), r, rho, v, tc / 4000);
  EXPECT_NEAR(res.duration / tc, 1.0, 1e-3);
  EXPECT_NEAR(res.vOut / v, 1.0, 1e-3);  // elastic: velocity reversed
  EXPECT_NEAR(res.maxOverlap, 2 * v / std::sqrt(kn / meff) / 2 * 2, 2e-3 * res.maxOverlap);  // δmax = v_rel/ω
}

TEST(ContactLaw, RestitutionWithDashpots) {
  const double r = 0.01, rho = 2500, kn = 1e5, v = 0.1;
  const double meff = sphereMass(r, rho) / 2;
  for (double e : {0.9, 0.7, 0.5}) {
    const double b = dampingRatioFromRestitution(e);
    const double td = std::numbers::pi / (std::sqrt(kn / meff) * std::sqrt(1 - b * b));
    auto res = twoSphereImpact(linearLaw(kn, kn / 2.5, 0.0, b), r, rho, v, td / 4000);
    EXPECT_NEAR(res.vOut / v, e, 2e-3 * e) << "e=" << e;
    EXPECT_NEAR(res.duration / td, 1.0, 2e-3) << "e=" << e;  // damped contact duration π/ω_d
  }
}

// LAMMPS dem01-hooke-twosphere (Chung–Ooi test 3 like): d 5 mm, ρ 2700, ±2 m/s, kn 1e6, e 0.5; tol 0.02
TEST(ContactLaw, LammpsCollisionRestitutionTwoSphere) {
  const double r = 2.5e-3;
  auto res = twoSphereImpact(linearLaw(1e6, 1e6 / 2.5, 0.0, dampingRatioFromRestitution(0.5)), r, 2700, 2.0, 1e-8);
  EXPECT_NEAR(res.vOut / 2.0, 0.5, 0.02 * 0.5);
}

// Chung & Ooi test 1 (glass, Hertz): α_max, F_max vs closed form (LAMMPS hertz_peak tol 0.01) and the
// Kratos-digitised force-displacement curve.
TEST(ContactLaw, ChungOoiTest1HertzTwoSpheres) {
  const double R = 0.01, rho = 2800, E = 4.8e10, nu = 0.2, V = 10;
  const double m = sphereMass(R, rho), mstar = m / 2, Rstar = R / 2, Estar = E / (2 * (1 - nu * nu));
  const double amax = std::pow(15 * mstar * (2 * V) * (2 * V) / (16 * Estar * std::sqrt(Rstar)), 0.4);
  const double fmax = 4.0 / 3.0 * Estar * std::sqrt(Rstar) * std::pow(amax, 1.5);
  Scene s;
  s.addSphere(sphere({-R, 0, 0}, R, rho, {V, 0, 0}));
  s.addSphere(sphere({R, 0, 0}, R, rho, {-V, 0, 0}));
  SimulationOptions o = opts(2e-9);
  Simulation sim(std::move(s), hertzLaw(E, nu, 0.35), o);
  double a = 0, f = 0, tcontact = 0;
  std::vector<std::pair<double, double>> curve;  // (overlap µm, force kN) loading branch
  bool started = false;
  for (int k = 0; k < 200000; ++k) {
    sim.step();
    const auto& P = sim.scene().particles;
    const double ov = 2 * R - (P.x[1] - P.x[0]);
    if (sim.contactCount() > 0) { started = true; tcontact += o.timestep; }
    else if (started) break;
    if (ov > a) { curve.emplace_back(ov * 1e6, std::abs(P.fx[1]) * 1e-3); }
    a = std::max(a, ov);
    f = std::max(f, std::abs(P.fx[1]));
  }
  EXPECT_NEAR(a / amax, 1.0, 0.01);
  EXPECT_NEAR(f / fmax, 1.0, 0.01);
  EXPECT_NEAR(amax, 274e-6, 2e-6);
  EXPECT_NEAR(fmax, 10.70e3, 0.05e3);
  // contact time t_c ≈ 2.87 (m*²/(R* E*² V))^(1/5) with V the relative speed
  const double tc = 2.87 * std::pow(mstar * mstar / (Rstar * Estar * Estar * 2 * V), 0.2);
  EXPECT_NEAR(tcontact / tc, 1.0, 0.01);
  const std::string file = std::string(GRAINLAB_SHARED_DIR) + "/reference/dem/kratos_chung_ooi/benchmark1_graph1.dat";
  std::ifstream in(file);
  if (!in) GTEST_SKIP() << "reference file absent: " << file;
  double sumErr = 0, sumRef = 0;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    double x, y;
    if (!(ls >> x >> y) || x <= 0 || x > curve.back().first) continue;
    auto it = std::lower_bound(curve.begin(), curve.end(), std::make_pair(x, -1.0));
    if (it == curve.begin() || it == curve.end()) continue;
    auto lo = *(it - 1), hi = *it;
    const double fy = lo.second + (hi.second - lo.second) * (x - lo.first) / (hi.first - lo.first);
    sumErr += std::abs(fy - y);
    sumRef += std::abs(y);
  }
  ASSERT_GT(sumRef, 0);
  // digitised curve: Σ|sim − ref| / Σ|ref| (the old Kratos harness measure), within 2 %
  EXPECT_LT(sumErr / sumRef, 0.02);
}

// Chung & Ooi test 2 (Al alloy sphere on a rigid plane, Hertz): α ≈ 49.7 µm, F ≈ 11.36 kN
TEST(ContactLaw, ChungOoiTest2HertzSphereWall) {
  const double R = 0.1, rho = 2699, E = 7.0e10, nu = 0.3, V = 0.2;
  const double m = sphereMass(R, rho), Estar = E / (1 - nu * nu);
  const double amax = std::pow(15 * m * V * V / (16 * Estar * std::sqrt(R)), 0.4);
  const double fmax = 4.0 / 3.0 * Estar * std::sqrt(R) * std::pow(amax, 1.5);
  Scene s;
  s.addSphere(sphere({0, 0, R + 1e-9}, R, rho, {0, 0, -V}));
  s.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
  Simulation sim(std::move(s), hertzLaw(E, nu, 0.0), opts(2e-8));
  double a = 0, f = 0;
  for (int k = 0; k < 200000; ++k) {
    sim.step();
    a = std::max(a, R - sim.scene().particles.z[0]);
    f = std::max(f, sim.wallForces()[0].normalForce);
    if (sim.scene().particles.vz[0] > 0 && sim.contactCount() == 0) break;
  }
  EXPECT_NEAR(a / amax, 1.0, 0.01);
  EXPECT_NEAR(f / fmax, 1.0, 0.01);
  EXPECT_NEAR(amax, 49.7e-6, 0.3e-6);
  EXPECT_NEAR(fmax, 11.36e3, 0.06e3);
  EXPECT_NEAR(sim.scene().particles.vz[0], V, 1e-3 * V);
}

// MFiX DEM01: free fall, one bounce (linear spring-dashpot), analytic three-stage solution.
TEST(ContactLaw, MfixDem01FreeFallBounce) {
  const double d = 0.2, R = d / 2, rho = 2600, h0 = 0.5, g = 9.80665;
  for (auto [kn, e] : {std::pair{1e4, 0.9}, std::pair{1e5, 0.7}}) {
    const double m = sphereMass(R, rho);
    const double b = dampingRatioFromRestitution(e);
    const double w0 = std::sqrt(kn / m), wd = w0 * std::sqrt(1 - b * b);
    const double tcon = std::sqrt(2 * (h0 - R) / g), vc = std::sqrt(2 * g * (h0 - R));
    auto yContact = [&](double tau) {
      return ((g / (w0 * w0)) * std::cos(wd * tau) + ((b * g / w0 - vc) / wd) * std::sin(wd * tau)) * std::exp(-b * w0 * tau) + R -
             g / (w0 * w0);
    };
    auto vContact = [&](double tau) {
      return (-vc * std::cos(wd * tau) + ((b * w0 * vc - g) / wd) * std::sin(wd * tau)) * std::exp(-b * w0 * tau);
    };
    // τ_r: first root of y = R after contact starts (bisection on the analytic curve)
    double lo = 1e-9, hi = std::numbers::pi / wd * 1.5;
    for (int it = 0; it < 200; ++it) {
      double mid = 0.5 * (lo + hi);
      if (yContact(mid) < R) lo = mid; else hi = mid;
    }
    const double taur = lo, vr = vContact(taur);
    auto analytic = [&](double t) {
      if (t < tcon) return h0 - 0.5 * g * t * t;
      if (t < tcon + taur) return yContact(t - tcon);
      const double s = t - tcon - taur;
      return R + vr * s - 0.5 * g * s * s;
    };
    Scene sc;
    sc.addSphere(sphere({0, 0, h0}, R, rho));
    sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
    const double dt = 1e-5;
    Simulation sim(std::move(sc), linearLaw(kn, kn, 0.0, b), opts(dt));
    sim.addEffect(gravityEffect(g));
    double maxErr = 0;
    const int n = static_cast<int>((tcon + taur + 0.1) / dt);
    for (int k = 1; k <= n; ++k) {
      sim.step();
      if (k % 100 == 0) maxErr = std::max(maxErr, std::abs(sim.scene().particles.z[0] - analytic(sim.time())));
    }
    // MFiX criterion: 1e-6 absolute or 5 % relative; we require 0.2 % of the drop height
    EXPECT_LT(maxErr, 2e-3 * (h0 - R)) << "kn=" << kn << " e=" << e;
    EXPECT_NEAR(sim.scene().particles.vz[0], vr - g * (sim.time() - tcon - taur), 0.01 * vr);
  }
}

// MFiX DEM04: slip to roll on a rough floor: t* = 2u0/(7μg), v = 5u0/7, ωR = 5u0/7.
TEST(ContactLaw, MfixDem04SlipToRoll) {
  const double R = 5e-4, rho = 1e4, u0 = 0.1, g = 9.80665, kn = 1e4;
  for (double mu : {0.2, 0.5, 1.0}) {
    const double m = sphereMass(R, rho);
    Scene sc;
    sc.addSphere(sphere({0, 0, R - m * g / kn}, R, rho, {u0, 0, 0}));
    sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
    const double tstar = 2 * u0 / (7 * mu * g), dt = 2e-7;
    Simulation sim(std::move(sc), linearLaw(kn, kn, mu), opts(dt));
    sim.addEffect(gravityEffect(g));
    double tSlipEnd = -1;
    const int n = static_cast<int>(2 * tstar / dt);
    for (int k = 0; k < n; ++k) {
      sim.step();
      const auto& P = sim.scene().particles;
      if (tSlipEnd < 0 && P.vx[0] - R * P.wy[0] <= 0) tSlipEnd = sim.time();
    }
    const auto& P = sim.scene().particles;
    EXPECT_NEAR(mu * g * tSlipEnd / u0, 2.0 / 7.0, 0.01 * 2.0 / 7.0) << "mu=" << mu;
    EXPECT_NEAR(P.vx[0] / u0, 5.0 / 7.0, 0.0057 * 5.0 / 7.0) << "mu=" << mu;
    EXPECT_NEAR(P.wy[0] * R / u0, 5.0 / 7.0, 0.0057 * 5.0 / 7.0) << "mu=" << mu;
  }
}

// LAMMPS dem05-sliptime: during sliding u = u0 − μgt, ω = 2.5μgt/r (tol 0.01), t = 0.4 s.
TEST(ContactLaw, LammpsSlipTransient) {
  const double R = 2.5e-3, rho = 2700, u0 = 1.4, mu = 0.4, g = 1.0, kn = 1e4;
  const double m = sphereMass(R, rho);
  Scene sc;
  sc.addSphere(sphere({0, 0, R - m * g / kn}, R, rho, {u0, 0, 0}));
  sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
  Simulation sim(std::move(sc), linearLaw(kn, 2.8e3, mu), opts(1e-5));
  sim.addEffect(gravityEffect(g));
  sim.run(40000);
  const double t = sim.time();
  EXPECT_NEAR(sim.scene().particles.vx[0], u0 - mu * g * t, 0.01 * (u0 - mu * g * t));
  EXPECT_NEAR(sim.scene().particles.wy[0], 2.5 * mu * g * t / R, 0.01 * 2.5 * mu * g * t / R);
}

// Sliding block on a plane: a sphere with rotation fixed decelerates at μ g.
TEST(ContactLaw, SlidingOnPlaneCoulomb) {
  const double R = 1e-3, rho = 2650, g = 9.81, kn = 1e5, mu = 0.3, v0 = 0.2;
  const double m = sphereMass(R, rho);
  SphereSpec s = sphere({0, 0, R - m * g / kn}, R, rho, {v0, 0, 0});
  s.fixed = FixRotation;
  Scene sc;
  sc.addSphere(s);
  sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
  const double dt = 1e-6;
  Simulation sim(std::move(sc), linearLaw(kn, kn / 2.5, mu, 0.3), opts(dt));
  sim.addEffect(gravityEffect(g));
  const double t = 0.5 * v0 / (mu * g);
  sim.run(static_cast<Index>(t / dt));
  EXPECT_NEAR(sim.scene().particles.vx[0], v0 - mu * g * sim.time(), 0.005 * v0);
  const auto wf = sim.wallForces()[0];
  EXPECT_NEAR(-wf.force.x() / wf.normalForce, -mu, 1e-6);  // wall is dragged along +x: F_x on wall = +μN
}

// LAMMPS dem04-hookehistory-oblique (Chung–Ooi test 4 like), gross sliding: tol 0.01
TEST(ContactLaw, LammpsObliqueImpactGrossSliding) {
  const double R = 2.5e-3, rho = 2700, vx = 2.5069, vz = -2.9876, e = 0.98, mu = 0.092;
  Scene sc;
  sc.addSphere(sphere({0, 0, R + 1e-9}, R, rho, {vx, 0, vz}));
  sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
  Simulation sim(std::move(sc), linearLaw(2e7, 5.7e6, mu, dampingRatioFromRestitution(e)), opts(1e-8));
  bool started = false;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    if (sim.contactCount() > 0) started = true;
    else if (started) break;
  }
  const auto& P = sim.scene().particles;
  EXPECT_NEAR(P.vz[0], -e * vz, 0.01 * e * -vz);
  EXPECT_NEAR(P.vx[0], vx + mu * (1 + e) * vz, 0.01 * (vx + mu * (1 + e) * vz));
  EXPECT_NEAR(P.wy[0], -2.5 * mu * (1 + e) * vz / R, 0.01 * -2.5 * mu * (1 + e) * vz / R);
}

// Chung & Ooi test 4 (Al oxide, Hertz–Mindlin): in gross sliding (θ ≥ 40°) the tangential
// restitution and ω' follow the rigid-body closed form; compared with the Kratos-digitised curves.
TEST(ContactLaw, ChungOoiTest4ObliqueHertz) {
  const double R = 2.5e-3, rho = 4000, E = 3.8e11, nu = 0.23, mu = 0.092, e = 0.98, V = 3.9;
  for (double theta : {45.0, 60.0}) {
    const double th = theta * std::numbers::pi / 180;
    const double vn = V * std::cos(th), vt = V * std::sin(th);
    Scene sc;
    sc.addSphere(sphere({0, 0, R + 1e-9}, R, rho, {vt, 0, -vn}));
    sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
    // damping ratio for e = 0.98 (small; Hertz damping ratio ~ the linear one)
    Simulation sim(std::move(sc), hertzLaw(E, nu, mu, dampingRatioFromRestitution(e)), opts(5e-10));
    bool started = false;
    for (int k = 0; k < 1000000; ++k) {
      sim.step();
      if (sim.contactCount() > 0) started = true;
      else if (started) break;
    }
    const auto& P = sim.scene().particles;
    const double en = P.vz[0] / vn;
    const double et = P.vx[0] / vt;
    const double etExpected = 1 - mu * (1 + en) * vn / vt;
    const double wExpected = 2.5 * mu * (1 + en) * vn / R;
    EXPECT_NEAR(et, etExpected, 0.016 * etExpected) << theta;
    EXPECT_NEAR(P.wy[0], wExpected, 0.022 * wExpected) << theta;
  }
}

namespace {
std::vector<std::pair<double, double>> readSeries(const std::string& file, int series) {
  std::ifstream in(file);
  std::vector<std::pair<double, double>> out;
  std::string line;
  int cur = -1;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') { ++cur; continue; }
    if (cur != series) continue;
    for (auto& ch : line) if (ch == ',') ch = ' ';
    std::istringstream ls(line);
    double x, y;
    if (ls >> x >> y) out.emplace_back(x, y);
  }
  return out;
}
double interp(const std::vector<std::pair<double, double>>& c, double x) {
  for (std::size_t k = 1; k < c.size(); ++k)
    if (x <= c[k].first) return c[k - 1].second + (c[k].second - c[k - 1].second) * (x - c[k - 1].first) / (c[k].first - c[k - 1].first);
  return c.back().second;
}
}  // namespace

// Chung & Ooi test 4 against the Kratos-digitised curves (Al oxide): tangential restitution
// (benchmark4_graph1, tol 1.6e-2) and post-impact ω (benchmark4_graph2, tol 2.2e-2), both regimes.
TEST(ContactLaw, ChungOoiTest4KratosCurves) {
  const std::string dir = std::string(GRAINLAB_SHARED_DIR) + "/reference/dem/kratos_chung_ooi/";
  auto et = readSeries(dir + "benchmark4_graph1.dat", 0), om = readSeries(dir + "benchmark4_graph2.dat", 0);
  if (et.empty() || om.empty()) GTEST_SKIP() << "reference files absent in " << dir;
  const double R = 2.5e-3, rho = 4000, E = 3.8e11, nu = 0.23, mu = 0.092, e = 0.98, V = 3.9;
  double sumE = 0, sumRefE = 0, sumW = 0, sumRefW = 0;
  for (double theta : {10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0}) {
    const double th = theta * std::numbers::pi / 180;
    const double vn = V * std::cos(th), vt = V * std::sin(th);
    Scene sc;
    sc.addSphere(sphere({0, 0, R + 1e-9}, R, rho, {vt, 0, -vn}));
    sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
    Simulation sim(std::move(sc), hertzLaw(E, nu, mu, dampingRatioFromRestitution(e)), opts(1e-9));
    bool started = false;
    for (int k = 0; k < 1000000; ++k) {
      sim.step();
      if (sim.contactCount() > 0) started = true;
      else if (started) break;
    }
    const auto& P = sim.scene().particles;
    // tangential coefficient of restitution of the centre velocity, v_t' / v_t (the curve's definition)
    const double etSim = P.vx[0] / vt;
    const double wSim = -P.wy[0];  // Kratos sign: negative for a forward spin
    const double etRef = interp(et, theta), wRef = interp(om, theta);
    sumE += std::abs(etSim - etRef); sumRefE += std::abs(etRef);
    sumW += std::abs(wSim - wRef); sumRefW += std::abs(wRef);
    std::printf("theta %4.0f: et %.4f (ref %.4f)  omega %.1f (ref %.1f)\n", theta, etSim, etRef, wSim, wRef);
  }
  EXPECT_LT(sumE / sumRefE, 1.6e-2);
  EXPECT_LT(sumW / sumRefW, 2.2e-2);
}
