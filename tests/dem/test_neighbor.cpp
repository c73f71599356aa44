// Neighbour list: all touching pairs found (vs brute force), history kept across rebuilds.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "dem_test_util.h"

using namespace demtest;

TEST(Neighbor, FindsAllPairsWithinSkin) {
  Particles p;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 600; ++k) p.add(sphere({u(rng) * 0.02, u(rng) * 0.02, u(rng) * 0.01}, 4e-4 + 3e-4 * u(rng), 2650));
  NeighborList nl;
  const double skin = 2e-4;
  nl.build(p, {}, skin);
  std::set<std::pair<int, int>> got, want;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = nl.rowStart()[i]; k < nl.rowStart()[i + 1]; ++k) got.insert({static_cast<int>(i), nl.partner()[k]});
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if ((p.position(i) - p.position(j)).norm() < p.radius[i] + p.radius[j] + skin) want.insert({static_cast<int>(i), static_cast<int>(j)});
  EXPECT_EQ(got, want);
  EXPECT_FALSE(nl.needsRebuild(p, {}));
  p.x[3] += 0.6 * skin;
  EXPECT_TRUE(nl.needsRebuild(p, {}));
}

TEST(Neighbor, HistorySurvivesRebuild) {
  Particles p;
  p.add(sphere({0, 0, 0}, 1e-3, 2650));
  p.add(sphere({1.9e-3, 0, 0}, 1e-3, 2650));
  p.add(sphere({5e-3, 0, 0}, 1e-3, 2650));
  NeighborList nl;
  nl.build(p, {}, 1e-4);
  ASSERT_EQ(nl.pairCount(), 1u);
  nl.history()[0].fs[1] = 3.5;
  p.x[2] = 3.95e-3;  // comes into range of particle 1
  nl.build(p, {}, 1e-4);
  ASSERT_EQ(nl.pairCount(), 2u);
  EXPECT_EQ(nl.partner()[0], 1);
  EXPECT_DOUBLE_EQ(nl.history()[0].fs[1], 3.5);
  EXPECT_DOUBLE_EQ(nl.history()[1].fs[1], 0.0);
}
