// Instability detection (dem/stability.h): initial-packing checks, wall penetration, wall speed and
// the energy-balance kinetic-energy blow-up test — each fires on a constructed unstable case, names
// the particle/wall and what to change, and stays silent on stable runs.
#include <gtest/gtest.h>

#include <random>

#include "dem_test_util.h"
#include "grainlab/dem/checkpoint.h"
#include "grainlab/dem/stability.h"

using namespace demtest;

namespace {

Error expectThrow(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "no grainlab::Error thrown";
  return Error(ErrorKind::Internal, "none");
}

/// A 3x3x3 lattice of touching spheres (spacing 2r) resting on a floor, with a lid.
Scene lattice(double r, double squeeze) {
  Scene s;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        s.addSphere(sphere({(2 * i + 1) * r, (2 * j + 1) * r, (2 * k + 1) * r * (1 - squeeze)}, r, 2650));
  s.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}, WallRole::Platen));
  s.addWall(Wall::plane("lid", {0, 0, 6 * r}, {0, 0, -1}, WallRole::Platen));
  return s;
}

}  // namespace

TEST(Stability, GrainOverlapsNamedWithIds) {
  std::vector<Vec3> c = {{0, 0, 0}, {1.5e-3, 0, 0}, {0.5e-3, 0, 0}};
  std::vector<double> r = {1e-3, 0.4e-3, 1e-3};
  std::vector<std::int64_t> id = {10, 20, 30};
  Error e = expectThrow([&] { checkGrainOverlaps(c, r, id, 0.5, "scan_000.csv"); });
  EXPECT_EQ(e.kind(), ErrorKind::Value);
  EXPECT_EQ(e.file(), "scan_000.csv");
  EXPECT_NE(std::string(e.what()).find("grains 10 and 30"), std::string::npos) << e.what();  // overlap 1.5 r
  // 0.9 x touching: overlap 0.2 of the smaller radius is accepted (CT equivalent spheres)
  std::vector<Vec3> ok = {{0, 0, 0}, {1.8e-3, 0, 0}};
  EXPECT_NO_THROW(checkGrainOverlaps(ok, {1e-3, 1e-3}, {1, 2}, 0.5, "f"));
}

TEST(Stability, GrainOverlapGridFindsPairsAcrossCells) {
  // 2000 random non-overlapping spheres, then one clone nudged into its neighbour's place
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> c;
  std::vector<double> r;
  std::vector<std::int64_t> id;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 10; ++k) {
        c.emplace_back(i * 2.1e-3, j * 2.1e-3, k * 2.1e-3);
        r.push_back(1e-3 * (0.8 + 0.2 * u(rng)));
        id.push_back(static_cast<std::int64_t>(c.size()));
      }
  EXPECT_NO_THROW(checkGrainOverlaps(c, r, id, 0.5, "f"));
  c.emplace_back(c[555] + Vec3(0.3e-3, -0.2e-3, 0.1e-3));
  r.push_back(1e-3);
  id.push_back(99999);
  Error e = expectThrow([&] { checkGrainOverlaps(c, r, id, 0.5, "f"); });
  EXPECT_NE(std::string(e.what()).find("99999"), std::string::npos) << e.what();
}

TEST(Stability, GrainsOutsideSpecimenWalls) {
  std::vector<double> r = {0.4e-3};
  std::vector<std::int64_t> id = {7};
  // 0.75 r through the mould wall
  Error e = expectThrow([&] { checkGrainsInsideCylinder({{1.9e-3, 0, 1e-3}}, r, id, 2e-3, 0, 2e-3, 0.5, "s.csv"); });
  EXPECT_EQ(e.kind(), ErrorKind::Value);
  EXPECT_NE(std::string(e.what()).find("grain 7"), std::string::npos);
  EXPECT_NE(std::string(e.what()).find("mould wall"), std::string::npos) << e.what();
  e = expectThrow([&] { checkGrainsInsideCylinder({{0, 0, 2.1e-3}}, r, id, 2e-3, 0, 2e-3, 0.5, "s.csv"); });
  EXPECT_NE(std::string(e.what()).find("top platen"), std::string::npos) << e.what();
  // touching (or 0.1 r into) the wall is fine
  EXPECT_NO_THROW(checkGrainsInsideCylinder({{1.64e-3, 0, 0.36e-3}}, r, id, 2e-3, 0, 2e-3, 0.5, "s.csv"));
  e = expectThrow([&] { checkGrainsInsideBox({{0, 0, 0}}, r, id, Vec3(0, 0, -1), Vec3(1, 1, 1), 0.5, "s.csv"); });
  EXPECT_NE(std::string(e.what()).find("specimen.min wall (x axis)"), std::string::npos) << e.what();
}

TEST(Stability, WallPenetrationNamesParticleAndWall) {
  const double r = 1e-3;
  Scene s;
  s.addSphere(sphere({0, 0, 0.3 * r}, r, 2650));  // 0.7 r into the floor
  s.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}, WallRole::Platen));
  Simulation sim(std::move(s), linearLaw(1e4, 4e3, 0.3), opts(0));
  Error e = expectThrow([&] { checkWallPenetration(sim, 0.5); });
  EXPECT_EQ(e.kind(), ErrorKind::Unstable);
  EXPECT_EQ(e.field(), "particle 0");
  EXPECT_NE(std::string(e.what()).find("wall 'floor'"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("raise the contact stiffness"), std::string::npos) << e.what();
  EXPECT_NO_THROW(checkWallPenetration(sim, 0.8));
}

