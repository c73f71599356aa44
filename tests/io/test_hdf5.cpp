// HDF5 files: volumes, tables, arrays, attributes, provenance, atomic commit, bad input.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "grainlab/core/json.h"
#include "grainlab/core/provenance.h"
#include "grainlab/io/hdf5.h"
#include "io_test_util.h"

using namespace grainlab;
using namespace grainlab::io;
using iotest::expectError;
using iotest::TempDir;

TEST(Hdf5, VolumesOfEveryTypeWithAttributes) {
  TempDir dir;
  std::string p = dir / "v.h5";
  Volume<float> g = iotest::greyVolume();
  LabelVolume l = iotest::labelVolume();
  Volume<std::uint8_t> m(3, 4, 5, 1e-6, Vec3(1, 2, 3));
  Volume<std::uint16_t> u(3, 4, 5, 2e-6);
  for (std::size_t n = 0; n < m.size(); ++n) {
    m[n] = static_cast<std::uint8_t>(n);
    u[n] = static_cast<std::uint16_t>(n * 1000);
  }
  {
    H5File f(p, H5File::Mode::Create);
    f.writeVolume("/volume", g);
    f.writeVolume("/seg/labels", l);  // intermediate group created
    f.writeVolume("mask", m);
    f.setCompression(0);
    f.writeVolume("/u16", u);
    f.commit();
  }
  H5File f(p, H5File::Mode::Read);
  EXPECT_TRUE(f.exists("/seg"));
  EXPECT_TRUE(f.exists("/seg/labels"));
  EXPECT_FALSE(f.exists("/seg/nothing"));
  EXPECT_FALSE(f.exists("/nothing/deeper"));
  auto rg = f.readVolume<float>("/volume");
  iotest::expectSameGeometry(g, rg);
  iotest::expectSameValues(g, rg);
  auto rl = f.readVolume<std::int32_t>("/seg/labels");
  iotest::expectSameValues(l, rl);
  iotest::expectSameGeometry(l, rl);
  iotest::expectSameValues(m, f.readVolume<std::uint8_t>("/mask"));
  iotest::expectSameValues(u, f.readVolume<std::uint16_t>("/u16"));
  iotest::expectSameValues(u, f.readVolume<float>("/u16"));  // converted on read
  EXPECT_EQ(f.vectorAttribute("/volume", "voxel_size"), (std::vector<double>{2.5e-6, 3e-6, 4e-6}));
  EXPECT_EQ(f.vectorAttribute("/volume", "origin"), (std::vector<double>{1e-3, -2e-3, 5e-4}));
  EXPECT_EQ(f.stringAttribute("/volume", "unit"), "m");
  EXPECT_EQ(f.list("/"), (std::vector<std::string>{"mask", "seg", "u16", "volume"}));
}

TEST(Hdf5, TablesWithUnits) {
  TempDir dir;
  std::string p = dir / "t.h5";
  Table t({"id", "volume", "x"});
  t.addRow({1, 2.5e-12, 0.001});
  t.addRow({2, 3.5e-12, -0.002});
  t.addRow({3, 1e-300, 1e300});
  {
    H5File f(p, H5File::Mode::Create);
    f.writeTable("/grains", t, {"", "m^3", "m"});
    f.writeTable("/empty", Table({"a", "b"}));
    f.commit();
  }
  H5File f(p, H5File::Mode::Read);
  Table r = f.readTable("/grains");
  ASSERT_EQ(r.columns(), t.columns());
  ASSERT_EQ(r.rows(), 3u);
  for (const auto& c : t.columns()) EXPECT_EQ(r.col(c), t.col(c)) << c;
  EXPECT_EQ(f.stringAttribute("/grains", "columns"), "id,volume,x");
  EXPECT_EQ(f.stringAttribute("/grains/volume", "unit"), "m^3");
  EXPECT_EQ(f.stringAttribute("/grains/id", "unit"), "");
  EXPECT_EQ(f.numberAttribute("/grains", "rows"), 3.0);
  Table e = f.readTable("/empty");
  EXPECT_EQ(e.cols(), 2u);
  EXPECT_EQ(e.rows(), 0u);
}

