// OpenVDB conversion: dense <-> grid round trips, transform, tolerance, metadata, files.
#include <gtest/gtest.h>

#include "grainlab/io/vdb.h"
#include "grainlab/io/volume_io.h"
#include "io_test_util.h"

using namespace grainlab;
using namespace grainlab::io;
using iotest::expectError;
using iotest::TempDir;

TEST(Vdb, FloatGridRoundTripKeepsGeometry) {
  Volume<float> v = iotest::greyVolume(9, 7, 5);
  v(0, 0, 0) = 0.0f;  // background voxel stays inactive
  auto g = toFloatGrid(v);
  EXPECT_EQ(g->activeVoxelCount(), static_cast<openvdb::Index64>(v.size() - 1));
  // voxel centres keep their physical position
  for (auto ijk : {Vec3i(0, 0, 0), Vec3i(8, 6, 4), Vec3i(3, 1, 2)}) {
    openvdb::Vec3d w = g->indexToWorld(openvdb::Coord(ijk.x(), ijk.y(), ijk.z()));  // micrometres
    Vec3 p = v.position(ijk.x(), ijk.y(), ijk.z());
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(w[a] * 1e-6, p[a], 1e-15);
  }
  EXPECT_FLOAT_EQ(g->tree().getValue(openvdb::Coord(3, 1, 2)), v(3, 1, 2));
  Volume<float> r = fromFloatGrid(*g);
  iotest::expectSameGeometry(v, r);
  iotest::expectSameValues(v, r);
}

TEST(Vdb, ToleranceAndBackground) {
  Volume<float> v(10, 10, 10, 1e-6, Vec3::Zero(), 5.0f);
  v(2, 3, 4) = 5.05f;  // within tolerance of the background
  v(5, 5, 5) = 9.0f;
  ToGridOptions o;
  o.background = 5.0f;
  o.tolerance = 0.1f;
  auto g = toFloatGrid(v, o);
  EXPECT_EQ(g->activeVoxelCount(), 1u);
  Volume<float> r = fromFloatGrid(*g);
  EXPECT_EQ(r.dims(), v.dims());  // grainlab_dims metadata keeps the background margins
  EXPECT_FLOAT_EQ(r(5, 5, 5), 9.0f);
  EXPECT_FLOAT_EQ(r(2, 3, 4), 5.0f);
  EXPECT_FLOAT_EQ(r(0, 0, 0), 5.0f);
  // without the metadata: the active bounding box
  g->removeMeta("grainlab_dims");
  Volume<float> b = fromFloatGrid(*g);
  EXPECT_EQ(b.dims(), Vec3i(1, 1, 1));
  EXPECT_NEAR(b.origin().x(), 5e-6, 1e-18);
  // a grid in metres (no unit metadata, e.g. from another tool) with mm voxels
  auto m = openvdb::FloatGrid::create(0.0f);
  m->setTransform(openvdb::math::Transform::createLinearTransform(1e-3));
  m->tree().setValue(openvdb::Coord(1, 2, 3), 4.0f);
  Volume<float> mv = fromFloatGrid(*m);
  EXPECT_DOUBLE_EQ(mv.voxelSize(), 1e-3);
  EXPECT_NEAR(mv.origin().z(), 3e-3, 1e-15);
  FromGridOptions fo;
  fo.maxBytes = 100;
  g->insertMeta("grainlab_dims", openvdb::Vec3IMetadata(openvdb::Vec3i(10, 10, 10)));
  expectError(ErrorKind::Resource, [&] { fromFloatGrid(*g, fo); });
  o.tolerance = -1;
  expectError(ErrorKind::Value, [&] { toFloatGrid(v, o); });
}

TEST(Vdb, LabelGridRoundTrip) {
  LabelVolume l = iotest::labelVolume(8, 6, 5, 50);
  auto g = toInt32Grid(l);
  std::size_t nonzero = 0;
  for (auto x : l.values()) nonzero += x != 0;
  EXPECT_EQ(g->activeVoxelCount(), nonzero);
  LabelVolume r = fromInt32Grid(*g);
  iotest::expectSameGeometry(l, r);
  iotest::expectSameValues(l, r);
}

TEST(Vdb, RotatedTransformIsRefused) {
  auto g = toFloatGrid(iotest::greyVolume());
  g->transform().postRotate(0.3, openvdb::math::Z_AXIS);
  expectError(ErrorKind::Format, [&] { fromFloatGrid(*g); });
}

TEST(Vdb, FilesWithSeveralGrids) {
  TempDir dir;
  Volume<float> v = iotest::greyVolume();
  LabelVolume l = iotest::labelVolume();
  ToGridOptions a, b;
  a.name = "density";
  b.name = "grains";
  std::string p = dir / "multi.vdb";
  writeVdbFile(p, {toFloatGrid(v, a), toInt32Grid(l, b)});
  VolumeReadOptions o;
  o.dataset = "grains";
  EXPECT_EQ(probeVolume(p, o).type, VoxelType::I32);
  iotest::expectSameValues(l, readLabels(p, o));
  iotest::expectSameValues(v, readVolumeF(p));  // first float/int grid by default
  o.dataset = "nothing";
  auto e = expectError(ErrorKind::Format, [&] { readVolumeF(p, o); });
  EXPECT_NE(std::string(e.what()).find("density"), std::string::npos) << e.what();
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"multi.vdb"});
}
