// MFiX DEM verification suite, cases DEM02, DEM03 and DEM05 (../shared/reference/dem/README.md
// section 1; DEM01 and DEM04 are in test_contact_law.cpp). The MFiX data files are not shipped, so
// every reference here is regenerated from the closed forms / reference ODE the README quotes.
// MFiX's own pass criterion is `numdiff -a 1e-6 -r 0.05` (1e-6 absolute or 5 % relative).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>

#include "dem_test_util.h"

using namespace demtest;

namespace {
constexpr double kG = 9.80665;  // MFiX SI default gravity

/// Exact rebound speed of a linear spring-dashpot sphere hitting a wall at speed vc under gravity
/// (MFiX DEM01 stage-2 solution; first root of y = R after contact, by bisection).
double exactReboundSpeed(double vc, double kn, double m, double b) {
  const double w0 = std::sqrt(kn / m), wd = w0 * std::sqrt(1 - b * b);
  auto y = [&](double tau) {  // y - R
    return ((kG / (w0 * w0)) * std::cos(wd * tau) + ((b * kG / w0 - vc) / wd) * std::sin(wd * tau)) * std::exp(-b * w0 * tau) -
           kG / (w0 * w0);
  };
  auto v = [&](double tau) {
    return (-vc * std::cos(wd * tau) + ((b * w0 * vc - kG) / wd) * std::sin(wd * tau)) * std::exp(-b * w0 * tau);
  };
  // y < 0 during contact; bracket the first return to 0 after the bottom of the contact
  double lo = 0.5 * std::numbers::pi / wd, hi = lo;
  while (y(hi) < 0) hi += 0.05 * std::numbers::pi / wd;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (y(mid) < 0) lo = mid; else hi = mid;
  }
  return v(0.5 * (lo + hi));
}
}  // namespace

// DEM02: bouncing sphere (d 0.2 m, rho 2600, h0 0.5 m), kn in {5e4, 5e5, 5e6}, e in {1 ... 0.5}.
// (1) against the exact per-bounce solution with gravity during contact (linear ODE), 0.5 % of the
//     rebound height per bounce (each contact starts from the simulated apex; dt = contact time / 1000:
//     the dashpot force jumps to c v at contact entry, an O(b w0 dt) error that reaches ~0.25 %);
// (2) against MFiX's closed form h_k = R + (h0 - R) e^(2k) with MFiX's 5 % relative criterion in the
//     stiff cases; the soft case (kn 5e4) deviates from the closed form like MFiX's own run (README: up
//     to 8.5 %), so there we only check the deviation's sign and size (gravity during contact).
TEST(MfixDem, Dem02BounceHeights) {
  const double R = 0.1, rho = 2600, h0 = 0.5;
  const double m = sphereMass(R, rho);
  for (double kn : {5e4, 5e5, 5e6}) {
    for (double e : {1.0, 0.9, 0.8, 0.7, 0.6, 0.5}) {
      const double b = dampingRatioFromRestitution(e);
      const double tc = std::numbers::pi / std::sqrt(kn / m);
      const double dt = tc / 1000;
      Scene sc;
      sc.addSphere(sphere({0, 0, h0}, R, rho));
      sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
      Simulation sim(std::move(sc), linearLaw(kn, kn, 0.0, b), opts(dt));
      sim.addEffect(gravityEffect(kG));
      // bounces whose closed-form rebound height is well above the static overlap m g / kn (up to 4)
      int bounces = 0;
      while (bounces < 4 && (h0 - R) * std::pow(e, 2 * (bounces + 1)) > 20 * m * kG / kn) ++bounces;
      std::vector<double> apex;
      double zmax = 0, vPrev = 0;
      bool rising = false;
      const long maxSteps = static_cast<long>(10.0 / dt);  // MFiX TSTOP = 10 s
      for (long k = 0; k < maxSteps && static_cast<int>(apex.size()) < bounces; ++k) {
        sim.step();
        const double z = sim.scene().particles.z[0], vz = sim.scene().particles.vz[0];
        if (vz > 0 && sim.contactCount() == 0) { rising = true; zmax = std::max(zmax, z); }
        if (rising && vz <= 0 && vPrev > 0) { apex.push_back(std::max(zmax, z)); rising = false; zmax = 0; }
        vPrev = vz;
      }
      ASSERT_EQ(static_cast<int>(apex.size()), bounces) << "kn=" << kn << " e=" << e;
      double vc = std::sqrt(2 * kG * (h0 - R));
      for (int k = 1; k <= bounces; ++k) {
        const double vr = exactReboundSpeed(vc, kn, m, b);
        const double hExact = R + vr * vr / (2 * kG);
        const double hMfix = R + (h0 - R) * std::pow(e, 2 * k);
        const double simH = apex[k - 1];
        EXPECT_NEAR((simH - R) / (hExact - R), 1.0, 5e-3) << "kn=" << kn << " e=" << e << " bounce " << k;
        const double rel = (simH - hMfix) / hMfix;
        if (kn >= 5e5 || e == 1.0) {
          EXPECT_LT(std::abs(rel), 0.05) << "kn=" << kn << " e=" << e << " bounce " << k;
        } else {
          EXPECT_LT(rel, 0.0) << "gravity during a soft contact lowers the apex; kn=" << kn << " e=" << e;
          EXPECT_LT(std::abs(rel), 0.12) << "kn=" << kn << " e=" << e << " bounce " << k;
        }
        if (k == bounces) std::printf("DEM02 kn %.0e e %.1f bounce %d: h %.6f exact %.6f MFiX-closed-form %.6f (%.2f %%)\n", kn, e, k, simH, hExact, hMfix, 100 * rel);
        vc = std::sqrt(2 * kG * (simH - R));  // next contact from the simulated apex: per-bounce check
      }
    }
  }
}

