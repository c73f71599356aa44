// Bad stacks through the imaging chain (issue 3): wrong dimensions, truncated files, all-zero,
// single grain, NaN / Inf. Each gives one clear grainlab::Error or a sensible empty result.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "grainlab/core/error.h"
#include "grainlab/imaging/contacts.h"
#include "grainlab/imaging/grain_table.h"
#include "grainlab/imaging/segment.h"
#include "grainlab/imaging/track.h"
#include "grainlab/io/volume_io.h"

using namespace grainlab;
using namespace grainlab::imaging;
namespace fs = std::filesystem;

namespace {
struct TempDir {
  fs::path p;
  TempDir() {
    p = fs::temp_directory_path() / ("grainlab_imaging_bad_" + std::to_string(::getpid()));
    fs::create_directories(p);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(p, ec);
  }
};

Volume<float> ball(int n, double r) {
  Volume<float> v(n, n, n, 1e-5, Vec3::Zero(), 0.f);
  const Vec3 c = Vec3::Constant(0.5 * (n - 1));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) v(i, j, k) = (Vec3(i, j, k) - c).norm() < r ? 1.f : 0.f;
  return v;
}

/// Runs `f`, expects a grainlab::Error whose message contains every string of `needles`.
template <class F>
void expectError(F&& f, std::initializer_list<std::string> needles) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const auto& s : needles) EXPECT_NE(msg.find(s), std::string::npos) << "'" << s << "' not in: " << msg;
  }
}
}  // namespace

TEST(BadStacks, TruncatedAndWrongDimensionFilesAreClearErrors) {
  TempDir tmp;
  const Volume<float> v = ball(24, 7);
  // truncated NRRD: header intact, half of the voxel bytes missing
  const std::string nrrd = (tmp.p / "cut.nrrd").string();
  io::writeVolume(nrrd, v);
  fs::resize_file(nrrd, fs::file_size(nrrd) - v.size() * sizeof(float) / 2);
  expectError([&] { io::readVolumeF(nrrd); }, {"cut.nrrd"});
  // truncated raw: dims given, bytes short
  const std::string raw = (tmp.p / "short.raw").string();
  {
    std::ofstream f(raw, std::ios::binary);
    f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float) - 100));
  }
  io::VolumeReadOptions ro;
  ro.rawDims = Vec3i(24, 24, 24);
  ro.rawType = io::VoxelType::F32;
  expectError([&] { io::readVolumeF(raw, ro); }, {"short.raw"});
  // wrong dimensions: the same bytes read as a larger volume, and a headerless raw without dims
  ro.rawDims = Vec3i(24, 24, 25);
  expectError([&] { io::readVolumeF(raw, ro); }, {"short.raw"});
  EXPECT_THROW(io::readVolumeF(raw), Error);
  // a file that is not a volume at all
  const std::string junk = (tmp.p / "junk.nrrd").string();
  {
    std::ofstream f(junk);
    f << "this is not a volume\n";
  }
  expectError([&] { io::readVolumeF(junk); }, {"junk.nrrd"});
}

TEST(BadStacks, MismatchedDimensionsBetweenGreyAndLabels) {
  const Volume<float> g = ball(24, 7);
  SegmentResult s = segmentGrains(g);
  ASSERT_EQ(s.report.regions, 1);
  Volume<float> other(24, 24, 23, 1e-5, Vec3::Zero(), 0.f);
  EXPECT_THROW(measureGrains(s.labels, {}, &other), Error);
  EXPECT_THROW(findContacts(s.labels, {}, &other), Error);
  EXPECT_THROW(trackGrains(s.labels, s.labels, {}, &other, &g), Error);
  EXPECT_THROW(trackGrains(s.labels, s.labels, {}, &g, &other), Error);
}

TEST(BadStacks, DegenerateVolumesGiveEmptyResults) {
  // all-zero and constant volumes, a single voxel, a flat 1-voxel slab: no grains, no crash
  for (const Vec3i& d : {Vec3i(20, 20, 20), Vec3i(1, 1, 1), Vec3i(16, 16, 1), Vec3i(1, 30, 30)}) {
    for (float value : {0.f, 3.f}) {
      Volume<float> v(d.x(), d.y(), d.z(), 1e-5, Vec3::Zero(), value);
      SegmentResult r = segmentGrains(v);
      EXPECT_EQ(r.report.regions, 0) << d.transpose() << " value " << value;
      auto grains = measureGrains(r.labels, {}, &v);
      EXPECT_TRUE(grains.empty());
      EXPECT_TRUE(findContacts(r.labels, {}, &v).empty());
      TrackResult t = trackGrains(r.labels, r.labels, {}, &v, &v);
      EXPECT_TRUE(t.tracks.empty());
      EXPECT_EQ(grainTable(grains, r.labels).rows(), 0u);
    }
  }
}

TEST(BadStacks, SingleGrainIsOneRowWithoutContacts) {
  const Volume<float> g = ball(32, 9);
  SegmentResult r = segmentGrains(g);
  ASSERT_EQ(r.report.regions, 1);
  auto grains = measureGrains(r.labels, {}, &g);
  ASSERT_EQ(grains.size(), 1u);
  EXPECT_NEAR(grains[0].equivalentRadius / 1e-5, 9.0, 0.5);
  auto contacts = findContacts(r.labels, {}, &g);
  EXPECT_TRUE(contacts.empty());
  EXPECT_EQ(setCoordination(grains, contacts), 0.0);
  EXPECT_EQ(grainTable(grains, r.labels).rows(), 1u);
  // tracked onto itself: identity motion
  TrackResult t = trackGrains(r.labels, r.labels, {}, &g, &g);
  ASSERT_EQ(t.tracks.size(), 1u);
  EXPECT_LT(t.tracks[0].translation.norm() / 1e-5, 1e-3);
  EXPECT_LT(t.tracks[0].rotationDeg, 0.01);
}

TEST(BadStacks, NanAndInfAreValueErrorsNamingTheVoxel) {
  for (float bad : {std::nanf(""), INFINITY, -INFINITY}) {
    Volume<float> g = ball(20, 6);
    g(2, 17, 9) = bad;
    try {
      segmentGrains(g);
      ADD_FAILURE() << "no error for " << bad;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::Value);
      EXPECT_NE(std::string(e.what()).find("voxel (2, 17, 9)"), std::string::npos) << e.what();
    }
  }
}
