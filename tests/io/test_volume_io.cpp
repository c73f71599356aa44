// Volume readers/writers: round trips for every format and voxel type, and rejected bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "grainlab/io/hdf5.h"
#include "grainlab/io/volume_io.h"
#include "io_test_util.h"

using namespace grainlab;
using namespace grainlab::io;
using iotest::expectError;
using iotest::TempDir;

namespace {

const std::vector<std::string> kGreyExts = {".nrrd", ".nhdr", ".mhd", ".mha", ".tif", ".h5", ".vdb"};

std::string nrrdHeader(const std::string& type, const std::string& sizes, const std::string& extra = "") {
  return "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: " + sizes + "\nencoding: raw\n" + (extra.empty() ? "" : extra + "\n") + "\n";
}

}  // namespace

TEST(VolumeIo, GreyRoundTripEveryFormat) {
  TempDir dir;
  Volume<float> v = iotest::greyVolume();
  for (const auto& ext : kGreyExts) {
    SCOPED_TRACE(ext);
    std::string p = dir / ("grey" + ext);
    writeVolume(p, v);
    VolumeInfo info = probeVolume(p);
    EXPECT_EQ(info.dims, v.dims());
    EXPECT_TRUE(info.voxelSizeKnown);
    EXPECT_EQ(info.type, VoxelType::F32);
    Volume<float> r = readVolumeF(p);
    iotest::expectSameGeometry(v, r);
    iotest::expectSameValues(v, r);
  }
}

TEST(VolumeIo, CompressedRoundTrip) {
  TempDir dir;
  Volume<float> v = iotest::greyVolume(33, 17, 9);
  VolumeWriteOptions o;
  o.compress = true;
  o.compressionLevel = 6;
  for (const auto& ext : {".nrrd", ".nhdr", ".mhd", ".tif", ".h5"}) {
    SCOPED_TRACE(ext);
    std::string p = dir / (std::string("c") + ext);
    writeVolume(p, v, o);
    Volume<float> r = readVolumeF(p);
    iotest::expectSameGeometry(v, r);
    iotest::expectSameValues(v, r);
  }
  // detached gzip data file exists next to the header
  EXPECT_TRUE(std::filesystem::exists(dir / "c.raw.gz"));
  EXPECT_TRUE(std::filesystem::exists(dir / "c.zraw"));
}

TEST(VolumeIo, LabelRoundTripEveryFormat) {
  TempDir dir;
  LabelVolume big = iotest::labelVolume(6, 5, 4, 70000);   // needs int32
  LabelVolume small = iotest::labelVolume(6, 5, 4, 3000);  // fits uint16 in TIFF
  small[3] = -0;
  LabelVolume neg = iotest::labelVolume(6, 5, 4, 100);
  neg[5] = -42;  // signed labels survive (int32 TIFF)
  for (const auto* lv : {&big, &small, &neg})
    for (const auto& ext : kGreyExts) {
      SCOPED_TRACE(ext);
      std::string p = dir / ("labels" + ext);
      std::filesystem::remove(p);
      writeVolume(p, *lv);
      VolumeInfo info = probeVolume(p);
      EXPECT_TRUE(info.type != VoxelType::F32 && info.type != VoxelType::F64) << voxelTypeName(info.type);
      LabelVolume r = readLabels(p);
      iotest::expectSameGeometry(*lv, r);
      iotest::expectSameValues(*lv, r);
      if (ext == ".tif") EXPECT_EQ(info.type, lv == &small ? VoxelType::U16 : VoxelType::I32);
    }
}

TEST(VolumeIo, Uint8AndUint16RoundTrip) {
  TempDir dir;
  Volume<std::uint8_t> m(9, 4, 3, 1e-6, Vec3(0.5, 0.25, -1));
  Volume<std::uint16_t> u(9, 4, 3, 2e-6, Vec3(0, 0, 1e-3));
  for (std::size_t n = 0; n < m.size(); ++n) {
    m[n] = static_cast<std::uint8_t>((n * 37) % 256);
    u[n] = static_cast<std::uint16_t>((n * 4099) % 65536);
  }
  for (const auto& ext : {".nrrd", ".nhdr", ".mhd", ".tif", ".h5"}) {
    SCOPED_TRACE(ext);
    std::string pm = dir / (std::string("m") + ext), pu = dir / (std::string("u") + ext);
    writeVolume(pm, m);
    writeVolume(pu, u);
    EXPECT_EQ(probeVolume(pm).type, VoxelType::U8);
    EXPECT_EQ(probeVolume(pu).type, VoxelType::U16);
    LabelVolume rm = readLabels(pm);
    Volume<float> ru = readVolumeF(pu);
    iotest::expectSameGeometry(m, rm);
    iotest::expectSameValues(m, rm);
    iotest::expectSameGeometry(u, ru);
    iotest::expectSameValues(u, ru);
  }
}

