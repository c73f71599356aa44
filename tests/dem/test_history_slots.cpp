// Effect history slots (issue 10, memory): the rolling moment lives in a separate per-pair slot array
// that exists only when an enabled contact effect declares slots (rolling_resistance: 3 doubles); the
// pair list itself keeps 4 + 24 bytes per pair. Slots are carried through in-place rebuilds (also
// through the FIFO when the list grows), start at zero for new pairs, and are cleared when a contact opens.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "dem_test_util.h"

using namespace demtest;

namespace {
using PairKey = std::pair<int, int>;
double tag(int i, int j, int q) { return 1.0 + i * 1e4 + j + 0.25 * q; }

Scene randomBox(int n, unsigned seed) {
  Scene s;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const double L = 0.012;
  for (int k = 0; k < n; ++k)
    s.addSphere(sphere({u(rng) * L, u(rng) * L, u(rng) * L}, 4e-4 + 2e-4 * u(rng), 2650,
                       0.02 * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5), 50.0 * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5)));
  s.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}, WallRole::Platen));
  return s;
}

std::unique_ptr<Simulation> boxSim(bool rolling) {
  auto sim = std::make_unique<Simulation>(randomBox(400, 5), linearLaw(1e4, 4e3, 0.4, 0.1), opts(2e-6));
  sim->addEffect(gravityEffect(9.81));
  if (rolling) {
    ParamSet p = Registry::instance().defaults(PluginKind::Effect, "rolling_resistance");
    p.set("mu_roll", 0.1);
    sim->addEffect(Registry::instance().makeEffect("rolling_resistance", p));
  }
  return sim;
}
}  // namespace

TEST(HistorySlots, PairStorageShrinksWithoutRollingResistance) {
  // the law's history is the shear force only (24 bytes); without an effect that keeps per-contact
  // state there is no slot array at all, so a pair costs 4 + 24 bytes instead of 4 + 48
  EXPECT_EQ(sizeof(ContactHistory), 3 * sizeof(double));
  auto off = boxSim(false);
  auto on = boxSim(true);
  off->initialize();
  on->initialize();
  const NeighborList& a = off->neighbors();
  const NeighborList& b = on->neighbors();
  ASSERT_EQ(a.pairCount(), b.pairCount());
  ASSERT_GT(a.pairCount(), 100u);
  EXPECT_EQ(a.historySlots(), 0);
  EXPECT_EQ(b.historySlots(), 3);
  EXPECT_EQ(a.bytesPerPair(), 28u);
  EXPECT_EQ(b.bytesPerPair(), 52u);
  EXPECT_TRUE(a.slots().empty());
  EXPECT_EQ(a.slots().capacity(), 0u) << "slot array allocated without an effect that needs it";
  EXPECT_TRUE(a.wallSlots().empty());
  EXPECT_EQ(b.slots().size(), 3 * b.pairCount());
  EXPECT_EQ(b.wallSlots().size(), 3 * b.wallParticle().size());
  // what the lists hold (capacities): the pair storage without rolling resistance is 28/52 of the one with
  const double ratio = static_cast<double>(a.pairStorageBytes()) / static_cast<double>(b.pairStorageBytes());
  EXPECT_NEAR(ratio, 28.0 / 52.0, 0.01);
  // stepping keeps it so (no slot array appears at a rebuild)
  off->run(300);
  on->run(300);
  EXPECT_GT(off->neighbors().builds(), 1u);
  EXPECT_EQ(off->neighbors().slots().capacity(), 0u);
  EXPECT_EQ(on->neighbors().slots().size(), 3 * on->neighbors().pairCount());
}