TEST(Stability, FastPlatenRefusedWithSafeSpeed) {
  const double r = 1e-3;
  Scene s = lattice(r, 0);
  s.walls[1].velocity = Vec3(0, 0, -50.0);  // 50 m/s: several % of r per step at dt ~ 1e-5 s
  Simulation sim(std::move(s), linearLaw(1e4, 4e3, 0.3), opts(0));
  StabilityMonitor& m = installStabilityMonitor(sim);
  (void)m;
  Error e = expectThrow([&] { sim.run(10); });
  EXPECT_EQ(e.kind(), ErrorKind::Unstable);
  EXPECT_EQ(e.field(), "wall 'lid'.velocity");
  EXPECT_NE(std::string(e.what()).find("lower the loading rate"), std::string::npos) << e.what();
}

TEST(Stability, KineticEnergyBlowUpCaughtBeforeNaN) {
  // compressed lattice, time step 1.5 x critical (forced), built-in checks off: the linear springs
  // amplify every step; the energy balance must stop the run while the state is still finite
  const double r = 1e-3;
  Scene s = lattice(r, 0.05);
  SimulationOptions o;
  o.checkInterval = 0;
  o.forceTimestep = true;
  {
    Simulation probe(Scene(s), linearLaw(1e4, 4e3, 0.3), SimulationOptions{});
    o.timestep = 1.5 * probe.estimateTimestep().critical;
  }
  Simulation sim(std::move(s), linearLaw(1e4, 4e3, 0.3), o);
  StabilityLimits lim;
  lim.interval = 1;
  lim.maxWallOverlapRatio = 1e9;  // isolate the energy test
  sim.initialize();                // reference energy at t = 0
  installStabilityMonitor(sim, lim);
  Error e = expectThrow([&] { sim.run(5000); });
  EXPECT_EQ(e.kind(), ErrorKind::Unstable);
  EXPECT_EQ(e.field(), "kinetic_energy");
  EXPECT_NE(std::string(e.what()).find("fastest particle id"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("lower time.safety or the time step"), std::string::npos) << e.what();
  EXPECT_LT(sim.stepCount(), 5000);
  for (double v : sim.scene().particles.vx) EXPECT_TRUE(std::isfinite(v));
}

TEST(Stability, StableCompressionIsNotFlagged) {
  // the same lattice squeezed by a slowly moving lid, damped, at the default safe time step:
  // the monitor must never fire and the kinetic energy stays below the supplied-energy bound
  const double r = 1e-3;
  Scene s = lattice(r, 0.02);
  s.walls[1].velocity = Vec3(0, 0, -0.01);
  SimulationOptions o;
  o.localDamping = 0.3;
  Simulation sim(std::move(s), linearLaw(1e4, 4e3, 0.3), o);
  StabilityLimits lim;
  lim.interval = 10;
  StabilityMonitor& m = installStabilityMonitor(sim, lim);
  EXPECT_NO_THROW(sim.run(3000));
  const auto e = sim.energy();
  EXPECT_LE(e.kineticTranslational + e.kineticRotational, m.suppliedEnergyBound());
  EXPECT_GT(m.wallWork(), 0.0);
}

TEST(Stability, MonitorStateSurvivesCheckpointRestart) {
  // the monitor's bound (reference energy + wall work so far) must continue across a restart: a run
  // resumed from a mid-run checkpoint ends with the same bits of wall work as the uninterrupted run
  const double r = 1e-3;
  auto build = [&](StabilityMonitor*& mon) {
    Scene s = lattice(r, 0.02);
    s.walls[1].velocity = Vec3(0, 0, -0.01);
    SimulationOptions o;
    o.localDamping = 0.3;
    auto sim = std::make_unique<Simulation>(std::move(s), linearLaw(1e4, 4e3, 0.3), o);
    sim->initialize();
    StabilityLimits lim;
    lim.interval = 10;
    mon = &installStabilityMonitor(*sim, lim);
    return sim;
  };
  StabilityMonitor* ma = nullptr;
  auto a = build(ma);
  a->run(2000);
  StabilityMonitor* mb = nullptr;
  auto b = build(mb);
  b->run(1000);
  const std::string path = ::testing::TempDir() + "stability_monitor_ckpt.h5";
  writeCheckpoint(path, *b, {});
  StabilityMonitor* mc = nullptr;
  auto c = build(mc);
  restoreCheckpoint(path, *c);
  EXPECT_EQ(mc->wallWork(), mb->wallWork());
  EXPECT_EQ(mc->suppliedEnergyBound(), mb->suppliedEnergyBound());
  c->run(1000);
  EXPECT_GT(ma->wallWork(), 0.0);
  EXPECT_EQ(mc->wallWork(), ma->wallWork());
  EXPECT_EQ(mc->suppliedEnergyBound(), ma->suppliedEnergyBound());
  EXPECT_EQ(compareState(*a, *c), "");
  std::remove(path.c_str());
  // a state vector that does not fit (wrong wall count) is a Format error, not a silent mix-up
  std::vector<double> st = ma->saveState();
  st.pop_back();
  Error e = expectThrow([&] { mc->restoreState(st); });
  EXPECT_EQ(e.kind(), ErrorKind::Format);
}