TEST(VolumeIo, TiffSliceFolderRoundTrip) {
  TempDir dir;
  Volume<float> v = iotest::greyVolume(8, 6, 12);  // 12 slices: natural sort must put 10, 11 last
  std::string folder = dir / "slices";
  writeTiffSlices(folder, v);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"slices"});  // no temporary folder left
  VolumeInfo info = probeVolume(folder);
  EXPECT_EQ(info.format, "tiff-slices");
  EXPECT_EQ(info.dims, v.dims());
  Volume<float> r = readVolumeF(folder);
  iotest::expectSameGeometry(v, r);
  iotest::expectSameValues(v, r);
  // an existing folder is never overwritten
  expectError(ErrorKind::Io, [&] { writeTiffSlices(folder, v); });
  // slices named without zero padding are sorted naturally
  std::string f2 = dir / "unpadded";
  std::filesystem::create_directory(f2);
  Volume<std::uint16_t> u(4, 3, 11, 1e-6);
  for (std::size_t n = 0; n < u.size(); ++n) u[n] = static_cast<std::uint16_t>(n);
  for (int z = 0; z < u.nz(); ++z) {
    Volume<std::uint16_t> s(4, 3, 1, 1e-6);
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) s(i, j, 0) = u(i, j, z);
    writeVolume(f2 + "/img" + std::to_string(z) + ".tif", s);
  }
  LabelVolume ru = readLabels(f2);
  iotest::expectSameValues(u, ru);
}

TEST(VolumeIo, NrrdEveryVoxelTypeAndEndianness) {
  TempDir dir;
  struct T { const char* name; VoxelType type; };
  const T types[] = {{"uchar", VoxelType::U8},   {"signed char", VoxelType::I8}, {"ushort", VoxelType::U16},
                     {"short", VoxelType::I16},  {"uint", VoxelType::U32},       {"int", VoxelType::I32},
                     {"float", VoxelType::F32},  {"double", VoxelType::F64}};
  const std::vector<double> values = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23};
  for (const auto& t : types)
    for (bool big : {false, true}) {
      SCOPED_TRACE(std::string(t.name) + (big ? " big" : " little"));
      std::size_t ts = voxelTypeSize(t.type);
      std::string data;
      for (double x : values) {
        unsigned char b[8];
        double signedx = (t.type == VoxelType::I8 || t.type == VoxelType::I16 || t.type == VoxelType::I32 ||
                          t.type == VoxelType::F32 || t.type == VoxelType::F64)
                             ? x - 12
                             : x;
        switch (t.type) {
          case VoxelType::U8: { std::uint8_t y = static_cast<std::uint8_t>(signedx); std::memcpy(b, &y, 1); break; }
          case VoxelType::I8: { std::int8_t y = static_cast<std::int8_t>(signedx); std::memcpy(b, &y, 1); break; }
          case VoxelType::U16: { std::uint16_t y = static_cast<std::uint16_t>(signedx * 1000); std::memcpy(b, &y, 2); break; }
          case VoxelType::I16: { std::int16_t y = static_cast<std::int16_t>(signedx * 1000); std::memcpy(b, &y, 2); break; }
          case VoxelType::U32: { std::uint32_t y = static_cast<std::uint32_t>(signedx * 100000); std::memcpy(b, &y, 4); break; }
          case VoxelType::I32: { std::int32_t y = static_cast<std::int32_t>(signedx * 100000); std::memcpy(b, &y, 4); break; }
          case VoxelType::F32: { float y = static_cast<float>(signedx * 0.5); std::memcpy(b, &y, 4); break; }
          case VoxelType::F64: { double y = signedx * 0.5; std::memcpy(b, &y, 8); break; }
        }
        if (big) std::reverse(b, b + ts);
        data.append(reinterpret_cast<char*>(b), ts);
      }
      std::string p = dir / "t.nrrd";
      iotest::writeBytes(p, nrrdHeader(t.name, "4 3 2", std::string("endian: ") + (big ? "big" : "little") +
                                                                "\nspacings: 0.5 0.5 2\nspace units: \"mm\" \"mm\" \"mm\"") +
                                data);
      VolumeInfo info = probeVolume(p);
      EXPECT_EQ(info.type, t.type);
      EXPECT_EQ(info.dims, Vec3i(4, 3, 2));
      EXPECT_NEAR(info.voxelSize.z(), 2e-3, 1e-15);
      Volume<float> r = readVolumeF(p);
      double scale = t.type == VoxelType::U16 || t.type == VoxelType::I16 ? 1000
                     : t.type == VoxelType::U32 || t.type == VoxelType::I32 ? 100000
                     : t.type == VoxelType::F32 || t.type == VoxelType::F64 ? 0.5
                                                                            : 1;
      for (std::size_t n = 0; n < values.size(); ++n) {
        double expect = (t.type == VoxelType::U8 || t.type == VoxelType::U16 || t.type == VoxelType::U32) ? values[n] : values[n] - 12;
        ASSERT_FLOAT_EQ(r[n], static_cast<float>(expect * scale)) << "voxel " << n;
      }
      if (t.type == VoxelType::F32 || t.type == VoxelType::F64)
        expectError(ErrorKind::Format, [&] { readLabels(p); });
      else
        EXPECT_EQ(readLabels(p)[1], static_cast<int>(((t.type == VoxelType::U8 || t.type == VoxelType::U16 ||
                                                        t.type == VoxelType::U32) ? 1 : -11) * scale));
    }
}