TEST(Hdf5, SimulationHistoryArraysAndAttributes) {
  TempDir dir;
  std::string p = dir / "history.h5";
  {
    H5File f(p, H5File::Mode::Create);
    for (int frame = 0; frame < 3; ++frame) {
      std::string g = fmt::format("/frames/{:06d}", frame);
      f.createGroup(g);
      f.setAttribute(g, "time", frame * 1e-4);
      std::vector<double> pos(4 * 3);
      for (std::size_t i = 0; i < pos.size(); ++i) pos[i] = frame + 0.1 * static_cast<double>(i);
      f.writeArray(g + "/positions", pos, {4, 3});
      f.setAttribute(g + "/positions", "unit", "m");
    }
    Table energy({"time", "kinetic"});
    energy.addRow({0, 1.5});
    f.writeTable("/energy", energy, {"s", "J"});
    f.setAttribute("/", "scenario", "oedometer");
    f.setAttribute("/", "seed", 42.0);
    f.setAttribute("/", "seed", 43.0);  // overwrite
    f.writeProvenance();
    f.commit();
  }
  H5File f(p, H5File::Mode::Read);
  EXPECT_EQ(f.list("/frames"), (std::vector<std::string>{"000000", "000001", "000002"}));
  std::vector<std::size_t> shape;
  auto pos = f.readArray("/frames/000002/positions", &shape);
  EXPECT_EQ(shape, (std::vector<std::size_t>{4, 3}));
  EXPECT_DOUBLE_EQ(pos[11], 2 + 1.1);
  EXPECT_DOUBLE_EQ(f.numberAttribute("/frames/000001", "time"), 1e-4);
  EXPECT_EQ(f.stringAttribute("/", "scenario"), "oedometer");
  EXPECT_EQ(f.numberAttribute("/", "seed"), 43.0);
  EXPECT_TRUE(f.hasAttribute("/", "grainlab_version"));
  EXPECT_FALSE(f.hasAttribute("/", "nope"));
  EXPECT_FALSE(f.hasAttribute("/missing", "nope"));
  EXPECT_EQ(f.stringAttribute("/", "grainlab_version"), std::string(version()));
  EXPECT_FALSE(f.stringAttribute("/", "created").empty());
  EXPECT_TRUE(f.hasAttribute("/", "command_line"));
  Json in = Json::parse(f.stringAttribute("/", "inputs"));
  EXPECT_TRUE(in.is_array());
}

TEST(Hdf5, UncommittedFileLeavesNothing) {
  TempDir dir;
  {
    H5File f(dir / "x.h5", H5File::Mode::Create);
    f.writeArray("/a", {1, 2, 3}, {3});
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{});
  try {
    H5File f(dir / "y.h5", H5File::Mode::Create);
    f.writeArray("/a", {1, 2, 3}, {2, 2});  // shape mismatch
    f.commit();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Internal);
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{});
  expectError(ErrorKind::Io, [&] { H5File f(dir / "no/such/dir.h5", H5File::Mode::Create); });
}

TEST(Hdf5Bad, MissingThingsNameFileAndObject) {
  TempDir dir;
  std::string p = dir / "a.h5";
  {
    H5File f(p, H5File::Mode::Create);
    f.writeArray("/flat", {1, 2, 3, 4}, {2, 2});
    f.createGroup("/g");
    f.commit();
  }
  H5File f(p, H5File::Mode::Read);
  auto e = expectError(ErrorKind::Format, [&] { f.readVolume<float>("/volume"); });
  EXPECT_EQ(e.file(), p);
  EXPECT_EQ(e.field(), "/volume");
  e = expectError(ErrorKind::Format, [&] { f.readArray("/nope"); });
  EXPECT_EQ(e.field(), "/nope");
  expectError(ErrorKind::Format, [&] { f.readVolume<float>("/flat"); });  // rank 2
  expectError(ErrorKind::Format, [&] { f.readVolume<float>("/g"); });     // a group
  expectError(ErrorKind::Format, [&] { f.readTable("/g"); });             // no columns attribute
  expectError(ErrorKind::Format, [&] { f.stringAttribute("/g", "x"); });
  expectError(ErrorKind::Format, [&] { f.numberAttribute("/flat", "x"); });
  expectError(ErrorKind::Internal, [&] { const_cast<H5File&>(f).writeArray("/b", {1}, {1}); });  // read-only
  expectError(ErrorKind::Io, [&] { H5File g(dir / "missing.h5", H5File::Mode::Read); });
  iotest::writeBytes(dir / "text.h5", "this is not hdf5");
  expectError(ErrorKind::Format, [&] { H5File g(dir / "text.h5", H5File::Mode::Read); });
}

TEST(Hdf5Bad, TruncatedAndHuge) {
  TempDir dir;
  std::string p = dir / "big.h5";
  {
    H5File f(p, H5File::Mode::Create);
    f.setCompression(0);
    f.writeVolume("/volume", iotest::greyVolume(64, 64, 16));
    f.commit();
  }
  {
    H5File f(p, H5File::Mode::Read);
    expectError(ErrorKind::Resource, [&] { f.readVolume<float>("/volume", 1000); });
  }
  iotest::truncateFile(p, iotest::readBytes(p).size() / 2);
  EXPECT_THROW(
      {
        H5File f(p, H5File::Mode::Read);
        f.readVolume<float>("/volume");
      },
      Error);
}
