// Effects: rolling resistance (LAMMPS dem07 rolling_decay), wall/platen friction by role,
// viscous damping, gravity, strength size effect, on/off switches.
#include <gtest/gtest.h>

#include "dem_test_util.h"

using namespace demtest;

TEST(Effect, RollingResistanceDecayLammpsDem07) {
  // LJ units: d 1, ρ 1, ω0 5 about y, μ_r 0.1, g 10, k_r 1000; sliding friction 0: ω = ω0 − 5μ_r g t/(2R)
  const double R = 0.5, g = 10, mur = 0.1, w0 = 5;
  Scene s;
  s.addSphere(sphere({0, 0, 0.49947640}, R, 1.0, Vec3::Zero(), {0, w0, 0}));
  s.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
  const double kr = 1000, ks = kr / (R * R);  // k_roll · ks · R_eff² = 1000 with k_roll = 1
  Simulation sim(std::move(s), linearLaw(1e4, ks, 0.0, dampingRatioFromRestitution(0.5)), opts(5e-4));
  sim.addEffect(gravityEffect(g));
  ParamSet p = Registry::instance().defaults(PluginKind::Effect, "rolling_resistance");
  p.set("mu_roll", mur);
  p.set("k_roll", 1.0);
  sim.addEffect(Registry::instance().makeEffect("rolling_resistance", p));
  sim.run(800);
  const double t = sim.time();
  const double expected = w0 - 5 * mur * g * t / (2 * R);
  EXPECT_NEAR(sim.scene().particles.wy[0], expected, 2e-3 * expected);
}

TEST(Effect, RollingResistanceOffMeansFreeSpin) {
  Scene s;
  s.addSphere(sphere({0, 0, 0.49947640}, 0.5, 1.0, Vec3::Zero(), {0, 5, 0}));
  s.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
  Simulation sim(std::move(s), linearLaw(1e4, 4000, 0.0), opts(5e-4));
  sim.addEffect(gravityEffect(10));
  ParamSet p = Registry::instance().defaults(PluginKind::Effect, "rolling_resistance");
  p.set("mu_roll", 0.1);
  sim.addEffect(Registry::instance().makeEffect("rolling_resistance", p, /*enabled=*/false));
  sim.run(800);
  EXPECT_DOUBLE_EQ(sim.scene().particles.wy[0], 5.0);
}

TEST(Effect, WallAndPlatenFrictionByRole) {
  Scene s;
  s.addWall(Wall::plane("side", {0, 0, 0}, {1, 0, 0}, WallRole::Side));
  s.addWall(Wall::plane("platen", {0, 0, 0}, {0, 0, 1}, WallRole::Platen));
  s.addWall(Wall::plane("other", {0, 0, 0}, {0, 1, 0}, WallRole::Other));
  s.addSphere(sphere({1, 1, 1}, 1e-3, 2650));
  Simulation sim(std::move(s), linearLaw(1e5, 4e4, 0.5), opts(1e-6));
  const auto& reg = Registry::instance();
  ParamSet pw = reg.defaults(PluginKind::Effect, "wall_friction");
  pw.set("mu_wall", 0.21);
  ParamSet pp = reg.defaults(PluginKind::Effect, "platen_friction");
  pp.set("mu_platen", 0.07);
  sim.addEffect(reg.makeEffect("wall_friction", pw));
  sim.addEffect(reg.makeEffect("platen_friction", pp));
  sim.initialize();
  EXPECT_DOUBLE_EQ(sim.scene().walls[0].friction, 0.21);
  EXPECT_DOUBLE_EQ(sim.scene().walls[1].friction, 0.07);
  EXPECT_LT(sim.scene().walls[2].friction, 0);  // untouched: law's friction
  EXPECT_THROW(sim.addEffect(reg.makeEffect("gravity", reg.defaults(PluginKind::Effect, "gravity"))), grainlab::Error);
}

