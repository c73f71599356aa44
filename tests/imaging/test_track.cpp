// Tests for grainlab/imaging/track.h on a synthetic pair of scans with known rigid motions and a split grain.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "grainlab/core/error.h"
#include "grainlab/imaging/motion_bound.h"
#include "grainlab/imaging/segment.h"
#include "grainlab/imaging/synth.h"
#include "grainlab/imaging/track.h"

using namespace grainlab;
using namespace grainlab::imaging;

TEST(Track, EllipsoidsTranslationRotationAndFracture) {
  // Issue-3 tracking targets on a phantom inside the "Done when" range (radii 14-18 voxels, SNR 5);
  // the >= 200-grain statistics are in bench/imaging (bench_imaging_track) and docs/imaging.md.
  SynthOptions so;
  so.grainCount = 30;
  so.radiusMin = 14;
  so.radiusMax = 18;
  so.shape = GrainShape::Ellipsoid;
  so.aspectMax = 1.7;
  so.snr = 5;
  so.fragments = 2;
  so.seed = 11;
  SynthResult s = synthesizePacking(so);
  const double h = so.voxelSize;
  // no interface merging: a fresh fracture pressed against a neighbour would be re-joined to it
  SegmentOptions sg;
  sg.watershed.mergeRatio = 0;
  SegmentResult a = segmentGrains(s.scan0.grey, sg), b = segmentGrains(s.scan1.grey, sg);
  auto m0 = matchLabelsByOverlap(s.scan0.labels, a.labels), m1 = matchLabelsByOverlap(s.scan1.labels, b.labels);
  TrackResult tr = trackGrains(a.labels, b.labels, {}, &s.scan0.grey, &s.scan1.grey);
  std::map<int, const GrainTrack*> byId0;
  for (const auto& t : tr.tracks) byId0[t.id0] = &t;
  int checkedT = 0, checkedR = 0, fracturedOk = 0;
  double maxT = 0, maxR = 0, sumZ = 0, maxBound = 0, sumRatio = 0;
  for (std::size_t n = 0; n < s.motions.size(); ++n) {
    const SynthMotion& mo = s.motions[n];
    const SynthGrain& g = s.scan0.grains[n];
    if (!m0.count(mo.id)) continue;
    const GrainTrack& t = *byId0.at(m0.at(mo.id));
    if (mo.fractured) {
      EXPECT_TRUE(t.fractured) << "grain " << mo.id;
      EXPECT_EQ(t.fragments.size(), mo.fragmentIds.size());
      // fragments are the segmented labels of the truth fragments
      for (int f : mo.fragmentIds) {
        EXPECT_TRUE(m1.count(f)) << "fragment " << f << " not segmented one-to-one";
        if (!m1.count(f)) continue;
        EXPECT_NE(std::find(t.fragments.begin(), t.fragments.end(), m1.at(f)), t.fragments.end());
      }
      fracturedOk += t.fractured && t.fragments.size() == mo.fragmentIds.size();
      continue;
    }
    if (g.touchesBoundary) continue;
    EXPECT_TRUE(m1.count(mo.id)) << "grain " << mo.id << " not segmented one-to-one in scan 1";
    if (!m1.count(mo.id)) continue;
    EXPECT_EQ(t.id1, m1.at(mo.id));
    // truth displacement of the centroid: t + (R - I)(centroid - centre)
    Vec3 truthT = mo.translation + (mo.rotation.toRotationMatrix() - Mat3::Identity()) * (g.centroid - g.centre);
    double et = (t.translation - truthT).norm() / h;
    maxT = std::max(maxT, et);
    ++checkedT;
    // rotation error for clearly non-spherical grains (axis ratios > 1.15)
    Vec3 ax = g.radii;
    std::sort(ax.data(), ax.data() + 3);
    if (ax[2] / ax[1] > 1.15 && ax[1] / ax[0] > 1.15) {
      double er = Eigen::AngleAxisd(t.rotation * mo.rotation.inverse()).angle() * 180.0 / 3.14159265358979323846;
      maxR = std::max(maxR, er);
      ++checkedR;
      ASSERT_GT(t.rotationSigmaDeg, 0.0);
      sumZ += er / t.rotationSigmaDeg;
      // Cramer-Rao bound of this grain (isolated ellipsoid): RMS error of an ideal unbiased tracker
      const auto bound = ellipsoidMotionBound(g.radii / h, so.grainValue - so.backgroundValue,
                                              std::abs(so.grainValue - so.backgroundValue) / so.snr,
                                              std::sqrt(so.blurSigma * so.blurSigma + 1.0 / 12));
      const double rmsBound = std::sqrt(bound.topLeftCorner<3, 3>().trace()) * 180.0 / 3.14159265358979323846;
      maxBound = std::max(maxBound, rmsBound);
      sumRatio += er / rmsBound;
    }
  }
  std::printf("tracked %d (max translation error %.3f vox), rotations %d (max error %.3f deg, mean error/sigma %.2f, "
              "Cramer-Rao RMS max %.3f deg, mean error/bound %.2f), lost %zu appeared %zu\n",
              checkedT, maxT, checkedR, maxR, sumZ / std::max(1, checkedR), maxBound, sumRatio / std::max(1, checkedR),
              tr.lost.size(), tr.appeared.size());
  EXPECT_GE(checkedT, 25);
  EXPECT_GE(checkedR, 5);
  EXPECT_LT(maxT, 0.3);  // issue target
  EXPECT_LT(maxR, 1.0);  // issue target (non-spherical: both axis ratios > 1.15)
  // the reported noise sigma is the right size: |error| / sigma of a 3-D rotation error ~ chi(3), mean 1.6
  EXPECT_GT(sumZ / checkedR, 0.5);
  EXPECT_LT(sumZ / checkedR, 4.0);
  // near-efficient: an ideal unbiased tracker has mean |error| / RMS bound ~ 0.9 (0.74 measured)
  EXPECT_LT(sumRatio / checkedR, 1.5);
  EXPECT_GT(sumRatio / checkedR, 0.2);
  EXPECT_EQ(fracturedOk, 1);
  EXPECT_TRUE(tr.lost.empty());
  EXPECT_TRUE(tr.appeared.empty());
}

TEST(Track, LostGrainAndEmptyScans) {
  LabelVolume a(30, 30, 30, 1e-5, Vec3::Zero(), 0), b = a;
  for (int k = 0; k < 30; ++k)
    for (int j = 0; j < 30; ++j)
      for (int i = 0; i < 30; ++i) {
        if ((Vec3(i, j, k) - Vec3(8, 8, 8)).norm() < 5) { a(i, j, k) = 1; }
        if ((Vec3(i, j, k) - Vec3(9, 8, 8)).norm() < 5) { b(i, j, k) = 4; }
        if ((Vec3(i, j, k) - Vec3(20, 20, 20)).norm() < 5) a(i, j, k) = 2;
      }
  TrackResult r = trackGrains(a, b);
  ASSERT_EQ(r.tracks.size(), 2u);
  EXPECT_EQ(r.tracks[0].id1, 4);
  EXPECT_NEAR(r.tracks[0].translation.x() / 1e-5, 1.0, 0.2);
  ASSERT_EQ(r.lost.size(), 1u);
  EXPECT_EQ(r.lost[0], 2);
  LabelVolume empty(30, 30, 30, 1e-5, Vec3::Zero(), 0);
  EXPECT_TRUE(trackGrains(empty, b).tracks.empty());
  LabelVolume other(30, 30, 30, 2e-5, Vec3::Zero(), 0);
  EXPECT_THROW(trackGrains(a, other), Error);
}