TEST(VolumeIo, NrrdGeometryFieldsAndDetachedVariants) {
  TempDir dir;
  std::vector<std::uint8_t> d(24);
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<std::uint8_t>(i);
  // space directions + origin in micrometres; byte skip -1 (data at the end)
  std::string p = dir / "a.nrrd";
  iotest::writeBytes(p, nrrdHeader("uint8", "2 3 4",
                                   "space: left-posterior-superior\nspace directions: (2,0,0) (0,3,0) (0,0,4)\n"
                                   "space units: \"um\" \"um\" \"um\"\nspace origin: (10,20,30)\nbyte skip: -1\n"
                                   "# comment\nkinds: domain domain domain\nkey:=value") +
                            "junk" + iotest::bytesOf(d));
  LabelVolume r = readLabels(p);
  EXPECT_NEAR(r.voxelSize3().y(), 3e-6, 1e-18);
  EXPECT_NEAR(r.origin().z(), 30e-6, 1e-18);
  EXPECT_EQ(r(1, 2, 3), 23);
  // detached header with relative data file and byte skip
  iotest::writeBytes(dir / "b.bin", "HEADER" + iotest::bytesOf(d));
  iotest::writeBytes(dir / "b.nhdr", "NRRD0005\ntype: uchar\ndimension: 3\nsizes: 2 3 4\nencoding: raw\nbyte skip: 6\n"
                                     "data file: b.bin\n");
  iotest::expectSameValues(r, readLabels(dir / "b.nhdr"));
  // --voxel-size overrides the header
  VolumeReadOptions o;
  o.voxelSize = 7e-6;
  EXPECT_DOUBLE_EQ(readLabels(dir / "b.nhdr", o).voxelSize3().z(), 7e-6);
  EXPECT_FALSE(probeVolume(dir / "b.nhdr").voxelSizeKnown);
  EXPECT_TRUE(probeVolume(dir / "b.nhdr", o).voxelSizeKnown);
}

TEST(VolumeIo, MetaImageFieldsAndBigEndian) {
  TempDir dir;
  std::vector<std::uint16_t> d(8);
  std::string be;
  for (std::uint16_t i = 0; i < 8; ++i) {
    d[i] = static_cast<std::uint16_t>(i * 300);
    be.push_back(static_cast<char>(d[i] >> 8));
    be.push_back(static_cast<char>(d[i] & 0xff));
  }
  iotest::writeBytes(dir / "v.raw", be);
  iotest::writeBytes(dir / "v.mhd", "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_USHORT\n"
                                    "ElementSpacing = 0.1 0.2 0.3\nOffset = 1 2 3\nBinaryDataByteOrderMSB = True\n"
                                    "ElementDataFile = v.raw\n");
  Volume<float> r = readVolumeF(dir / "v.mhd");
  for (int i = 0; i < 8; ++i) EXPECT_EQ(r[static_cast<std::size_t>(i)], d[static_cast<std::size_t>(i)]);
  EXPECT_DOUBLE_EQ(r.voxelSize3().z(), 0.3);
  EXPECT_DOUBLE_EQ(r.origin().y(), 2);
}

