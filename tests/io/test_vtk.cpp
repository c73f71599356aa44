// VTK XML writers read back with the VTK readers; .pvd collections; atomic failures.
#include <gtest/gtest.h>

#include <algorithm>

#include "grainlab/io/vtk.h"
#include "grainlab/io/volume_io.h"
#include "io_test_util.h"

using namespace grainlab;
using namespace grainlab::io;
using iotest::expectError;
using iotest::TempDir;

namespace {
bool has(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }
std::array<double, 2> rangeOf(const std::vector<std::pair<std::string, std::array<double, 2>>>& r, const std::string& n) {
  for (const auto& [k, v] : r)
    if (k == n) return v;
  ADD_FAILURE() << "no array " << n;
  return {0, 0};
}
}  // namespace

TEST(Vtk, ParticlesVtu) {
  TempDir dir;
  std::vector<Vec3> pos = {{0, 0, 0}, {1e-3, 0, 0}, {0, 2e-3, 0}, {0, 0, 3e-3}};
  std::vector<double> r = {1e-4, 2e-4, 3e-4, 4e-4};
  std::vector<Vec3> vel = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-5, 0, 0}};
  FieldData fd;
  fd.strings.emplace_back("scenario", "oedometer");
  fd.numbers.emplace_back("time", 0.5);
  std::string p = dir / "particles.vtu";
  writeParticlesVtu(p, pos, r, {DataArray::vectors("velocity", vel, "m/s"), DataArray::ints("agglomerate", {0, 0, 1, 1})}, fd);
  VtkSummary s = readVtkSummary(p);
  EXPECT_EQ(s.points, 4u);
  EXPECT_EQ(s.cells, 4u);
  EXPECT_TRUE(has(s.pointArrays, "radius"));
  EXPECT_TRUE(has(s.pointArrays, "velocity"));
  EXPECT_TRUE(has(s.pointArrays, "agglomerate"));
  EXPECT_TRUE(has(s.fieldArrays, "radius_unit"));
  EXPECT_TRUE(has(s.fieldArrays, "velocity_unit"));
  EXPECT_TRUE(has(s.fieldArrays, "grainlab_provenance"));
  EXPECT_TRUE(has(s.fieldArrays, "scenario"));
  EXPECT_TRUE(has(s.fieldArrays, "time"));
  auto rr = rangeOf(s.pointRanges, "radius");
  EXPECT_DOUBLE_EQ(rr[0], 1e-4);
  EXPECT_DOUBLE_EQ(rr[1], 4e-4);
  EXPECT_DOUBLE_EQ(rangeOf(s.pointRanges, "velocity")[0], -5);
  EXPECT_DOUBLE_EQ(s.bounds[5], 3e-3);
  // appended raw binary, zlib compressed
  std::string text = iotest::readBytes(p);
  EXPECT_NE(text.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  EXPECT_NE(text.find("<AppendedData encoding=\"raw\">"), std::string::npos);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"particles.vtu"});
}

TEST(Vtk, LinesAndTrianglesVtp) {
  TempDir dir;
  std::vector<Vec3> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  writeLinesVtp(dir / "bonds.vtp", pts, {{0, 1}, {1, 2}, {2, 3}}, {DataArray::scalars("force", {1, 2, 3}, "N")},
                {DataArray::ints("id", {0, 1, 2, 3})});
  VtkSummary s = readVtkSummary(dir / "bonds.vtp");
  EXPECT_EQ(s.points, 4u);
  EXPECT_EQ(s.cells, 3u);
  EXPECT_TRUE(has(s.cellArrays, "force"));
  EXPECT_TRUE(has(s.pointArrays, "id"));
  EXPECT_TRUE(has(s.fieldArrays, "force_unit"));
  writeTrianglesVtp(dir / "tet.vtp", pts, {{{0, 1, 2}}, {{0, 1, 3}}, {{0, 2, 3}}, {{1, 2, 3}}},
                    {DataArray::scalars("pressure", {1, 1, 1, 1}, "Pa")});
  s = readVtkSummary(dir / "tet.vtp");
  EXPECT_EQ(s.cells, 4u);
  EXPECT_TRUE(has(s.cellArrays, "pressure"));
}

TEST(Vtk, ImageDataOfEveryType) {
  TempDir dir;
  Volume<float> g = iotest::greyVolume(6, 5, 4);
  writeImageVti(dir / "g.vti", g);
  VtkSummary s = readVtkSummary(dir / "g.vti");
  EXPECT_EQ(s.points, g.size());
  EXPECT_TRUE(has(s.pointArrays, "grey"));
  auto r = rangeOf(s.pointRanges, "grey");
  EXPECT_FLOAT_EQ(static_cast<float>(r[0]), *std::min_element(g.values().begin(), g.values().end()));
  EXPECT_FLOAT_EQ(static_cast<float>(r[1]), *std::max_element(g.values().begin(), g.values().end()));
  EXPECT_NEAR(s.bounds[0], g.origin().x(), 1e-15);
  EXPECT_NEAR(s.bounds[5], g.position(0, 0, 3).z(), 1e-15);
  writeImageVti(dir / "l.vti", iotest::labelVolume());
  EXPECT_TRUE(has(readVtkSummary(dir / "l.vti").pointArrays, "label"));
  writeVolume(dir / "m.vti", Volume<std::uint8_t>(3, 3, 3, 1e-6, Vec3::Zero(), 1));
  EXPECT_TRUE(has(readVtkSummary(dir / "m.vti").pointArrays, "mask"));
}

