#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "grainlab/core/error.h"
#include "grainlab/fusion/assignment.h"
#include "grainlab/fusion/matching.h"

using namespace grainlab;
using namespace grainlab::fusion;

TEST(Assignment, MatchesBruteForceOnSmallMatrices) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 1 + trial % 5, m = n + trial % 3;
    std::vector<double> c(n * m);
    for (double& x : c) x = u(rng);
    const AssignmentResult r = solveAssignment(c, n, m);
    // brute force over permutations of columns
    std::vector<int> cols(m);
    for (int j = 0; j < m; ++j) cols[j] = j;
    double best = 1e300;
    do {
      double s = 0;
      for (int i = 0; i < n; ++i) s += c[i * m + cols[i]];
      best = std::min(best, s);
    } while (std::next_permutation(cols.begin(), cols.end()));
    EXPECT_NEAR(r.totalCost, best, 1e-9);
    // transposed problem: same optimum
    std::vector<double> t(n * m);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) t[j * n + i] = c[i * m + j];
    EXPECT_NEAR(solveAssignment(t, m, n).totalCost, best, 1e-9);
  }
}

TEST(Assignment, GatingLeavesExpensivePairsUnassigned) {
  // 2x2: pair (0,0) cheap, (1,1) above the gate -> row 1 and column 1 unassigned.
  const std::vector<double> c{1.0, 50.0, 50.0, 30.0};
  const AssignmentResult r = solveGatedAssignment(c, 2, 2, 10.0);
  EXPECT_EQ(r.rowToCol[0], 0);
  EXPECT_EQ(r.rowToCol[1], -1);
  EXPECT_EQ(r.colToRow[1], -1);
  EXPECT_THROW(solveAssignment({1.0, std::nan("")}, 1, 2), Error);
  EXPECT_THROW(solveAssignment({kForbidden, kForbidden}, 2, 1), Error);
  EXPECT_THROW(solveGatedAssignment({1.0}, 1, 1, 0.0), Error);
}

namespace {

struct Synthetic {
  std::vector<CtGrain> ct;
  std::vector<XrdGrain> xrd;
  std::vector<int> truthXrdOfCt;  // -1 if missing in xrd
};

// A grain table: ~ 8x8x5 grains on a jittered lattice (voxel = 1 unit, radius 6..11 voxels),
// diffraction: centroid + isotropic noise with |noise| uniform in [1,3] voxels, intensity =
// k V (1 + 15 % noise), 10 % of the grains missing on either side, frame shift t.
Synthetic makeSynthetic(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> nd(0, 1);
  Synthetic s;
  std::vector<CtGrain> all;
  int id = 1;
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        CtGrain g;
        g.id = id++;
        g.centroid = Vec3(i * 20.0, j * 20.0, k * 20.0) + 3.0 * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
        const double r = 6 + 5 * u(rng);
        g.volume = 4.0 / 3.0 * std::numbers::pi * r * r * r;
        all.push_back(g);
      }
  const Vec3 shift(4.0, -2.5, 7.0);
  const double k = 37.0;
  std::vector<int> xrdIndexOfAll(all.size(), -1);
  for (std::size_t a = 0; a < all.size(); ++a) {
    if (u(rng) < 0.1) continue;  // not indexed by diffraction
    XrdGrain x;
    x.id = 1000 + static_cast<int>(a);
    Vec3 dir(nd(rng), nd(rng), nd(rng));
    dir.normalize();
    x.centroid = all[a].centroid + shift + (1.0 + 2.0 * u(rng)) * dir;
    const double I = k * all[a].volume * std::max(0.2, 1.0 + 0.15 * nd(rng));
    x.ringIntensity = {0.5 * I, 0.3 * I, 0.2 * I};
    xrdIndexOfAll[a] = static_cast<int>(s.xrd.size());
    s.xrd.push_back(x);
  }
  for (std::size_t a = 0; a < all.size(); ++a) {
    if (u(rng) < 0.1) continue;  // not segmented in CT
    s.ct.push_back(all[a]);
    s.truthXrdOfCt.push_back(xrdIndexOfAll[a]);
  }
  // shuffle the diffraction list (order carries no information)
  std::vector<int> perm(s.xrd.size());
  for (std::size_t q = 0; q < perm.size(); ++q) perm[q] = static_cast<int>(q);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<XrdGrain> sh(s.xrd.size());
  std::vector<int> newIndex(s.xrd.size());
  for (std::size_t q = 0; q < perm.size(); ++q) { sh[q] = s.xrd[perm[q]]; newIndex[perm[q]] = static_cast<int>(q); }
  s.xrd = sh;
  for (int& t : s.truthXrdOfCt)
    if (t >= 0) t = newIndex[t];
  return s;
}

}  // namespace