TEST(VolumeIo, HeaderlessRaw) {
  TempDir dir;
  std::vector<float> d(60);
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<float>(i) * 0.5f;
  std::string p = dir / "scan.raw";
  iotest::writeBytes(p, std::string(16, 'h') + iotest::bytesOf(d));
  VolumeReadOptions o;
  o.rawDims = Vec3i(5, 4, 3);
  o.rawType = VoxelType::F32;
  o.rawHeaderBytes = 16;
  o.voxelSize = 1.5e-6;
  Volume<float> r = readVolumeF(p, o);
  EXPECT_EQ(r.dims(), Vec3i(5, 4, 3));
  EXPECT_FLOAT_EQ(r(4, 3, 2), 29.5f);
  EXPECT_DOUBLE_EQ(r.voxelSize(), 1.5e-6);
  EXPECT_EQ(probeVolume(p, o).format, "raw");
  // writer: bytes only, read back with the same options (no header bytes)
  writeVolume(dir / "out.raw", r);
  o.rawHeaderBytes = 0;
  iotest::expectSameValues(r, readVolumeF(dir / "out.raw", o));
  // missing dims: a usage error naming the file
  auto e = expectError(ErrorKind::Usage, [&] { readVolumeF(p); });
  EXPECT_EQ(e.file(), p);
  // dims that do not match the file size
  o.rawHeaderBytes = 16;
  o.rawDims = Vec3i(5, 4, 4);
  e = expectError(ErrorKind::Format, [&] { readVolumeF(p, o); });
  EXPECT_NE(std::string(e.what()).find("320 bytes"), std::string::npos) << e.what();
  o.rawDims = Vec3i(5, 4, 2);
  expectError(ErrorKind::Format, [&] { readVolumeF(p, o); });
  expectError(ErrorKind::Format, [&] { probeVolume(p, o); });
}

TEST(VolumeIo, HdfDefaultsAndNamedDatasets) {
  TempDir dir;
  std::string p = dir / "multi.h5";
  {
    H5File f(p, H5File::Mode::Create);
    f.writeVolume("/scans/s1", iotest::greyVolume());
    f.writeVolume("/scans/s2", iotest::labelVolume());
    f.commit();
  }
  // two 3-D datasets and no default name: the reader asks to choose
  auto e = expectError(ErrorKind::Format, [&] { readVolumeF(p); });
  EXPECT_NE(std::string(e.what()).find("/scans/s1"), std::string::npos) << e.what();
  VolumeReadOptions o;
  o.dataset = "/scans/s2";
  iotest::expectSameValues(iotest::labelVolume(), readLabels(p, o));
  o.dataset = "/scans/s1";
  expectError(ErrorKind::Format, [&] { readLabels(p, o); });  // float dataset is not a label volume
  o.dataset = "/scans/none";
  e = expectError(ErrorKind::Format, [&] { readVolumeF(p, o); });
  EXPECT_EQ(e.file(), p);
  EXPECT_EQ(e.field(), "/scans/none");
}

// ------------------------------------------------------------------------------------------------
// bad input

TEST(VolumeIoBad, MissingFileIsIoErrorForEveryFormat) {
  TempDir dir;
  for (const auto& ext : {".nrrd", ".nhdr", ".mhd", ".tif", ".h5", ".vdb", ".raw"}) {
    SCOPED_TRACE(ext);
    VolumeReadOptions o;
    o.rawDims = Vec3i(2, 2, 2);
    o.rawType = VoxelType::U8;
    auto e = expectError(ErrorKind::Io, [&] { readVolumeF(dir / (std::string("nope") + ext), o); });
    EXPECT_EQ(e.file(), dir / (std::string("nope") + ext));
  }
  expectError(ErrorKind::Io, [&] { readVolumeF(dir / "no_such_folder/"); });
  // NRRD header whose detached data file is missing
  iotest::writeBytes(dir / "d.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: gone.raw\n");
  expectError(ErrorKind::Io, [&] { readVolumeF(dir / "d.nhdr"); });
}