TEST(Vtk, LabelSurfacesHaveGrainIds) {
  TempDir dir;
  LabelVolume l(20, 12, 10, 1e-5, Vec3(1e-3, 0, 0));
  for (int k = 2; k < 6; ++k)
    for (int j = 2; j < 6; ++j)
      for (int i = 2; i < 6; ++i) l(i, j, k) = 3;
  for (int k = 0; k < 10; ++k)  // touches the volume border and label 3
    for (int j = 0; j < 12; ++j)
      for (int i = 6; i < 20; ++i) l(i, j, k) = 7;
  writeLabelSurfacesVtp(dir / "s.vtp", l);
  VtkSummary s = readVtkSummary(dir / "s.vtp");
  EXPECT_GT(s.cells, 100u);
  ASSERT_TRUE(has(s.cellArrays, "grain_id"));
  auto id = rangeOf(s.cellRanges, "grain_id");
  EXPECT_EQ(id[0], 3);
  EXPECT_EQ(id[1], 7);
  EXPECT_TRUE(has(s.fieldArrays, "grain_count"));
  // closed surfaces even where label 7 touches the border: bounds reach half a voxel beyond the centres
  EXPECT_NEAR(s.bounds[0], l.position(2, 0, 0).x() - 0.5e-5, 1e-10);  // points are float32
  EXPECT_NEAR(s.bounds[1], l.position(19, 0, 0).x() + 0.5e-5, 1e-10);
  EXPECT_NEAR(s.bounds[4], l.position(0, 0, 0).z() - 0.5e-5, 1e-10);
  // no labels: a valid empty file
  writeLabelSurfacesVtp(dir / "none.vtp", LabelVolume(4, 4, 4, 1e-6));
  EXPECT_EQ(readVtkSummary(dir / "none.vtp").cells, 0u);
}

TEST(Vtk, PvdTimeSeries) {
  TempDir dir;
  std::filesystem::create_directory(dir / "frames");
  PvdWriter w(dir / "series.pvd");
  for (int f = 0; f < 3; ++f) {
    std::string p = dir / ("frames/p" + std::to_string(f) + ".vtu");
    writeParticlesVtu(p, {{0, 0, 0}}, {1e-3});
    w.add(f * 0.25, p);
    w.write();  // rewritten after every frame
  }
  w.add(0.5, dir / "frames/p2.vtu", 1);
  w.write();
  EXPECT_EQ(w.size(), 4u);
  auto e = readPvd(dir / "series.pvd");
  ASSERT_EQ(e.size(), 4u);
  EXPECT_DOUBLE_EQ(e[1].time, 0.25);
  EXPECT_EQ(e[2].file, "frames/p2.vtu");
  EXPECT_EQ(e[3].part, 1);
  for (const auto& x : e) EXPECT_EQ(readVtkSummary((dir.path() / x.file).string()).points, 1u);
}

TEST(VtkBad, BadInputAndNoPartialFiles) {
  TempDir dir;
  std::vector<Vec3> pos = {{0, 0, 0}, {1, 0, 0}};
  expectError(ErrorKind::Internal, [&] { writeParticlesVtu(dir / "a.vtu", pos, {1.0}); });
  expectError(ErrorKind::Internal, [&] { writeParticlesVtu(dir / "a.vtu", pos, {1, 1}, {DataArray::scalars("x", {1})}); });
  expectError(ErrorKind::Internal, [&] { writeLinesVtp(dir / "b.vtp", pos, {{0, 2}}); });
  expectError(ErrorKind::Internal, [&] { writeTrianglesVtp(dir / "c.vtp", pos, {{{0, 1, 5}}}); });
  expectError(ErrorKind::Value, [&] { writeParticlesVtu(dir / "d.vtu", {{0, std::nan(""), 0}}, {1.0}); });
  expectError(ErrorKind::Io, [&] { writeParticlesVtu(dir / "no/dir.vtu", pos, {1, 1}); });
  EXPECT_EQ(dir.entries(), std::vector<std::string>{});
  expectError(ErrorKind::Io, [&] { readVtkSummary(dir / "missing.vtu"); });
  iotest::writeBytes(dir / "junk.vtu", "<VTKFile type=\"UnstructuredGrid\"> broken");
  expectError(ErrorKind::Format, [&] { readVtkSummary(dir / "junk.vtu"); });
  iotest::writeBytes(dir / "junk.txt", "x");
  expectError(ErrorKind::Format, [&] { readVtkSummary(dir / "junk.txt"); });
  iotest::writeBytes(dir / "junk.pvd", "<VTKFile type=\"PolyData\"></VTKFile>");
  expectError(ErrorKind::Format, [&] { readPvd(dir / "junk.pvd"); });
}