TEST(Matching, SyntheticGrainTableAtLeast97PercentCorrect) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Synthetic s = makeSynthetic(seed);
    const MatchResult r = matchGrains(s.ct, s.xrd);
    int correctPairs = 0, wrongPairs = 0, correctUnmatched = 0, truthUnmatched = 0;
    for (std::size_t i = 0; i < s.ct.size(); ++i) {
      const int t = s.truthXrdOfCt[i], got = r.ctToXrd[i];
      if (t < 0) { ++truthUnmatched; if (got < 0) ++correctUnmatched; }
      else if (got == t) ++correctPairs;
      else if (got >= 0) ++wrongPairs;
    }
    int truthPairs = static_cast<int>(s.ct.size()) - truthUnmatched;
    // decisions right: correct pairs + CT grains correctly reported unmatched, over all CT grains
    const double acc = double(correctPairs + correctUnmatched) / s.ct.size();
    std::printf("seed %d: %zu CT, %zu XRD, %d true pairs: %d correct, %d wrong; %d/%d unmatched reported; "
                "accuracy %.3f; k %.2f (true 37), sigma_x %.2f, sigma_I %.3f, t (%.2f %.2f %.2f)\n",
                int(seed), s.ct.size(), s.xrd.size(), truthPairs, correctPairs, wrongPairs, correctUnmatched,
                truthUnmatched, acc, r.intensityPerVolume, r.positionSigma, r.logIntensitySigma, r.translation.x(),
                r.translation.y(), r.translation.z());
    EXPECT_GE(double(correctPairs) / truthPairs, 0.97);
    EXPECT_GE(acc, 0.97);
    EXPECT_NEAR(r.intensityPerVolume, 37.0, 0.05 * 37.0);
    EXPECT_NEAR(r.translation.x(), 4.0, 0.5);
    EXPECT_EQ(r.unmatchedCt.size() + r.pairs.size(), s.ct.size());
    EXPECT_EQ(r.unmatchedXrd.size() + r.pairs.size(), s.xrd.size());
    // Confidence: correct pairs are confident on average.
    double confSum = 0;
    for (const MatchPair& p : r.pairs) {
      EXPECT_GE(p.confidence, 0.0);
      EXPECT_LE(p.confidence, 1.0);
      confSum += p.confidence;
    }
    EXPECT_GT(confSum / r.pairs.size(), 0.9);
  }
}

TEST(Matching, BadInputNamesTheGrain) {
  std::vector<CtGrain> ct(1);
  ct[0].id = 42;
  ct[0].volume = -1;
  std::vector<XrdGrain> x(1);
  x[0].intensity = 1;
  try {
    matchGrains(ct, x);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "volume");
    EXPECT_NE(std::string(e.what()).find("42"), std::string::npos);
  }
  ct[0].volume = 1;
  x[0].intensity = 0;
  EXPECT_THROW(matchGrains(ct, x), Error);
}

TEST(Matching, MultiLayerGrainsAreMerged) {
  // A grain cut by two beam heights appears in layers 0 and 1 with the same orientation.
  std::vector<XrdGrain> g(3);
  g[0].layer = 0; g[0].centroid = Vec3(0, 0, 9); g[0].intensity = 60; g[0].ringIntensity = {60};
  g[1].layer = 1; g[1].centroid = Vec3(0.5, 0, 11); g[1].intensity = 40; g[1].ringIntensity = {40};
  g[2].layer = 1; g[2].centroid = Vec3(30, 0, 11); g[2].intensity = 50;  // another grain
  const Eigen::AngleAxisd rot(0.5, Vec3::UnitZ());
  g[2].U = rot.toRotationMatrix();
  LayerMergeOptions o;
  o.distanceTolerance = 5;
  std::vector<std::vector<int>> from;
  const auto m = mergeLayers(g, {}, o, &from);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(from[0], (std::vector<int>{0, 1}));
  EXPECT_DOUBLE_EQ(m[0].totalIntensity(), 100.0);
  EXPECT_NEAR(m[0].centroid.z(), 0.6 * 9 + 0.4 * 11, 1e-12);
  EXPECT_EQ(m[0].layer, 0);
  // Misoriented parts are not merged.
  g[1].U = rot.toRotationMatrix();
  EXPECT_EQ(mergeLayers(g, {}, o).size(), 3u);
  o.distanceTolerance = 0;
  EXPECT_THROW(mergeLayers(g, {}, o), Error);
}

TEST(Matching, TrackingThroughFractureLargestFragmentKeepsId) {
  std::vector<CtGrain> prev(3), next(4);
  for (int i = 0; i < 3; ++i) {
    prev[i].id = 10 + i;
    prev[i].centroid = Vec3(30.0 * i, 0, 0);
    prev[i].volume = 1000;
  }
  const Vec3 shift(0, 0, -2);
  next[0] = {0, prev[0].centroid + shift, 990};
  next[1] = {0, prev[1].centroid + shift + Vec3(-2, 0, 0), 400};  // grain 11 broke into 400 + 550
  next[2] = {0, prev[1].centroid + shift + Vec3(2.5, 0, 0), 550};
  next[3] = {0, prev[2].centroid + shift + Vec3(0.3, 0, 0), 1010};
  const TrackResult r = trackGrains(prev, next);
  EXPECT_EQ(r.identity[0], 10);
  EXPECT_EQ(r.identity[3], 12);
  EXPECT_EQ(r.identity[2], 11);  // the largest fragment keeps the identity
  EXPECT_GT(r.identity[1], 12);  // the smaller one is new
  EXPECT_EQ(r.parent[1], 1);
  EXPECT_EQ(r.fragment[1], 1);
  EXPECT_EQ(r.fragment[2], 1);
  EXPECT_EQ(r.fragment[0], 0);
  EXPECT_TRUE(r.lost.empty());
  EXPECT_NEAR(r.shift.z(), -2.0, 1e-9);
}