TEST(VolumeIoBad, TruncatedFilesForEveryFormat) {
  TempDir dir;
  Volume<float> v = iotest::greyVolume(40, 30, 8);
  VolumeWriteOptions gz;
  gz.compress = true;
  for (const auto& ext : {".nrrd", ".mhd", ".tif", ".h5", ".vdb", ".gz.nrrd"}) {
    SCOPED_TRACE(ext);
    std::string p = dir / (std::string("t") + ext);
    writeVolume(p, v, std::string(ext) == ".gz.nrrd" ? gz : VolumeWriteOptions{});
    std::string dataFile = std::string(ext) == ".mhd" ? dir / "t.raw" : p;
    std::size_t size = iotest::readBytes(dataFile).size();
    iotest::truncateFile(dataFile, size * 2 / 3);
    auto e = expectError(ErrorKind::Format, [&] { readVolumeF(p); });
    EXPECT_NE(e.file(), "");
  }
  // the message names expected vs actual bytes (raw encodings)
  writeVolume(dir / "m.nrrd", v);
  std::size_t full = iotest::readBytes(dir / "m.nrrd").size();
  iotest::truncateFile(dir / "m.nrrd", full - 100);
  auto e = expectError(ErrorKind::Format, [&] { readVolumeF(dir / "m.nrrd"); });
  EXPECT_NE(std::string(e.what()).find(std::to_string(40 * 30 * 8 * 4) + " bytes"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find(std::to_string(40 * 30 * 8 * 4 - 100) + " bytes"), std::string::npos) << e.what();
}

TEST(VolumeIoBad, HeaderDimsNotMatchingData) {
  TempDir dir;
  std::vector<std::uint8_t> d(30, 1);
  // more data than the header says
  iotest::writeBytes(dir / "a.nrrd", nrrdHeader("uchar", "2 3 4") + iotest::bytesOf(d));
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "a.nrrd"); });
  // gzip stream with more voxels than the header says
  VolumeWriteOptions gz;
  gz.compress = true;
  Volume<std::uint8_t> m(4, 4, 4, 1e-6, Vec3::Zero(), 3);
  writeVolume(dir / "g.nrrd", m, gz);
  std::string s = iotest::readBytes(dir / "g.nrrd");
  auto at = s.find("sizes: 4 4 4");
  ASSERT_NE(at, std::string::npos);
  s.replace(at, 12, "sizes: 4 4 3");
  iotest::writeBytes(dir / "g.nrrd", s);
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "g.nrrd"); });
  // MHD with a raw file of the wrong size
  iotest::writeBytes(dir / "m.raw", iotest::bytesOf(d));
  iotest::writeBytes(dir / "m.mhd", "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = m.raw\n");
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "m.mhd"); });
  // TIFF pages of different sizes in one slice folder
  std::filesystem::create_directory(dir / "mixed");
  writeVolume(dir / "mixed/s0.tif", Volume<std::uint8_t>(4, 4, 1, 1e-6));
  writeVolume(dir / "mixed/s1.tif", Volume<std::uint8_t>(5, 4, 1, 1e-6));
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "mixed"); });
  // slices must be 2-D
  std::filesystem::create_directory(dir / "thick");
  writeVolume(dir / "thick/s0.tif", Volume<std::uint8_t>(4, 4, 2, 1e-6));
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "thick"); });
  std::filesystem::create_directory(dir / "empty");
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "empty"); });
}

TEST(VolumeIoBad, WrongOrUnsupportedType) {
  TempDir dir;
  iotest::writeBytes(dir / "c.nrrd", nrrdHeader("complex", "2 2 2") + std::string(64, '\0'));
  auto e = expectError(ErrorKind::Format, [&] { readVolumeF(dir / "c.nrrd"); });
  EXPECT_EQ(e.field(), "type");
  iotest::writeBytes(dir / "l.nrrd", nrrdHeader("int64", "2 2 2", "endian: little") + std::string(64, '\0'));
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "l.nrrd"); });
  iotest::writeBytes(dir / "e.nrrd", nrrdHeader("short", "2 2 2") + std::string(16, '\0'));  // no endian
  e = expectError(ErrorKind::Format, [&] { readVolumeF(dir / "e.nrrd"); });
  EXPECT_EQ(e.field(), "endian");
  iotest::writeBytes(dir / "b.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n\n" + std::string(8, '\0'));
  e = expectError(ErrorKind::Format, [&] { readVolumeF(dir / "b.nrrd"); });
  EXPECT_EQ(e.field(), "encoding");
  iotest::writeBytes(dir / "x.mhd", "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_FOO\nElementDataFile = LOCAL\n");
  e = expectError(ErrorKind::Format, [&] { readVolumeF(dir / "x.mhd"); });
  EXPECT_EQ(e.field(), "ElementType");
  // float volumes are not label volumes
  writeVolume(dir / "f.tif", iotest::greyVolume());
  expectError(ErrorKind::Format, [&] { readLabels(dir / "f.tif"); });
  writeVolume(dir / "f.vdb", iotest::greyVolume());
  expectError(ErrorKind::Format, [&] { readLabels(dir / "f.vdb"); });
  // u32 labels beyond int32
  std::vector<std::uint32_t> big = {1, 2, 3, 4000000000u, 5, 6, 7, 8};
  iotest::writeBytes(dir / "u.nrrd", nrrdHeader("uint32", "2 2 2", "endian: little") + iotest::bytesOf(big));
  expectError(ErrorKind::Value, [&] { readLabels(dir / "u.nrrd"); });
  EXPECT_FLOAT_EQ(readVolumeF(dir / "u.nrrd")[3], 4e9f);
  // 2-D and 4-D volumes
  iotest::writeBytes(dir / "2d.nrrd", "NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: raw\n\n" + std::string(4, '\0'));
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "2d.nrrd"); });
  // unknown extension and no magic
  iotest::writeBytes(dir / "what.xyz", "hello");
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "what.xyz"); });
  expectError(ErrorKind::Format, [&] { writeVolume(dir / "what.xyz", iotest::greyVolume()); });
}