namespace {
/// MFiX DEM03 reference: RK4 of the exact 2-DOF linear spring-dashpot ODE (floor y = 0, ceiling H).
struct Dem03State { double y1, v1, y2, v2; };
Dem03State dem03Rhs(const Dem03State& s, double m1, double m2, double R, double H, double kn, double b) {
  const double meff = m1 * m2 / (m1 + m2);
  const double eW1 = 2 * b * std::sqrt(m1 * kn), eW2 = 2 * b * std::sqrt(m2 * kn), eP = 2 * b * std::sqrt(meff * kn);
  double f1 = -m1 * kG, f2 = -m2 * kG;
  const double dFloor = R - s.y1;
  if (dFloor > 0) f1 += kn * dFloor - eW1 * s.v1;
  const double dPair = 2 * R - (s.y2 - s.y1);
  if (dPair > 0) {
    const double fp = kn * dPair - eP * (s.v2 - s.v1);
    f1 -= fp;
    f2 += fp;
  }
  const double dCeil = s.y2 + R - H;
  if (dCeil > 0) f2 -= kn * dCeil + eW2 * s.v2;
  return {s.v1, f1 / m1, s.v2, f2 / m2};
}
}  // namespace

// DEM03: two stacked compressed spheres (d 1 mm; rho 2e4 below, 1e4 above), floor 0, ceiling 1.8 mm,
// kn = 1000 N/m for pair and walls, e in {1 ... 0.5}, 1 ms. Reference: RK4 (dt 1e-6 s) of the exact
// ODE, pair damping with m_eff, wall damping with the particle's own mass. Criterion: MFiX's 1e-6 m
// absolute (the tighter of its two).
TEST(MfixDem, Dem03StackedCompressedParticles) {
  const double R = 0.5e-3, H = 1.8e-3, kn = 1000;
  const double m1 = sphereMass(R, 2.0e4), m2 = sphereMass(R, 1.0e4);
  for (double e : {1.0, 0.9, 0.8, 0.7, 0.6, 0.5}) {
    const double b = dampingRatioFromRestitution(e);
    Scene sc;
    sc.addSphere(sphere({0, 0, 0.45e-3}, R, 2.0e4));
    sc.addSphere(sphere({0, 0, 1.35e-3}, R, 1.0e4));
    sc.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
    sc.addWall(Wall::plane("ceiling", {0, 0, H}, {0, 0, -1}));
    const double dt = 2e-8;
    Simulation sim(std::move(sc), linearLaw(kn, kn, 0.0, b), opts(dt));
    sim.addEffect(gravityEffect(kG));
    Dem03State s{0.45e-3, 0, 1.35e-3, 0};
    const double h = 1e-6;  // reference step (MFiX's RK4)
    double maxErr = 0, maxRef = 0;
    const int outputs = 100;  // every 1e-5 s to 1 ms, as MFiX's POST files
    for (int k = 1; k <= outputs; ++k) {
      for (int j = 0; j < 10; ++j) {
        auto add = [](const Dem03State& a, const Dem03State& d, double f) {
          return Dem03State{a.y1 + f * d.y1, a.v1 + f * d.v1, a.y2 + f * d.y2, a.v2 + f * d.v2};
        };
        const Dem03State k1 = dem03Rhs(s, m1, m2, R, H, kn, b);
        const Dem03State k2 = dem03Rhs(add(s, k1, h / 2), m1, m2, R, H, kn, b);
        const Dem03State k3 = dem03Rhs(add(s, k2, h / 2), m1, m2, R, H, kn, b);
        const Dem03State k4 = dem03Rhs(add(s, k3, h), m1, m2, R, H, kn, b);
        s.y1 += h / 6 * (k1.y1 + 2 * k2.y1 + 2 * k3.y1 + k4.y1);
        s.v1 += h / 6 * (k1.v1 + 2 * k2.v1 + 2 * k3.v1 + k4.v1);
        s.y2 += h / 6 * (k1.y2 + 2 * k2.y2 + 2 * k3.y2 + k4.y2);
        s.v2 += h / 6 * (k1.v2 + 2 * k2.v2 + 2 * k3.v2 + k4.v2);
      }
      sim.run(static_cast<Index>(std::llround(1e-5 / dt)));
      const auto& P = sim.scene().particles;
      maxErr = std::max({maxErr, std::abs(P.z[0] - s.y1), std::abs(P.z[1] - s.y2)});
      maxRef = std::max(maxRef, std::abs(s.y1 - 0.45e-3));
    }
    EXPECT_NEAR(sim.time(), 1e-3, 1e-12);
    EXPECT_GT(maxRef, 1e-6) << "the reference must actually move (e=" << e << ")";
    EXPECT_LT(maxErr, 1e-6) << "e=" << e;
    std::printf("DEM03 e %.1f: max |y_sim - y_RK4| = %.3g m (lower particle travel %.3g m)\n", e, maxErr, maxRef);
  }
}

