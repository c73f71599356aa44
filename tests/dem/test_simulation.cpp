// Simulation-level checks: energy conservation, thread determinism, time-step and instability
// errors, servo walls, stage order and hooks, LAMMPS stack-energy (MFiX DEM03 geometry).
#include <gtest/gtest.h>

#include <random>

#include "dem_test_util.h"

using namespace demtest;

namespace {
Scene boxOfSpheres(int n, double r, double L, std::uint64_t seed, bool lid, double vmax) {
  Scene s;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const int per = static_cast<int>(std::floor(L / (2.2 * r)));
  int placed = 0;
  for (int k = 0; placed < n && k < per * per * per; ++k) {
    const int a = k % per, b = (k / per) % per, c = k / (per * per);
    Vec3 x((a + 0.5) * 2.2 * r, (b + 0.5) * 2.2 * r, (c + 0.5) * 2.2 * r);
    const double rr = r * (0.9 + 0.1 * u(rng));
    s.addSphere(sphere(x, rr, 2650, vmax * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5)));
    ++placed;
  }
  s.addWall(Wall::plane("x0", {0, 0, 0}, {1, 0, 0}, WallRole::Side));
  s.addWall(Wall::plane("x1", {L, 0, 0}, {-1, 0, 0}, WallRole::Side));
  s.addWall(Wall::plane("y0", {0, 0, 0}, {0, 1, 0}, WallRole::Side));
  s.addWall(Wall::plane("y1", {0, L, 0}, {0, -1, 0}, WallRole::Side));
  s.addWall(Wall::plane("z0", {0, 0, 0}, {0, 0, 1}, WallRole::Platen));
  if (lid) s.addWall(Wall::plane("z1", {0, 0, L}, {0, 0, -1}, WallRole::Platen));
  return s;
}
}  // namespace

TEST(Simulation, EnergyConservedWithoutDamping) {
  const double r = 1e-3, L = 8e-3;
  Scene s = boxOfSpheres(12, r, L, 3, true, 0.3);
  SimulationOptions o;
  o.safety = 0.02;
  Simulation sim(std::move(s), linearLaw(1e4, 4e3, 0.0), o);
  sim.addEffect(gravityEffect(9.81));
  sim.initialize();
  const double e0 = sim.energy().total();
  double maxDev = 0;
  for (int k = 0; k < 100; ++k) {
    sim.run(1000);
    maxDev = std::max(maxDev, std::abs(sim.energy().total() - e0));
  }
  EXPECT_EQ(sim.stepCount(), 100000);
  EXPECT_LT(maxDev / std::abs(e0), 1e-3) << "e0=" << e0;
  EXPECT_GT(sim.neighbors().builds(), 1u);
}

TEST(Simulation, StackedParticlesEnergyLammpsDem03) {
  // MFiX DEM03 geometry with both densities 1e4 (LAMMPS dem03-elastic): floor 0, ceiling 1.8 mm
  const double R = 0.5e-3;
  Scene s;
  s.addSphere(sphere({0, 0, 0.45e-3}, R, 1e4));
  s.addSphere(sphere({0, 0, 1.35e-3}, R, 1e4));
  s.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}));
  s.addWall(Wall::plane("ceiling", {0, 0, 1.8e-3}, {0, 0, -1}));
  SimulationOptions o = opts(2e-6);
  Simulation sim(std::move(s), linearLaw(1e3, 1e3, 0.0), o);
  sim.addEffect(gravityEffect(9.81));
  sim.initialize();
  const double e0 = sim.energy().total();
  for (int seg = 0; seg < 5; ++seg) {
    sim.run(200);
    EXPECT_LT(std::abs(sim.energy().total() - e0) / std::abs(e0), 5e-4) << "segment " << seg;
  }
}

TEST(Simulation, DeterministicForGivenThreadCount) {
  auto runOnce = [](int threads) {
    Scene s = boxOfSpheres(400, 5e-4, 6e-3, 11, false, 0.2);
    SimulationOptions o;
    o.threads = threads;
    o.localDamping = 0.3;
    Simulation sim(std::move(s), linearLaw(1e4, 4e3, 0.5, 0.2), o);
    sim.addEffect(gravityEffect(9.81));
    sim.run(1500);
    return sim.scene().particles;
  };
  const auto a = runOnce(2), b = runOnce(2), c = runOnce(1);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.vz, b.vz);
  EXPECT_EQ(a.wy, b.wy);
  double maxDiff = 0;
  for (std::size_t k = 0; k < a.size(); ++k) maxDiff = std::max(maxDiff, std::abs(a.z[k] - c.z[k]));
  EXPECT_LT(maxDiff, 1e-6);  // 1 vs 2 threads: same physics, different summation order
}

TEST(Simulation, TimestepAboveCriticalIsAnError) {
  const double r = 1e-3, m = sphereMass(r, 2650), kn = 1e5;
  Scene s;
  s.addSphere(sphere({0, 0, 0}, r, 2650));
  s.addSphere(sphere({2 * r, 0, 0}, r, 2650));
  const double crit = std::sqrt(m / kn);
  {
    Simulation sim(Scene(s), linearLaw(kn, kn / 2.5, 0.5), opts(1.5 * crit));
    try {
      sim.initialize();
      FAIL() << "expected Unstable";
    } catch (const grainlab::Error& e) {
      EXPECT_EQ(e.kind(), grainlab::ErrorKind::Unstable);
      EXPECT_NE(std::string(e.what()).find("critical"), std::string::npos);
    }
  }
  SimulationOptions forced = opts(1.5 * crit);
  forced.forceTimestep = true;
  Simulation ok(Scene(s), linearLaw(kn, kn / 2.5, 0.5), forced);
  EXPECT_NO_THROW(ok.initialize());
  Simulation autoDt(Scene(s), linearLaw(kn, kn / 2.5, 0.5), SimulationOptions{});
  autoDt.initialize();
  EXPECT_NEAR(autoDt.timestep(), 0.2 * autoDt.estimateTimestep().critical, 1e-15);
  EXPECT_LE(autoDt.estimateTimestep().critical, crit);
}