TEST(VolumeIoBad, GarbageHeaders) {
  TempDir dir;
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage.push_back(static_cast<char>((i * 131 + 7) % 256));
  for (const auto& ext : {".nrrd", ".nhdr", ".mhd", ".tif", ".h5", ".vdb"}) {
    SCOPED_TRACE(ext);
    std::string p = dir / (std::string("g") + ext);
    iotest::writeBytes(p, garbage);
    expectError(ErrorKind::Format, [&] { readVolumeF(p); });
    expectError(ErrorKind::Format, [&] { probeVolume(p); });
  }
  // plausible-looking but broken headers
  iotest::writeBytes(dir / "s.nrrd", nrrdHeader("uchar", "2 x 2") + std::string(8, '\0'));
  EXPECT_EQ(expectError(ErrorKind::Format, [&] { readVolumeF(dir / "s.nrrd"); }).field(), "sizes");
  iotest::writeBytes(dir / "n.nrrd", nrrdHeader("uchar", "2 -2 2") + std::string(8, '\0'));
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "n.nrrd"); });
  iotest::writeBytes(dir / "m.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nencoding: raw\n\n");
  EXPECT_EQ(expectError(ErrorKind::Format, [&] { readVolumeF(dir / "m.nrrd"); }).field(), "sizes");
  iotest::writeBytes(dir / "r.nrrd", nrrdHeader("uchar", "2 2 2", "space directions: (1,1,0) (0,1,0) (0,0,1)") + std::string(8, '\0'));
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "r.nrrd"); });
  iotest::writeBytes(dir / "q.mhd", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n");  // no data file
  EXPECT_EQ(expectError(ErrorKind::Format, [&] { readVolumeF(dir / "q.mhd"); }).field(), "ElementDataFile");
  iotest::writeBytes(dir / "z.nrrd", nrrdHeader("uchar", "2 2 2"));  // header only, no data
  expectError(ErrorKind::Format, [&] { readVolumeF(dir / "z.nrrd"); });
}

TEST(VolumeIoBad, HugeDimsRefusedBeforeAllocation) {
  TempDir dir;
  // header claims 10^15 voxels: Resource error without trying to allocate
  iotest::writeBytes(dir / "h.nrrd", nrrdHeader("float", "100000 100000 100000", "endian: little") + std::string(64, '\0'));
  auto e = expectError(ErrorKind::Resource, [&] { readVolumeF(dir / "h.nrrd"); });
  EXPECT_EQ(e.file(), dir / "h.nrrd");
  iotest::writeBytes(dir / "h.mhd", "NDims = 3\nDimSize = 2000000 2000000 2000\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n");
  expectError(ErrorKind::Resource, [&] { readVolumeF(dir / "h.mhd"); });
  // probing only the header is fine
  EXPECT_EQ(probeVolume(dir / "h.nrrd").dims.x(), 100000);
  // a normal file with a small maxBytes, every format
  Volume<float> v = iotest::greyVolume(20, 20, 20);  // 32 kB
  VolumeReadOptions small;
  small.maxBytes = 10000;
  for (const auto& ext : kGreyExts) {
    SCOPED_TRACE(ext);
    std::string p = dir / ("ok" + ext);
    writeVolume(p, v);
    expectError(ErrorKind::Resource, [&] { readVolumeF(p, small); });
  }
  writeTiffSlices(dir / "sl", v);
  expectError(ErrorKind::Resource, [&] { readVolumeF(dir / "sl", small); });
  VolumeReadOptions raw = small;
  raw.rawDims = Vec3i(100000, 100000, 100);
  raw.rawType = VoxelType::U16;
  iotest::writeBytes(dir / "r.raw", "xx");
  expectError(ErrorKind::Resource, [&] { readVolumeF(dir / "r.raw", raw); });
}