TEST(Effect, WallFrictionActsOnSlidingSphere) {
  const double R = 1e-3, g = 9.81, kn = 1e5, mu = 0.4, v0 = 0.2;
  const double m = sphereMass(R, 2650);
  Scene s;
  SphereSpec p = sphere({0, 0, R - m * g / kn}, R, 2650, {v0, 0, 0});
  p.fixed = FixRotation;
  s.addSphere(p);
  s.addWall(Wall::plane("mold_floor", {0, 0, 0}, {0, 0, 1}, WallRole::Side));
  Simulation sim(std::move(s), linearLaw(kn, kn / 2.5, 0.9, 0.3), opts(1e-6));
  sim.addEffect(gravityEffect(g));
  ParamSet pw = Registry::instance().defaults(PluginKind::Effect, "wall_friction");
  pw.set("mu_wall", mu);
  sim.addEffect(Registry::instance().makeEffect("wall_friction", pw));
  sim.run(20000);
  EXPECT_NEAR(sim.scene().particles.vx[0], v0 - mu * g * sim.time(), 0.005 * v0);
}

TEST(Effect, ViscousDampingGivesRestitution) {
  // two spheres, beta from e: linear contact without its own dashpot + viscous_damping effect
  const double r = 0.01, rho = 2500, kn = 1e5, v = 0.1, e = 0.6;
  Scene s;
  s.addSphere(sphere({-r - 1e-9, 0, 0}, r, rho, {v, 0, 0}));
  s.addSphere(sphere({r + 1e-9, 0, 0}, r, rho, {-v, 0, 0}));
  const double meff = sphereMass(r, rho) / 2;
  Simulation sim(std::move(s), linearLaw(kn, kn / 2.5, 0.5), opts(std::sqrt(meff / kn) / 2000));
  ParamSet p = Registry::instance().defaults(PluginKind::Effect, "viscous_damping");
  p.set("beta", dampingRatioFromRestitution(e));
  sim.addEffect(Registry::instance().makeEffect("viscous_damping", p));
  bool started = false;
  for (int k = 0; k < 1000000; ++k) {
    sim.step();
    if (sim.contactCount() > 0) started = true;
    else if (started) break;
  }
  EXPECT_NEAR(sim.scene().particles.vx[1] / v, e, 3e-3);
}

TEST(Effect, StrengthSizeEffectScalesBonds) {
  Scene s;
  // agglomerate 0: two spheres of r 0.35 mm touching (bounding diameter 1.4 mm = 2 d_ref)
  s.addSphere([] { auto p = sphere({0, 0, 0}, 0.35e-3, 2650); p.agglomerate = 0; return p; }());
  s.addSphere([] { auto p = sphere({0.7e-3, 0, 0}, 0.35e-3, 2650); p.agglomerate = 0; return p; }());
  BondSpec b; b.i = 0; b.j = 1; b.kn = 1e12; b.ks = 1e12; b.tensileStrength = 1e7; b.shearStrength = 2e7; b.agglomerate = 0;
  s.addBond(b);
  Simulation sim(std::move(s), linearLaw(1e5, 4e4, 0.5), opts(1e-8));
  ParamSet p = Registry::instance().defaults(PluginKind::Effect, "strength_size_effect");
  p.set("weibull_m", 3.0);
  p.set("d_ref", 0.7e-3);
  sim.addEffect(Registry::instance().makeEffect("strength_size_effect", p));
  sim.initialize();
  // d = 1.4 mm = 2 d_ref: factor 2^(-3/3) = 0.5
  EXPECT_NEAR(sim.scene().bonds.sigmaC[0], 0.5e7, 1e-6 * 1e7);
  EXPECT_NEAR(sim.scene().bonds.tauC[0], 1.0e7, 1e-6 * 1e7);
}

TEST(Effect, GravityAcceleration) {
  Scene s;
  s.addSphere(sphere({0, 0, 0}, 1e-3, 2650));
  Simulation sim(std::move(s), linearLaw(1e5, 4e4, 0.5), opts(1e-6));
  sim.addEffect(gravityEffect(9.81));
  sim.run(10000);
  EXPECT_NEAR(sim.scene().particles.vz[0], -9.81 * 0.01, 1e-12);
  EXPECT_EQ(sim.gravity(), Vec3(0, 0, -9.81));
}