TEST(Simulation, InstabilityDetected) {
  const double r = 1e-3;
  {  // NaN
    Scene s;
    s.addSphere(sphere({0, 0, 0}, r, 2650));
    SimulationOptions o; o.checkInterval = 1;
    Simulation sim(std::move(s), linearLaw(1e5, 4e4, 0.5), o);
    sim.initialize();
    sim.scene().particles.vx[0] = std::nan("");
    try { sim.step(); FAIL(); } catch (const grainlab::Error& e) {
      EXPECT_EQ(e.kind(), grainlab::ErrorKind::Unstable);
      EXPECT_NE(std::string(e.what()).find("particle id 0"), std::string::npos);
    }
  }
  {  // overlap beyond the limit
    Scene s;
    s.addSphere(sphere({0, 0, 0}, r, 2650));
    s.addSphere(sphere({0.8 * r, 0, 0}, r, 2650));
    SimulationOptions o; o.checkInterval = 1;
    Simulation sim(std::move(s), linearLaw(1e5, 4e4, 0.5), o);
    try { sim.step(); FAIL(); } catch (const grainlab::Error& e) {
      EXPECT_EQ(e.kind(), grainlab::ErrorKind::Unstable);
      EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos);
    }
  }
  {  // blow-up: moving more than half a radius per step
    Scene s;
    s.addSphere(sphere({0, 0, 0}, r, 2650, {1e4, 0, 0}));
    SimulationOptions o; o.checkInterval = 1;
    Simulation sim(std::move(s), linearLaw(1e5, 4e4, 0.5), o);
    try { sim.step(); FAIL(); } catch (const grainlab::Error& e) {
      EXPECT_EQ(e.kind(), grainlab::ErrorKind::Unstable);
      EXPECT_NE(std::string(e.what()).find("time step"), std::string::npos);
    }
  }
  {  // bad scene
    Scene s;
    SphereSpec bad = sphere({0, 0, 0}, -1, 2650);
    EXPECT_THROW(s.addSphere(bad), grainlab::Error);
  }
}

TEST(Simulation, ServoPlaneReachesTargetStress) {
  const double r = 1e-3, kn = 1e5, target = 2e4, area = 1e-5;
  Scene s;
  SphereSpec p = sphere({0, 0, 0}, r, 2650);
  p.fixed = FixAll;
  s.addSphere(p);
  Wall top = Wall::plane("top", {0, 0, 1.5 * r}, {0, 0, -1}, WallRole::Platen);
  top.servo.enabled = true;
  top.servo.targetStress = target;
  top.servo.area = area;
  top.servo.maxVelocity = 0.05;
  s.addWall(top);
  Simulation sim(std::move(s), linearLaw(kn, kn / 2.5, 0.5), SimulationOptions{});
  sim.run(20000);
  EXPECT_NEAR(sim.wallForces()[0].normalForce, target * area, 1e-3 * target * area);
  EXPECT_NEAR(sim.scene().walls[0].point.z(), r - target * area / kn, 1e-3 * target * area / kn);
}

TEST(Simulation, CylinderServoAndWallForces) {
  // one fixed sphere touching the inside of a cylinder: radial servo to a target stress
  const double r = 1e-3, kn = 1e5, target = 1e3;
  Scene s;
  SphereSpec p = sphere({1.0e-3, 0, 0}, r, 2650);
  p.fixed = FixAll;
  s.addSphere(p);
  Wall cyl = Wall::cylinder("mold", {0, 0, 0}, {0, 0, 1}, 2.5e-3, -5e-3, 5e-3);
  cyl.servo.enabled = true;
  cyl.servo.targetStress = target;
  cyl.servo.maxVelocity = 0.05;
  s.addWall(cyl);
  Simulation sim(std::move(s), linearLaw(kn, kn / 2.5, 0.5), SimulationOptions{});
  sim.run(20000);
  const double area = 2 * std::numbers::pi * sim.scene().walls[0].radius * 1e-2;
  EXPECT_NEAR(sim.wallForces()[0].normalForce, target * area, 1e-3 * target * area);
  EXPECT_NEAR(sim.wallForces()[0].force.x(), target * area, 1e-3 * target * area);  // pushed outward (+x)
}

TEST(Simulation, StagesHooksAndRecorders) {
  Scene s;
  s.addSphere(sphere({0, 0, 0}, 1e-3, 2650));
  Simulation sim(std::move(s), linearLaw(1e5, 4e4, 0.5), opts(1e-6));
  const std::vector<std::string> expected = {"predict", "collide", "contact_forces", "bond_forces", "effects", "external_forces",
                                             "integrate", "walls", "check", "record"};
  EXPECT_EQ(sim.stageNames(), expected);
  int calls = 0;
  sim.addForceHook("push", [&](Simulation& sm) { sm.scene().particles.fx[0] += 1e-3; ++calls; });
  auto energy = std::make_shared<EnergyRecorder>();
  sim.addRecorder(energy, 10);
  sim.run(100);
  EXPECT_EQ(calls, 101);  // once in initialize (forces at t = 0), then every step
  EXPECT_EQ(energy->rows().size(), 11u);  // step 0 + every 10
  const double m = sim.scene().particles.mass[0];
  EXPECT_NEAR(sim.scene().particles.vx[0], 1e-3 / m * 100 * 1e-6, 1e-9);
  EXPECT_THROW(sim.insertStage("nope", nullptr), grainlab::Error);
}