namespace {
struct Rebound { double vn, vt, w; };
/// One sphere (d 5 mm, rho 4000) at |v| 3.9 m/s, incidence theta from the normal, on a wall or on a
/// fixed sphere (d 5 mm); LSD kn 1.72e7, kt 1.48e7, mu 0.092, e_n 1, no gravity.
Rebound dem05Impact(double thetaDeg, bool onSphere) {
  const double R = 2.5e-3, V = 3.9;
  const double th = thetaDeg * std::numbers::pi / 180;
  Scene sc;
  sc.addSphere(sphere({0, 0, R + 1e-9}, R, 4000, {V * std::sin(th), 0, -V * std::cos(th)}));
  if (onSphere) {
    SphereSpec fixedSphere = sphere({0, 0, -R}, R, 5000);
    fixedSphere.fixed = FixAll;
    sc.addSphere(fixedSphere);
  } else {
    sc.addWall(Wall::plane("wall", {0, 0, 0}, {0, 0, 1}));
  }
  Simulation sim(std::move(sc), linearLaw(1.72e7, 1.48e7, 0.092), opts(2e-9));
  bool started = false;
  for (int k = 0; k < 1000000; ++k) {
    sim.step();
    if (sim.contactCount() > 0) started = true;
    else if (started) break;
  }
  const auto& P = sim.scene().particles;
  return {P.vz[0], P.vx[0], P.wy[0]};
}
}  // namespace

// DEM05: oblique impacts (Kharaz et al. 2001 set-up, LSD model). In gross sliding (tan theta > 3.5 mu (1+e) = 0.644, theta > 32.8 deg) the
// rigid-body closed form holds: v_n' = e v_n, v_t' = v_t - mu (1+e) v_n, omega' = 5 mu (1+e) v_n/(2R)
// = 717.6 cos(theta) rad/s; MFiX (LSD) has 506.6 (particle-particle) / 505.7 (particle-wall) rad/s at 45
// deg. Tolerance: LAMMPS's oblique_impact 1 %, and MFiX's 5 % against MFiX's numbers.
TEST(MfixDem, Dem05ObliqueImpactsGrossSliding) {
  const double R = 2.5e-3, V = 3.9, mu = 0.092, e = 1.0;
  for (bool onSphere : {false, true}) {
    for (double theta : {35.0, 45.0, 55.0, 65.0}) {
      const double th = theta * std::numbers::pi / 180;
      const double vn = V * std::cos(th), vt = V * std::sin(th);
      const Rebound r = dem05Impact(theta, onSphere);
      const double wExp = 5 * mu * (1 + e) * vn / (2 * R);
      const double vtExp = vt - mu * (1 + e) * vn;
      EXPECT_NEAR(r.w / wExp, 1.0, 0.01) << theta << (onSphere ? " p-p" : " p-w");
      if (!onSphere) {
        // the flat wall keeps the contact normal fixed; on the fixed sphere the normal turns by
        // ~ v_t t_c / (2R) ~ 0.5 deg during the contact, so the closed-form velocity split holds only
        // for the wall (spin, above, is insensitive to it)
        EXPECT_NEAR(r.vn / (e * vn), 1.0, 0.01) << theta;
        EXPECT_NEAR(r.vt / vtExp, 1.0, 0.01) << theta;
        // rebound angle atan(|v_t'|/|v_n'|) of the centre velocity
        const double alpha = std::atan2(std::abs(r.vt), std::abs(r.vn)) * 180 / std::numbers::pi;
        const double alphaExp = std::atan2(vtExp, e * vn) * 180 / std::numbers::pi;
        EXPECT_NEAR(alpha / alphaExp, 1.0, 0.01) << theta;
      }
      if (theta == 45.0) {
        EXPECT_NEAR(wExp, 507.4, 0.1);
        EXPECT_NEAR(r.w / (onSphere ? 506.6 : 505.7), 1.0, 0.05);
        std::printf("DEM05 45 deg %s: omega' %.2f rad/s (closed form %.2f, MFiX %.1f)\n", onSphere ? "p-p" : "p-w", r.w, wExp,
                    onSphere ? 506.6 : 505.7);
      }
    }
  }
}