TEST(VolumeIoBad, NanIsReadButCanBeRefused) {
  TempDir dir;
  Volume<float> v = iotest::greyVolume();
  v(3, 2, 1) = std::numeric_limits<float>::quiet_NaN();
  v(4, 2, 1) = std::numeric_limits<float>::infinity();
  for (const auto& ext : {".nrrd", ".tif", ".h5", ".mhd"}) {
    std::string p = dir / (std::string("nan") + ext);
    writeVolume(p, v);
    Volume<float> r = readVolumeF(p);
    EXPECT_TRUE(std::isnan(r(3, 2, 1))) << ext;
    auto e = expectError(ErrorKind::Value, [&] { requireFiniteVolume(r, p); });
    EXPECT_EQ(e.file(), p);
    EXPECT_EQ(e.field(), "voxel (3, 2, 1)");
  }
  EXPECT_NO_THROW(requireFiniteVolume(iotest::greyVolume(), "x"));
}

TEST(VolumeIoBad, FailedWritesLeaveNoFiles) {
  TempDir dir;
  Volume<float> empty;
  for (const auto& ext : {".nrrd", ".tif", ".h5", ".mhd", ".vti"}) {
    SCOPED_TRACE(ext);
    EXPECT_THROW(writeVolume(dir / (std::string("e") + ext), empty), Error);
  }
  expectError(ErrorKind::Io, [&] { writeVolume(dir / "missing_folder/x.nrrd", iotest::greyVolume()); });
  EXPECT_THROW(writeTiffSlices(dir / "sl", empty), Error);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{}) << "leftover: " << (dir.entries().empty() ? "" : dir.entries()[0]);
}

TEST(VolumeIo, VoxelTypeNames) {
  for (auto t : {VoxelType::U8, VoxelType::I8, VoxelType::U16, VoxelType::I16, VoxelType::U32, VoxelType::I32, VoxelType::F32,
                 VoxelType::F64})
    EXPECT_EQ(parseVoxelType(voxelTypeName(t)), t);
  EXPECT_EQ(parseVoxelType("uint16"), VoxelType::U16);
  EXPECT_EQ(parseVoxelType("FLOAT"), VoxelType::F32);
  expectError(ErrorKind::Value, [] { parseVoxelType("u12"); });
}

namespace {
/// A big-endian ImageJ "big stack": one IFD saying images=N, the N pages' pixels back to back.
std::string imagejBigStack(int w, int h, int pages, const std::vector<std::uint16_t>& px) {
  auto be16 = [](std::string& s, unsigned v) { s.push_back(char(v >> 8)); s.push_back(char(v & 0xff)); };
  auto be32 = [&](std::string& s, std::uint32_t v) { be16(s, v >> 16); be16(s, v & 0xffff); };
  std::string desc = "ImageJ=1.53t\nimages=" + std::to_string(pages) + "\nslices=" + std::to_string(pages) +
                     "\nunit=micron\nspacing=2.5\nloop=false\n";
  desc.push_back('\0');
  const int entries = 10;
  const std::uint32_t descOff = 8 + 2 + 12 * entries + 4, dataOff = descOff + static_cast<std::uint32_t>(desc.size());
  std::string s = "MM";
  be16(s, 42);
  be32(s, 8);
  be16(s, entries);
  auto entry = [&](unsigned tag, unsigned type, std::uint32_t count, std::uint32_t value) {
    be16(s, tag);
    be16(s, type);
    be32(s, count);
    if (type == 3 && count == 1) { be16(s, value); be16(s, 0); } else be32(s, value);
  };
  entry(256, 3, 1, w);
  entry(257, 3, 1, h);
  entry(258, 3, 1, 16);
  entry(259, 3, 1, 1);
  entry(262, 3, 1, 1);
  entry(270, 2, static_cast<std::uint32_t>(desc.size()), descOff);
  entry(273, 4, 1, dataOff);
  entry(277, 3, 1, 1);
  entry(278, 3, 1, h);
  entry(279, 4, 1, static_cast<std::uint32_t>(w) * static_cast<std::uint32_t>(h) * 2u);
  be32(s, 0);
  s += desc;
  for (auto v : px) be16(s, v);
  return s;
}
}  // namespace