TEST(HistorySlots, RebuildCarriesSlotsOfKeptPairsAndZeroesNewOnes) {
  // NeighborList alone: tag every pair's and wall candidate's 3 slots with its key, move the particles
  // (compression: the list grows through the FIFO; jitter; expansion), rebuild, check every kept pair
  // has its tags and every new pair zeros
  Particles p;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 600; ++k) p.add(sphere({u(rng) * 0.02, u(rng) * 0.02, u(rng) * 0.012}, 3e-4 + 3e-4 * u(rng), 2650));
  const std::vector<Wall> walls{Wall::plane("floor", {0, 0, 0}, {0, 0, 1}, WallRole::Platen)};
  const double skin = 2e-4;
  NeighborList nl;
  nl.setHistorySlots(3);
  nl.build(p, walls, skin);
  ASSERT_EQ(nl.slots().size(), 3 * nl.pairCount());
  std::size_t fifoUsed = 0;
  int round = 0;
  for (double s : {0.8, 1.0, 1.3, 0.8}) {
    std::map<PairKey, int> old;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (auto k = nl.rowStart()[i]; k < nl.rowStart()[i + 1]; ++k) {
        const int j = nl.partner()[k];
        for (int q = 0; q < 3; ++q) nl.slots()[3 * k + q] = tag(static_cast<int>(i), j, q);
        nl.history()[k].fs[0] = tag(static_cast<int>(i), j, 7);
        old[{static_cast<int>(i), j}] = 1;
      }
    std::map<int, int> oldWall;
    for (std::size_t k = 0; k < nl.wallParticle().size(); ++k) {
      for (int q = 0; q < 3; ++q) nl.wallSlots()[3 * k + q] = tag(nl.wallParticle()[k], -1, q);
      oldWall[nl.wallParticle()[k]] = 1;
    }
    std::normal_distribution<double> jit(0.0, 1e-4);
    for (std::size_t k = 0; k < p.size(); ++k) {
      p.x[k] = p.x[k] * s + jit(rng);
      p.y[k] = p.y[k] * s + jit(rng);
      p.z[k] = std::abs(p.z[k] * s + jit(rng));
    }
    nl.build(p, walls, skin);
    fifoUsed = std::max(fifoUsed, nl.fifoPeak());
    ASSERT_EQ(nl.slots().size(), 3 * nl.pairCount());
    ASSERT_EQ(nl.wallSlots().size(), 3 * nl.wallParticle().size());
    std::size_t kept = 0, fresh = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (auto k = nl.rowStart()[i]; k < nl.rowStart()[i + 1]; ++k) {
        const int j = nl.partner()[k];
        const bool was = old.count({static_cast<int>(i), j}) > 0;
        kept += was;
        fresh += !was;
        EXPECT_EQ(nl.history()[k].fs[0], was ? tag(static_cast<int>(i), j, 7) : 0.0);
        for (int q = 0; q < 3; ++q)
          ASSERT_EQ(nl.slots()[3 * k + q], was ? tag(static_cast<int>(i), j, q) : 0.0)
              << "round " << round << " pair " << i << "-" << j << " slot " << q;
      }
    EXPECT_GT(kept, 0u);
    if (s < 1.0) EXPECT_GT(fresh, 0u);
    for (std::size_t k = 0; k < nl.wallParticle().size(); ++k) {
      const int i = nl.wallParticle()[k];
      for (int q = 0; q < 3; ++q) EXPECT_EQ(nl.wallSlots()[3 * k + q], oldWall.count(i) ? tag(i, -1, q) : 0.0);
    }
    ++round;
  }
  EXPECT_GT(fifoUsed, 0u) << "the growth did not go through the FIFO";
  // switching the slots off frees them
  nl.setHistorySlots(0);
  EXPECT_EQ(nl.slots().capacity(), 0u);
  nl.build(p, walls, skin);
  EXPECT_TRUE(nl.slots().empty());
}

TEST(HistorySlots, RollingMomentClearedWhenTheContactOpens) {
  // two spheres rolling against each other get a rolling moment; separated, their pair's slots are zero
  Scene s;
  const double r = 1e-3;
  s.addSphere(sphere({0, 0, 0}, r, 2650, Vec3::Zero(), Vec3(0, 0, 0)));
  s.addSphere(sphere({2 * r - 1e-5, 0, 0}, r, 2650, Vec3::Zero(), Vec3(0, 30, 0)));
  SimulationOptions o = opts(1e-7);
  o.skin = 5e-4;
  Simulation sim(std::move(s), linearLaw(1e4, 4e3, 0.4), o);
  ParamSet p = Registry::instance().defaults(PluginKind::Effect, "rolling_resistance");
  p.set("mu_roll", 0.1);
  sim.addEffect(Registry::instance().makeEffect("rolling_resistance", p));
  sim.run(20);
  ASSERT_EQ(sim.neighbors().pairCount(), 1u);
  const auto& m = sim.neighbors().slots();
  ASSERT_EQ(m.size(), 3u);
  EXPECT_GT(std::abs(m[0]) + std::abs(m[1]) + std::abs(m[2]), 0.0) << "no rolling moment";
  // pull them apart (still listed: within the skin)
  sim.scene().particles.x[1] = 2 * r + 1e-4;
  sim.scene().particles.wy[1] = 0;
  sim.scene().particles.vx[1] = 0;
  sim.run(1);
  ASSERT_EQ(sim.neighbors().pairCount(), 1u);
  EXPECT_EQ(m[0], 0.0);
  EXPECT_EQ(m[1], 0.0);
  EXPECT_EQ(m[2], 0.0);
}
