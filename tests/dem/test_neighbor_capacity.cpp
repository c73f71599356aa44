// Neighbour list storage: a list that grows as a packing densifies is not re-allocated until it has
// doubled (a re-allocation holds the old and the new copy at once, which set the peak memory of long
// runs: docs/performance.md "Memory over whole runs"), and histories survive the growth.
#include <gtest/gtest.h>

#include <random>

#include "dem_test_util.h"

using namespace demtest;

namespace {
Particles cloud(double box, std::uint64_t seed, int count = 2000) {
  Particles p;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < count; ++k) p.add(sphere({u(rng) * box, u(rng) * box, u(rng) * box}, 4e-4, 2650));
  return p;
}
}  // namespace

TEST(NeighborCapacity, ListGrowingUpToTwiceItsSizeIsNotReallocated) {
  Particles p = cloud(0.03, 11);
  NeighborList nl;
  const double skin = 1e-4;
  nl.build(p, {}, skin);
  const std::size_t n0 = nl.pairCount();
  ASSERT_GT(n0, 100u);
  const auto* j0 = nl.partner().data();
  const auto* h0 = nl.history().data();
  for (std::size_t k = 0; k < nl.pairCount(); ++k) nl.history()[k].fs[0] = 1.0 + static_cast<double>(nl.partner()[k]);
  // compress the cloud about its centre until the pair count has grown by ~1.5x (< 2x)
  Particles q = p;
  double s = 1.0;
  std::size_t n1 = n0;
  while (n1 < n0 * 3 / 2) {
    s *= 0.98;
    for (std::size_t i = 0; i < q.size(); ++i) {
      q.x[i] = 0.015 + s * (p.x[i] - 0.015);
      q.y[i] = 0.015 + s * (p.y[i] - 0.015);
      q.z[i] = 0.015 + s * (p.z[i] - 0.015);
    }
    NeighborList probe;
    probe.build(q, {}, skin);
    n1 = probe.pairCount();
  }
  ASSERT_LT(n1, 2 * n0) << "test set-up: grew too far in one step";
  nl.build(q, {}, skin);
  ASSERT_EQ(nl.pairCount(), n1);
  EXPECT_EQ(nl.partner().data(), j0) << "pair list re-allocated while it grew " << double(n1) / double(n0) << "x";
  EXPECT_EQ(nl.history().data(), h0) << "history re-allocated";
  // pairs present before kept their history, new pairs start from zero
  std::size_t kept = 0, fresh = 0;
  for (std::size_t i = 0; i < q.size(); ++i)
    for (auto k = nl.rowStart()[i]; k < nl.rowStart()[i + 1]; ++k) {
      const double d = (p.position(i) - p.position(static_cast<std::size_t>(nl.partner()[k]))).norm();
      const bool before = d < 2 * 4e-4 + skin;
      if (before) {
        EXPECT_DOUBLE_EQ(nl.history()[k].fs[0], 1.0 + nl.partner()[k]);
        ++kept;
      } else {
        EXPECT_EQ(nl.history()[k].fs[0], 0.0);
        ++fresh;
      }
    }
  EXPECT_EQ(kept, n0);
  EXPECT_EQ(kept + fresh, n1);
}

TEST(NeighborCapacity, RebuildFifoHoldsOnlyTheGrowthNotACopyOfTheList) {
  // every row grows a little (uniform compression): the in-place merge keeps the entries that do not
  // fit yet in a FIFO; it must hold about the growth of a prefix, not everything that passed through it
  Particles p = cloud(0.03, 12, 20000);
  NeighborList nl;
  const double skin = 1e-4;
  nl.build(p, {}, skin);
  const std::size_t n0 = nl.pairCount();
  Particles q = p;
  for (std::size_t i = 0; i < q.size(); ++i) {
    q.x[i] = 0.015 + 0.93 * (p.x[i] - 0.015);
    q.y[i] = 0.015 + 0.93 * (p.y[i] - 0.015);
    q.z[i] = 0.015 + 0.93 * (p.z[i] - 0.015);
  }
  nl.build(q, {}, skin);
  const std::size_t n1 = nl.pairCount();
  ASSERT_GT(n1, n0 + n0 / 10) << "test set-up: the list must grow";
  // the growth is spread over the whole list; the FIFO may hold the growth plus one compaction batch
  EXPECT_LE(nl.fifoPeak(), 2 * (n1 - n0) + 2048) << "FIFO kept " << nl.fifoPeak() << " entries for a list of " << n1;
  // and the merged list equals a fresh build
  NeighborList fresh;
  fresh.build(q, {}, skin);
  EXPECT_EQ(nl.partner(), fresh.partner());
  EXPECT_EQ(nl.rowStart(), fresh.rowStart());
}