TEST(VolumeIo, ImageJBigStackWithOneDirectory) {
  TempDir dir;
  std::vector<std::uint16_t> px(4 * 3 * 5);
  for (std::size_t n = 0; n < px.size(); ++n) px[n] = static_cast<std::uint16_t>(n * 1000 + 7);
  std::string p = dir / "big.tif";
  iotest::writeBytes(p, imagejBigStack(4, 3, 5, px));
  VolumeInfo info = probeVolume(p);
  EXPECT_EQ(info.dims, Vec3i(4, 3, 5));
  EXPECT_EQ(info.type, VoxelType::U16);
  LabelVolume r = readLabels(p);
  for (std::size_t n = 0; n < px.size(); ++n) ASSERT_EQ(r[n], px[n]) << n;
  // one page short: truncated, with the byte counts
  std::string b = iotest::readBytes(p);
  iotest::writeBytes(p, b.substr(0, b.size() - 24));
  auto e = expectError(ErrorKind::Format, [&] { readLabels(p); });
  EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
}

TEST(VolumeIoBad, TiffClaimingHugePagesIsRefusedBeforeAllocation) {
  TempDir dir;
  std::string p = dir / "huge.tif";
  iotest::writeBytes(p, imagejBigStack(60000, 60000, 1, {1, 2, 3}));  // 7.2 GB page, 6 bytes of data
  EXPECT_EQ(probeVolume(p).dims, Vec3i(60000, 60000, 1));
  VolumeReadOptions small;
  small.maxBytes = 1 << 20;
  expectError(ErrorKind::Resource, [&] { readVolumeF(p, small); });
  // within the memory limit, the strip table is checked against the file before allocating
  auto e = expectError(ErrorKind::Format, [&] { readVolumeF(p); });
  EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
}

// Deterministic mini-fuzz: mutated and truncated headers/files of every text and TIFF format must give a
// grainlab::Error or a volume, never a crash, a hang or another exception type.
TEST(VolumeIoBad, MutatedFilesNeverCrash) {
  TempDir dir;
  Volume<float> v = iotest::greyVolume(8, 6, 4);
  LabelVolume l = iotest::labelVolume(8, 6, 4, 300);
  VolumeWriteOptions gz;
  gz.compress = true;
  writeVolume(dir / "a.nrrd", v);
  writeVolume(dir / "b.nrrd", l, gz);
  writeVolume(dir / "c.mha", v);
  writeVolume(dir / "d.tif", v);
  writeVolume(dir / "e.tif", l);
  writeVolume(dir / "f.tif", v, gz);
  std::uint64_t state = 0x9e3779b97f4a7c15ull;
  auto rnd = [&] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  VolumeReadOptions o;
  o.maxBytes = 1 << 20;
  int errors = 0, reads = 0;
  for (const char* name : {"a.nrrd", "b.nrrd", "c.mha", "d.tif", "e.tif", "f.tif"}) {
    const std::string original = iotest::readBytes(dir / name);
    const std::string ext = std::filesystem::path(name).extension().string();
    for (int it = 0; it < 150; ++it) {
      std::string m = original;
      switch (rnd() % 3) {
        case 0: {  // flip bytes, mostly near the start (headers, IFDs) but anywhere too
          int flips = 1 + static_cast<int>(rnd() % 4);
          for (int k = 0; k < flips; ++k) {
            std::size_t pos = rnd() % 2 ? rnd() % std::min<std::size_t>(m.size(), 400) : rnd() % m.size();
            m[pos] = static_cast<char>(rnd() & 0xff);
          }
          break;
        }
        case 1: m.resize(rnd() % m.size()); break;  // truncate
        default: {  // overwrite a run with digits / separators (header numbers)
          std::size_t pos = rnd() % std::min<std::size_t>(m.size(), 300);
          const char* junk[] = {"99999999", "-1", "0", " ", "\n", ":", "=", "4294967295", "nan"};
          std::string j = junk[rnd() % 9];
          m.replace(pos, std::min(j.size(), m.size() - pos), j);
        }
      }
      std::string p = dir / ("fuzz" + ext);
      iotest::writeBytes(p, m);
      try {
        Volume<float> r = readVolumeF(p, o);
        ++reads;
        EXPECT_LE(r.size() * sizeof(float), o.maxBytes);
      } catch (const Error&) {
        ++errors;
      }
    }
  }
  EXPECT_GT(errors, 300);  // most mutations are caught
  EXPECT_GT(reads, 0);     // value-only changes still read
}
