// Volume readers/writers: format dispatch, NRRD (.nrrd/.nhdr), MetaImage (.mhd/.mha), headerless raw,
// and the conversion of stored voxel types to float / int32 volumes. TIFF, HDF5 and OpenVDB live in
// their own files (tiff_io.cpp, hdf5.cpp, vdb.cpp).
#include "grainlab/io/volume_io.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <unistd.h>

#include "grainlab/core/atomic_file.h"
#include "grainlab/io/hdf5.h"
#include "grainlab/io/vtk.h"
#include "io_detail.h"

namespace grainlab::io {
namespace fs = std::filesystem;
using detail::RawView;

const char* voxelTypeName(VoxelType t) {
  switch (t) {
    case VoxelType::U8: return "u8";
    case VoxelType::I8: return "i8";
    case VoxelType::U16: return "u16";
    case VoxelType::I16: return "i16";
    case VoxelType::U32: return "u32";
    case VoxelType::I32: return "i32";
    case VoxelType::F32: return "f32";
    case VoxelType::F64: return "f64";
  }
  return "?";
}

std::size_t voxelTypeSize(VoxelType t) {
  switch (t) {
    case VoxelType::U8:
    case VoxelType::I8: return 1;
    case VoxelType::U16:
    case VoxelType::I16: return 2;
    case VoxelType::U32:
    case VoxelType::I32:
    case VoxelType::F32: return 4;
    case VoxelType::F64: return 8;
  }
  return 0;
}

VoxelType parseVoxelType(const std::string& text, const std::string& field) {
  std::string s = text;
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  if (s == "u8" || s == "uint8" || s == "uchar") return VoxelType::U8;
  if (s == "i8" || s == "int8") return VoxelType::I8;
  if (s == "u16" || s == "uint16" || s == "ushort") return VoxelType::U16;
  if (s == "i16" || s == "int16" || s == "short") return VoxelType::I16;
  if (s == "u32" || s == "uint32" || s == "uint") return VoxelType::U32;
  if (s == "i32" || s == "int32" || s == "int") return VoxelType::I32;
  if (s == "f32" || s == "float" || s == "float32") return VoxelType::F32;
  if (s == "f64" || s == "double" || s == "float64") return VoxelType::F64;
  throwValue({}, field, text, "unknown voxel type", "one of u8, i8, u16, i16, u32, i32, f32, f64");
}

namespace detail {

bool isIntegerType(VoxelType t) { return t != VoxelType::F32 && t != VoxelType::F64; }

std::string dimsText(const Vec3i& d) { return fmt::format("{}x{}x{}", d.x(), d.y(), d.z()); }

std::string lowerExtension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

void checkDims(const std::string& file, std::int64_t nx, std::int64_t ny, std::int64_t nz, std::size_t bytesPerVoxel,
               std::uint64_t maxBytes) {
  const std::int64_t lim = std::numeric_limits<int>::max();
  if (nx <= 0 || ny <= 0 || nz <= 0 || nx > lim || ny > lim || nz > lim)
    throwFormat(file, "dimensions", fmt::format("{}x{}x{}", nx, ny, nz), "invalid volume dimensions",
                "three positive integers below 2^31");
  checkVolumeSize(nx, ny, nz, bytesPerVoxel, maxBytes, file);
}

}  // namespace detail

namespace {

using detail::checkDims;
using detail::dimsText;
using detail::isIntegerType;
using detail::lowerExtension;

// ---------------------------------------------------------------------------------------------
// small helpers

std::string trim(const std::string& s) {
  std::size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return {};
  std::size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::uint64_t fileSize(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throwIo(path, "file does not exist");
  if (fs::is_directory(path, ec)) throwIo(path, "is a directory, expected a file");
  auto n = fs::file_size(path, ec);
  if (ec) throwIo(path, "cannot determine file size: " + ec.message());
  return n;
}

struct FileCloser {
  void operator()(std::FILE* f) const { if (f) std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

FilePtr openRead(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throwIo(path, std::string("cannot open for reading: ") + std::strerror(errno));
  return f;
}

/// Streams n bytes at `offset` of `path` to the sink in chunks (byte-swapped when asked).
void streamExact(const std::string& path, std::uint64_t offset, std::uint64_t n, std::size_t elemSize, bool swap,
                 const detail::VoxelSink& sink) {
  FilePtr f = openRead(path);
  if (::fseeko(f.get(), static_cast<off_t>(offset), SEEK_SET) != 0) throwIo(path, "cannot seek to voxel data");
  std::vector<unsigned char> buf(static_cast<std::size_t>(std::min<std::uint64_t>(n, detail::kStreamChunk)));
  std::uint64_t done = 0;
  while (done < n) {
    std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(n - done, buf.size()));
    std::size_t got = std::fread(buf.data(), 1, want, f.get());
    if (got != want)
      throwFormat(path, "data", fmt::format("{} bytes", done + got), "truncated voxel data",
                  fmt::format("{} bytes at offset {}", n, offset));
    if (swap && elemSize > 1)
      for (std::size_t i = 0; i + elemSize <= got; i += elemSize) std::reverse(buf.begin() + i, buf.begin() + i + elemSize);
    sink(buf.data(), got, done);
    done += got;
  }
}

/// Inflates a zlib or gzip stream (auto-detected) from [offset, EOF) of `path`; it must hold exactly
/// `expected` bytes, streamed to the sink in chunks (byte-swapped when asked).
void inflateExact(const std::string& path, std::uint64_t offset, std::uint64_t expected, std::size_t elemSize, bool swap,
                  const detail::VoxelSink& sink) {
  FilePtr f = openRead(path);
  if (::fseeko(f.get(), static_cast<off_t>(offset), SEEK_SET) != 0) throwIo(path, "cannot seek to compressed data");
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw Error(ErrorKind::Internal, "zlib inflateInit2 failed");
  struct End {
    z_stream* z;
    ~End() { inflateEnd(z); }
  } end{&zs};
  std::vector<unsigned char> in(1 << 20);
  std::vector<unsigned char> out(static_cast<std::size_t>(std::min<std::uint64_t>(std::max<std::uint64_t>(expected, 1), detail::kStreamChunk)));
  std::uint64_t produced = 0;  // bytes delivered to the sink
  std::size_t fill = 0;        // bytes in `out` not yet delivered
  int ret = Z_OK;
  bool overflow = false;
  auto flush = [&] {
    if (swap && elemSize > 1)
      for (std::size_t i = 0; i + elemSize <= fill; i += elemSize) std::reverse(out.begin() + i, out.begin() + i + elemSize);
    if (fill) sink(out.data(), fill, produced);
    produced += fill;
    fill = 0;
  };
  while (ret != Z_STREAM_END) {
    if (zs.avail_in == 0) {
      std::size_t got = std::fread(in.data(), 1, in.size(), f.get());
      if (got == 0) break;
      zs.next_in = in.data();
      zs.avail_in = static_cast<uInt>(got);
    }
    unsigned char probe[1];
    const bool full = produced + fill >= expected;
    if (!full) {
      std::size_t room = static_cast<std::size_t>(std::min<std::uint64_t>(out.size() - fill, expected - produced - fill));
      zs.next_out = out.data() + fill;
      zs.avail_out = static_cast<uInt>(room);
      ret = inflate(&zs, Z_NO_FLUSH);
      fill += room - zs.avail_out;
      if (fill == out.size()) flush();
    } else {
      zs.next_out = probe;
      zs.avail_out = 1;
      ret = inflate(&zs, Z_NO_FLUSH);
      if (zs.avail_out == 0) { overflow = true; break; }
    }
    if (ret == Z_NEED_DICT || ret == Z_DATA_ERROR || ret == Z_MEM_ERROR)
      throwFormat(path, "data", {}, std::string("corrupt compressed voxel data (") + (zs.msg ? zs.msg : "corrupt stream") + ")");
    if (ret == Z_BUF_ERROR && zs.avail_in != 0 && zs.avail_out != 0) break;
  }
  if (overflow)
    throwFormat(path, "data", "more bytes", "compressed data holds more voxels than the header dimensions",
                fmt::format("{} bytes", expected));
  if (produced + fill != expected || ret != Z_STREAM_END)
    throwFormat(path, "data", fmt::format("{} bytes", produced + fill), "truncated compressed voxel data",
                fmt::format("{} bytes after decompression", expected));
  flush();
}

/// Writes bytes (optionally gzip/zlib compressed) to a FILE.
void writeAll(std::FILE* f, const std::string& path, const void* data, std::size_t n) {
  if (n && std::fwrite(data, 1, n, f) != n) throwIo(path, std::string("write failed: ") + std::strerror(errno));
}

void deflateAll(std::FILE* f, const std::string& path, const void* data, std::size_t n, int level, bool gzip) {
  z_stream zs{};
  if (deflateInit2(&zs, std::clamp(level, 1, 9), Z_DEFLATED, gzip ? 15 + 16 : 15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw Error(ErrorKind::Internal, "zlib deflateInit2 failed");
  std::vector<unsigned char> out(1 << 20);
  const unsigned char* p = static_cast<const unsigned char*>(data);
  std::size_t left = n;
  int ret;
  do {
    std::size_t chunk = std::min<std::size_t>(left, 1u << 30);
    zs.next_in = const_cast<unsigned char*>(p);
    zs.avail_in = static_cast<uInt>(chunk);
    p += chunk;
    left -= chunk;
    int flush = left == 0 ? Z_FINISH : Z_NO_FLUSH;
    do {
      zs.next_out = out.data();
      zs.avail_out = static_cast<uInt>(out.size());
      ret = deflate(&zs, flush);
      writeAll(f, path, out.data(), out.size() - zs.avail_out);
    } while (zs.avail_out == 0);
  } while (left > 0);
  deflateEnd(&zs);
  if (ret != Z_STREAM_END) throw Error(ErrorKind::Internal, "zlib deflate did not finish");
}

void writeBinaryAtomic(const std::string& path, const RawView& v, bool compress, int level, bool gzip,
                       const std::string& prefix = {}) {
  AtomicOutput out(path);
  {
    FilePtr f(std::fopen(out.tempPath().c_str(), "wb"));
    if (!f) throwIo(path, std::string("cannot open for writing: ") + std::strerror(errno));
    writeAll(f.get(), path, prefix.data(), prefix.size());
    if (compress)
      deflateAll(f.get(), path, v.data, v.bytes(), level, gzip);
    else
      writeAll(f.get(), path, v.data, v.bytes());
    if (std::fflush(f.get()) != 0) throwIo(path, std::string("write failed: ") + std::strerror(errno));
    ::fsync(::fileno(f.get()));
    if (std::fclose(f.release()) != 0) throwIo(path, std::string("close failed: ") + std::strerror(errno));
  }
  out.commit();
}

std::int64_t parseInt(const std::string& file, const std::string& field, const std::string& text) {
  std::string t = trim(text);
  char* end = nullptr;
  errno = 0;
  long long v = std::strtoll(t.c_str(), &end, 10);
  if (t.empty() || errno || *end != '\0') throwFormat(file, field, t, "not an integer");
  return v;
}

double parseDouble(const std::string& file, const std::string& field, const std::string& text) {
  std::string t = trim(text);
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(t.c_str(), &end);
  if (t.empty() || *end != '\0' || !std::isfinite(v)) throwFormat(file, field, t, "not a finite number");
  return v;
}

std::vector<std::string> splitWs(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::string> out;
  std::string w;
  while (is >> w) out.push_back(w);
  return out;
}

Vec3i parseDims3(const std::string& file, const std::string& field, const std::string& text, std::uint64_t maxBytes,
                 std::size_t typeSize) {
  auto w = splitWs(text);
  if (w.size() != 3) throwFormat(file, field, text, "expected three sizes (a 3-D volume)", "\"nx ny nz\"");
  std::int64_t n[3];
  for (int i = 0; i < 3; ++i) n[i] = parseInt(file, field, w[i]);
  checkDims(file, n[0], n[1], n[2], typeSize, maxBytes);
  return Vec3i(static_cast<int>(n[0]), static_cast<int>(n[1]), static_cast<int>(n[2]));
}

/// Length-unit factor to metres for unit strings found in headers.
std::optional<double> unitFactor(std::string u) {
  u = lower(trim(u));
  if (u == "m" || u == "meter" || u == "metre" || u == "meters" || u == "metres") return 1.0;
  if (u == "mm" || u == "millimeter" || u == "millimetre") return 1e-3;
  if (u == "cm") return 1e-2;
  if (u == "um" || u == "µm" || u == "\xc2\xb5m" || u == "micron" || u == "microns" || u == "micrometer" ||
      u == "micrometre")
    return 1e-6;
  if (u == "nm") return 1e-9;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Header description shared by NRRD, MetaImage and raw

enum class Encoding { Raw, Zlib };  // Zlib covers gzip too (auto-detected on inflate)

struct DataHeader {
  VolumeInfo info;
  std::string dataFile;        ///< where the voxel bytes are
  std::uint64_t offset = 0;    ///< byte offset of the data in dataFile
  bool offsetFromEnd = false;  ///< data are the last bytes of dataFile (NRRD byte skip -1, MHD HeaderSize -1)
  std::int64_t lineSkip = 0;   ///< lines to skip before `offset` (NRRD line skip)
  Encoding encoding = Encoding::Raw;
  bool bigEndian = false;
  bool exactSize = true;  ///< the data must fill the rest of the file (raw encodings)
};

// ---------------------------------------------------------------------------------------------
// NRRD

VoxelType nrrdType(const std::string& file, const std::string& t0) {
  std::string t = lower(trim(t0));
  if (t == "uchar" || t == "unsigned char" || t == "uint8" || t == "uint8_t") return VoxelType::U8;
  if (t == "signed char" || t == "int8" || t == "int8_t") return VoxelType::I8;
  if (t == "ushort" || t == "unsigned short" || t == "unsigned short int" || t == "uint16" || t == "uint16_t")
    return VoxelType::U16;
  if (t == "short" || t == "short int" || t == "signed short" || t == "signed short int" || t == "int16" ||
      t == "int16_t")
    return VoxelType::I16;
  if (t == "uint" || t == "unsigned int" || t == "uint32" || t == "uint32_t") return VoxelType::U32;
  if (t == "int" || t == "signed int" || t == "int32" || t == "int32_t") return VoxelType::I32;
  if (t == "float") return VoxelType::F32;
  if (t == "double") return VoxelType::F64;
  throwFormat(file, "type", t0, "unsupported NRRD voxel type",
              "uchar, signed char, ushort, short, uint, int, float or double");
}

const char* nrrdTypeName(VoxelType t) {
  switch (t) {
    case VoxelType::U8: return "uint8";
    case VoxelType::I8: return "int8";
    case VoxelType::U16: return "uint16";
    case VoxelType::I16: return "int16";
    case VoxelType::U32: return "uint32";
    case VoxelType::I32: return "int32";
    case VoxelType::F32: return "float";
    case VoxelType::F64: return "double";
  }
  return "?";
}

/// Parses "(a,b,c)" vectors separated by spaces; "none" entries are returned as empty.
std::vector<std::vector<double>> parseNrrdVectors(const std::string& file, const std::string& field,
                                                  const std::string& text) {
  std::vector<std::vector<double>> out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (std::isspace(static_cast<unsigned char>(text[i]))) { ++i; continue; }
    if (text.compare(i, 4, "none") == 0) { out.push_back({}); i += 4; continue; }
    if (text[i] != '(') throwFormat(file, field, text, "malformed vector list", "(x,y,z) (x,y,z) ...");
    std::size_t j = text.find(')', i);
    if (j == std::string::npos) throwFormat(file, field, text, "unclosed '('", "(x,y,z)");
    std::string inner = text.substr(i + 1, j - i - 1);
    std::vector<double> v;
    std::stringstream ss(inner);
    std::string item;
    while (std::getline(ss, item, ',')) v.push_back(parseDouble(file, field, item));
    out.push_back(v);
    i = j + 1;
  }
  return out;
}

DataHeader parseNrrd(const std::string& path, std::uint64_t maxBytes) {
  std::uint64_t size = fileSize(path);
  FilePtr f = openRead(path);
  // header: lines up to the first empty line (or EOF for a detached .nhdr); at most 1 MiB
  {
    char magic[8] = {0};
    std::size_t got = std::fread(magic, 1, 8, f.get());
    if (got < 7 || std::memcmp(magic, "NRRD000", 7) != 0)
      throwFormat(path, "magic", std::string(magic, std::min<std::size_t>(got, 4)), "not a NRRD file",
                  "first line NRRD0001 .. NRRD0005");
    std::rewind(f.get());
  }
  std::string header;
  std::uint64_t dataStart = 0;
  {
    std::string line;
    int c;
    bool sawBlank = false;
    while ((c = std::fgetc(f.get())) != EOF) {
      ++dataStart;
      if (c == '\n') {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty()) { sawBlank = true; break; }
        header += line + '\n';
        line.clear();
      } else {
        line += static_cast<char>(c);
      }
      if (dataStart > (1u << 20)) throwFormat(path, "header", {}, "NRRD header longer than 1 MiB or missing blank line");
    }
    if (!sawBlank && !line.empty()) header += line + '\n';
  }
  if (header.compare(0, 7, "NRRD000") != 0)
    throwFormat(path, "magic", header.substr(0, std::min<std::size_t>(header.size(), 12)), "not a NRRD file",
                "first line NRRD0001 .. NRRD0005");
  DataHeader h;
  h.info.format = "nrrd";
  std::istringstream is(header);
  std::string line;
  std::getline(is, line);  // magic
  std::string typeText, sizesText, encodingText = "raw", endianText, dataFileText;
  std::string spacingsText, directionsText, originText, unitsText, dimensionText;
  std::int64_t byteSkip = 0;
  bool haveType = false, haveSizes = false, haveDimension = false, haveEncoding = false;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::size_t colon = line.find(':');
    if (colon == std::string::npos) throwFormat(path, "header", line, "malformed NRRD header line", "\"field: value\"");
    if (colon + 1 < line.size() && line[colon + 1] == '=') continue;  // key/value pairs "key:=value"
    std::string key = lower(trim(line.substr(0, colon)));
    std::string val = trim(line.substr(colon + 1));
    if (key == "type") { typeText = val; haveType = true; }
    else if (key == "dimension") { dimensionText = val; haveDimension = true; }
    else if (key == "sizes") { sizesText = val; haveSizes = true; }
    else if (key == "encoding") { encodingText = val; haveEncoding = true; }
    else if (key == "endian") endianText = val;
    else if (key == "data file" || key == "datafile") dataFileText = val;
    else if (key == "spacings") spacingsText = val;
    else if (key == "space directions") directionsText = val;
    else if (key == "space origin") originText = val;
    else if (key == "space units") unitsText = val;
    else if (key == "byte skip" || key == "byteskip") byteSkip = parseInt(path, "byte skip", val);
    else if (key == "line skip" || key == "lineskip") {
      h.lineSkip = parseInt(path, "line skip", val);
      if (h.lineSkip < 0) throwFormat(path, "line skip", val, "negative line skip", ">= 0");
    }
    else if (key == "space") {
      std::string s = lower(val);
      if (s == "right-anterior-superior" || s == "ras" || s == "left-posterior-superior" || s == "lps" ||
          s == "3d-right-handed" || s == "3d-left-handed" || s == "scanner-xyz" || s == "left-anterior-superior" ||
          s == "las")
        ;  // physical frame name; coordinates are used as given
      else
        throwFormat(path, "space", val, "unsupported NRRD space", "a 3-D space");
    } else if (key == "space dimension") {
      if (parseInt(path, key, val) != 3) throwFormat(path, key, val, "unsupported space dimension", "3");
    }
    // other fields (content, kinds, centerings, min/max, labels, ...) carry no geometry we need
  }
  if (!haveType) throwFormat(path, "type", {}, "missing NRRD field");
  if (!haveDimension) throwFormat(path, "dimension", {}, "missing NRRD field");
  if (!haveSizes) throwFormat(path, "sizes", {}, "missing NRRD field");
  (void)haveEncoding;
  h.info.type = nrrdType(path, typeText);
  std::int64_t dim = parseInt(path, "dimension", dimensionText);
  if (dim != 3) throwFormat(path, "dimension", dimensionText, "unsupported NRRD dimension", "3");
  h.info.dims = parseDims3(path, "sizes", sizesText, maxBytes, voxelTypeSize(h.info.type));

  std::string enc = lower(encodingText);
  if (enc == "raw") h.encoding = Encoding::Raw;
  else if (enc == "gzip" || enc == "gz") h.encoding = Encoding::Zlib;
  else throwFormat(path, "encoding", encodingText, "unsupported NRRD encoding", "raw or gzip");

  if (voxelTypeSize(h.info.type) > 1) {
    std::string e = lower(endianText);
    if (e == "little") h.bigEndian = false;
    else if (e == "big") h.bigEndian = true;
    else if (e.empty()) throwFormat(path, "endian", {}, "missing NRRD field (required for multi-byte types)", "little or big");
    else throwFormat(path, "endian", endianText, "unknown endianness", "little or big");
  }

  double unit = 1.0;
  if (!unitsText.empty()) {
    std::vector<std::string> us;
    for (std::size_t i = 0; i < unitsText.size();) {
      std::size_t a = unitsText.find('"', i);
      if (a == std::string::npos) break;
      std::size_t b = unitsText.find('"', a + 1);
      if (b == std::string::npos) throwFormat(path, "space units", unitsText, "unclosed quote");
      us.push_back(unitsText.substr(a + 1, b - a - 1));
      i = b + 1;
    }
    if (us.size() != 3) throwFormat(path, "space units", unitsText, "expected three quoted units", "\"m\" \"m\" \"m\"");
    if (!(us[0] == us[1] && us[1] == us[2])) throwFormat(path, "space units", unitsText, "mixed units", "one unit for all axes");
    auto fct = unitFactor(us[0]);
    if (!fct) throwFormat(path, "space units", us[0], "unknown length unit", "m, mm, um or nm");
    unit = *fct;
  }
  if (!directionsText.empty()) {
    auto vecs = parseNrrdVectors(path, "space directions", directionsText);
    if (vecs.size() != 3) throwFormat(path, "space directions", directionsText, "expected three vectors");
    for (int a = 0; a < 3; ++a) {
      if (vecs[a].size() != 3) throwFormat(path, "space directions", directionsText, "expected 3-component vectors");
      for (int b = 0; b < 3; ++b)
        if (a != b && std::abs(vecs[a][b]) > 1e-9 * std::abs(vecs[a][a]))
          throwFormat(path, "space directions", directionsText, "rotated/sheared axes are not supported",
                      "axis-aligned directions (diagonal)");
      double len = std::abs(vecs[a][a]);
      if (!(len > 0)) throwFormat(path, "space directions", directionsText, "zero voxel size");
      h.info.voxelSize[a] = len * unit;
    }
    h.info.voxelSizeKnown = true;
  } else if (!spacingsText.empty()) {
    auto w = splitWs(spacingsText);
    if (w.size() != 3) throwFormat(path, "spacings", spacingsText, "expected three spacings");
    bool ok = true;
    for (int a = 0; a < 3; ++a) {
      if (lower(w[a]) == "nan") { ok = false; continue; }
      double s = parseDouble(path, "spacings", w[a]);
      if (!(s > 0)) throwFormat(path, "spacings", spacingsText, "non-positive spacing", "> 0");
      h.info.voxelSize[a] = s * unit;
    }
    h.info.voxelSizeKnown = ok;
  }
  if (!originText.empty()) {
    auto vecs = parseNrrdVectors(path, "space origin", originText);
    if (vecs.size() != 1 || vecs[0].size() != 3) throwFormat(path, "space origin", originText, "expected one 3-vector", "(x,y,z)");
    for (int a = 0; a < 3; ++a) h.info.origin[a] = vecs[0][a] * unit;
  }

  if (dataFileText.empty()) {
    if (lowerExtension(path) == ".nhdr") throwFormat(path, "data file", {}, "detached header without 'data file' field");
    h.dataFile = path;
    h.offset = dataStart;
    if (h.offset > size) h.offset = size;
  } else {
    if (dataFileText == "LIST" || dataFileText.rfind("LIST ", 0) == 0 || splitWs(dataFileText).size() > 1)
      throwFormat(path, "data file", dataFileText, "multi-file NRRD data are not supported", "one data file");
    fs::path df(dataFileText);
    h.dataFile = (df.is_absolute() ? df : fs::path(path).parent_path() / df).string();
    h.offset = 0;
  }
  if (byteSkip == -1) {
    if (h.encoding != Encoding::Raw) throwFormat(path, "byte skip", "-1", "byte skip -1 needs raw encoding");
    h.offsetFromEnd = true;
  } else if (byteSkip < 0) {
    throwFormat(path, "byte skip", std::to_string(byteSkip), "invalid byte skip", ">= 0 or -1");
  } else {
    h.offset += static_cast<std::uint64_t>(byteSkip);
    if (byteSkip > 0) h.exactSize = false;
  }
  if (h.lineSkip > 0) h.exactSize = false;
  return h;
}

std::string nrrdHeaderText(const RawView& v, bool gzip, const std::string& dataFile) {
  std::string s = "NRRD0004\n# written by grainlab\n";
  s += fmt::format("type: {}\ndimension: 3\nspace: 3D-right-handed\nsizes: {} {} {}\n", nrrdTypeName(v.type), v.dims.x(),
                   v.dims.y(), v.dims.z());
  s += fmt::format("space directions: ({:.17g},0,0) (0,{:.17g},0) (0,0,{:.17g})\n", v.voxelSize.x(), v.voxelSize.y(),
                   v.voxelSize.z());
  s += "space units: \"m\" \"m\" \"m\"\n";
  s += fmt::format("space origin: ({:.17g},{:.17g},{:.17g})\n", v.origin.x(), v.origin.y(), v.origin.z());
  s += "kinds: domain domain domain\n";
  if (voxelTypeSize(v.type) > 1) s += "endian: little\n";
  s += gzip ? "encoding: gzip\n" : "encoding: raw\n";
  if (!dataFile.empty()) s += "data file: " + dataFile + "\n";
  return s;
}

// ---------------------------------------------------------------------------------------------
// MetaImage

VoxelType metaType(const std::string& file, const std::string& t) {
  static const std::pair<const char*, VoxelType> table[] = {
      {"MET_UCHAR", VoxelType::U8},   {"MET_CHAR", VoxelType::I8},   {"MET_USHORT", VoxelType::U16},
      {"MET_SHORT", VoxelType::I16},  {"MET_UINT", VoxelType::U32},  {"MET_INT", VoxelType::I32},
      {"MET_ULONG", VoxelType::U32},  {"MET_LONG", VoxelType::I32},  {"MET_FLOAT", VoxelType::F32},
      {"MET_DOUBLE", VoxelType::F64}};
  for (const auto& [n, ty] : table)
    if (t == n) return ty;
  throwFormat(file, "ElementType", t, "unsupported MetaImage element type",
              "MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT or MET_DOUBLE");
}

const char* metaTypeName(VoxelType t) {
  switch (t) {
    case VoxelType::U8: return "MET_UCHAR";
    case VoxelType::I8: return "MET_CHAR";
    case VoxelType::U16: return "MET_USHORT";
    case VoxelType::I16: return "MET_SHORT";
    case VoxelType::U32: return "MET_UINT";
    case VoxelType::I32: return "MET_INT";
    case VoxelType::F32: return "MET_FLOAT";
    case VoxelType::F64: return "MET_DOUBLE";
  }
  return "?";
}

DataHeader parseMeta(const std::string& path, std::uint64_t maxBytes) {
  std::uint64_t size = fileSize(path);
  FilePtr f = openRead(path);
  DataHeader h;
  h.info.format = "mhd";
  std::string line;
  std::uint64_t pos = 0;
  bool haveDims = false, haveType = false, haveFile = false;
  std::string dimsText, elementFile;
  std::int64_t headerSize = 0;
  bool haveHeaderSize = false;
  bool compressed = false;
  int c;
  auto readLine = [&]() -> bool {
    line.clear();
    bool any = false;
    while ((c = std::fgetc(f.get())) != EOF) {
      any = true;
      ++pos;
      if (c == '\n') break;
      line += static_cast<char>(c);
      if (line.size() > 65536) throwFormat(path, "header", {}, "MetaImage header line too long (not a header?)");
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return any;
  };
  int lineNo = 0;
  while (!haveFile && readLine()) {
    ++lineNo;
    if (trim(line).empty()) continue;
    std::size_t eq = line.find('=');
    if (eq == std::string::npos) throwFormat(path, "header", line, fmt::format("malformed MetaImage line {}", lineNo), "\"Key = Value\"");
    std::string key = trim(line.substr(0, eq));
    std::string val = trim(line.substr(eq + 1));
    if (lineNo == 1 && key != "ObjectType" && key != "NDims")
      throwFormat(path, "header", line, "not a MetaImage header", "first line ObjectType = Image or NDims = 3");
    if (key == "ObjectType") {
      if (val != "Image") throwFormat(path, key, val, "unsupported MetaImage object type", "Image");
    } else if (key == "NDims") {
      if (parseInt(path, key, val) != 3) throwFormat(path, key, val, "unsupported number of dimensions", "3");
    } else if (key == "DimSize") { dimsText = val; haveDims = true; }
    else if (key == "ElementType") { h.info.type = metaType(path, val); haveType = true; }
    else if (key == "ElementSpacing" || key == "ElementSize") {
      auto w = splitWs(val);
      if (w.size() != 3) throwFormat(path, key, val, "expected three values");
      for (int a = 0; a < 3; ++a) {
        h.info.voxelSize[a] = parseDouble(path, key, w[a]);
        if (!(h.info.voxelSize[a] > 0)) throwFormat(path, key, val, "non-positive spacing", "> 0");
      }
      h.info.voxelSizeKnown = true;
    } else if (key == "Offset" || key == "Origin" || key == "Position") {
      auto w = splitWs(val);
      if (w.size() != 3) throwFormat(path, key, val, "expected three values");
      for (int a = 0; a < 3; ++a) h.info.origin[a] = parseDouble(path, key, w[a]);
    } else if (key == "BinaryDataByteOrderMSB" || key == "ElementByteOrderMSB") {
      h.bigEndian = lower(val) == "true";
    } else if (key == "CompressedData") {
      compressed = lower(val) == "true";
    } else if (key == "HeaderSize") {
      headerSize = parseInt(path, key, val);
      haveHeaderSize = true;
    } else if (key == "ElementNumberOfChannels") {
      if (parseInt(path, key, val) != 1) throwFormat(path, key, val, "multi-channel images are not supported", "1");
    } else if (key == "TransformMatrix" || key == "Rotation" || key == "Orientation") {
      auto w = splitWs(val);
      if (w.size() != 9) throwFormat(path, key, val, "expected nine values");
      for (int i = 0; i < 9; ++i) {
        double x = parseDouble(path, key, w[i]);
        if (std::abs(x - ((i % 4 == 0) ? 1.0 : 0.0)) > 1e-9)
          throwFormat(path, key, val, "rotated images are not supported", "the identity matrix");
      }
    } else if (key == "ElementDataFile") {
      elementFile = val;
      haveFile = true;
    }
  }
  if (!haveDims) throwFormat(path, "DimSize", {}, "missing MetaImage field");
  if (!haveType) throwFormat(path, "ElementType", {}, "missing MetaImage field");
  if (!haveFile) throwFormat(path, "ElementDataFile", {}, "missing MetaImage field");
  h.info.dims = parseDims3(path, "DimSize", dimsText, maxBytes, voxelTypeSize(h.info.type));
  h.encoding = compressed ? Encoding::Zlib : Encoding::Raw;
  if (elementFile == "LOCAL") {
    h.dataFile = path;
    h.offset = pos;
    if (h.offset > size) h.offset = size;
  } else {
    if (elementFile == "LIST" || elementFile.find('%') != std::string::npos || splitWs(elementFile).size() > 1)
      throwFormat(path, "ElementDataFile", elementFile, "multi-file MetaImage data are not supported", "one file or LOCAL");
    fs::path df(elementFile);
    h.dataFile = (df.is_absolute() ? df : fs::path(path).parent_path() / df).string();
    h.offset = 0;
  }
  if (haveHeaderSize) {
    if (headerSize == -1) {
      if (compressed) throwFormat(path, "HeaderSize", "-1", "HeaderSize -1 needs uncompressed data");
      h.offsetFromEnd = true;
    } else if (headerSize < 0) {
      throwFormat(path, "HeaderSize", std::to_string(headerSize), "invalid header size", ">= 0 or -1");
    } else {
      h.offset += static_cast<std::uint64_t>(headerSize);
    }
  }
  return h;
}

std::string metaHeaderText(const RawView& v, bool compressed, std::size_t compressedSize, const std::string& dataFile) {
  std::string s = "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n";
  s += fmt::format("CompressedData = {}\n", compressed ? "True" : "False");
  if (compressed) s += fmt::format("CompressedDataSize = {}\n", compressedSize);
  s += "TransformMatrix = 1 0 0 0 1 0 0 0 1\n";
  s += fmt::format("Offset = {:.17g} {:.17g} {:.17g}\n", v.origin.x(), v.origin.y(), v.origin.z());
  s += "CenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\n";
  s += fmt::format("ElementSpacing = {:.17g} {:.17g} {:.17g}\n", v.voxelSize.x(), v.voxelSize.y(), v.voxelSize.z());
  s += fmt::format("DimSize = {} {} {}\n", v.dims.x(), v.dims.y(), v.dims.z());
  s += fmt::format("ElementType = {}\n", metaTypeName(v.type));
  s += "ElementDataFile = " + dataFile + "\n";
  return s;
}

// ---------------------------------------------------------------------------------------------
// reading the voxel bytes a DataHeader describes

void readData(const DataHeader& h, const std::string& headerPath, std::uint64_t maxBytes, const detail::SinkFactory& start) {
  const std::size_t ts = voxelTypeSize(h.info.type);
  checkDims(headerPath, h.info.dims.x(), h.info.dims.y(), h.info.dims.z(), ts, maxBytes);
  const std::uint64_t n = static_cast<std::uint64_t>(h.info.dims.x()) * h.info.dims.y() * h.info.dims.z() * ts;
  std::uint64_t size = fileSize(h.dataFile);
  std::uint64_t offset = h.offset;
  if (h.lineSkip > 0) {
    FilePtr f = openRead(h.dataFile);
    std::int64_t lines = 0;
    int c;
    std::uint64_t p = 0;
    while (lines < h.lineSkip && (c = std::fgetc(f.get())) != EOF) {
      ++p;
      if (c == '\n') ++lines;
    }
    if (lines < h.lineSkip) throwFormat(h.dataFile, "line skip", std::to_string(h.lineSkip), "file has fewer lines");
    offset += p;
  }
  if (h.encoding == Encoding::Raw) {
    if (h.offsetFromEnd) {
      if (size < n)
        throwFormat(h.dataFile, "data", fmt::format("{} bytes", size), "truncated voxel data",
                    fmt::format("{} bytes for {} {} voxels", n, dimsText(h.info.dims), voxelTypeName(h.info.type)));
      offset = size - n;
    }
    std::uint64_t avail = size > offset ? size - offset : 0;
    if (avail < n)
      throwFormat(h.dataFile, "data", fmt::format("{} bytes", avail), "truncated voxel data",
                  fmt::format("{} bytes for {} {} voxels", n, dimsText(h.info.dims), voxelTypeName(h.info.type)));
    if (h.exactSize && !h.offsetFromEnd && avail > n)
      throwFormat(h.dataFile, "data", fmt::format("{} bytes", avail),
                  "file holds more voxel data than the header dimensions describe",
                  fmt::format("{} bytes for {} {} voxels", n, dimsText(h.info.dims), voxelTypeName(h.info.type)));
    detail::VoxelSink sink = start(h.info);
    streamExact(h.dataFile, offset, n, ts, h.bigEndian, sink);
  } else {
    if (offset >= size) throwFormat(h.dataFile, "data", "0 bytes", "no compressed voxel data");
    detail::VoxelSink sink = start(h.info);
    inflateExact(h.dataFile, offset, n, ts, h.bigEndian, sink);
  }
}

DataHeader rawHeader(const std::string& path, const VolumeReadOptions& o) {
  if (!o.rawDims || !o.rawType)
    throw Error(Error::Info{ErrorKind::Usage, path, "raw_dims", {}, "a headerless raw file needs its dimensions and voxel type",
                            "--raw-dims X,Y,Z and --raw-type"});
  DataHeader h;
  h.info.format = "raw";
  h.info.type = *o.rawType;
  const Vec3i& d = *o.rawDims;
  checkDims(path, d.x(), d.y(), d.z(), voxelTypeSize(h.info.type), o.maxBytes);
  h.info.dims = d;
  h.dataFile = path;
  h.offset = o.rawHeaderBytes;
  h.bigEndian = o.rawBigEndian;
  return h;
}

// ---------------------------------------------------------------------------------------------
// dispatch

enum class Fmt { Tiff, TiffSlices, Nrrd, Meta, Raw, Hdf5, Vdb, Vti };

Fmt formatOf(const std::string& path, const VolumeReadOptions& o, bool forWrite) {
  std::error_code ec;
  if (!forWrite && fs::is_directory(path, ec)) return Fmt::TiffSlices;
  std::string e = lowerExtension(path);
  if (e == ".tif" || e == ".tiff") return Fmt::Tiff;
  if (e == ".nrrd" || e == ".nhdr") return Fmt::Nrrd;
  if (e == ".mhd" || e == ".mha") return Fmt::Meta;
  if (e == ".h5" || e == ".hdf5" || e == ".hdf" || e == ".nxs") return Fmt::Hdf5;
  if (e == ".vdb") return Fmt::Vdb;
  if (e == ".vti") return Fmt::Vti;
  if (e == ".raw" || e == ".bin" || e == ".vol" || e == ".dat" || o.rawDims) return Fmt::Raw;
  if (!forWrite) {
    // sniff the magic bytes
    if (!fs::exists(path, ec)) throwIo(path, "file does not exist");
    unsigned char m[8] = {0};
    FilePtr f = openRead(path);
    std::size_t got = std::fread(m, 1, 8, f.get());
    if (got >= 4 && std::memcmp(m, "NRRD", 4) == 0) return Fmt::Nrrd;
    if (got >= 4 && (std::memcmp(m, "II*\0", 4) == 0 || std::memcmp(m, "MM\0*", 4) == 0 ||
                     std::memcmp(m, "II+\0", 4) == 0 || std::memcmp(m, "MM\0+", 4) == 0))
      return Fmt::Tiff;
    if (got >= 8 && std::memcmp(m, "\x89HDF\r\n\x1a\n", 8) == 0) return Fmt::Hdf5;
  }
  throwFormat(path, "extension", e.empty() ? "(none)" : e, "unknown volume format",
              forWrite ? ".h5, .nrrd, .nhdr, .mhd, .tif, .raw, .vdb or .vti"
                       : ".tif/.tiff, a folder of TIFF slices, .nrrd/.nhdr, .mhd/.mha, .raw (with --raw-dims), .h5, .vdb");
}

void applyOverrides(VolumeInfo& info, const VolumeReadOptions& o, const std::string& path) {
  if (o.voxelSize) {
    if (!(*o.voxelSize > 0) || !std::isfinite(*o.voxelSize))
      throwValue(path, "voxel_size", fmt::format("{}", *o.voxelSize), "voxel size must be positive", "> 0");
    info.voxelSize = Vec3::Constant(*o.voxelSize);
    info.voxelSizeKnown = true;
  }
}

void readRawAny(const std::string& path, const VolumeReadOptions& o, Fmt f, const detail::SinkFactory& start) {
  switch (f) {
    case Fmt::Tiff: detail::readTiff(path, o.maxBytes, start); return;
    case Fmt::TiffSlices: detail::readTiffSlices(path, o.maxBytes, start); return;
    case Fmt::Nrrd: readData(parseNrrd(path, o.maxBytes), path, o.maxBytes, start); return;
    case Fmt::Meta: readData(parseMeta(path, o.maxBytes), path, o.maxBytes, start); return;
    case Fmt::Raw: readData(rawHeader(path, o), path, o.maxBytes, start); return;
    default: break;
  }
  throw Error(ErrorKind::Internal, "readRawAny: unexpected format");
}

template <typename S, typename T>
void convertInto(const unsigned char* src, T* dst, std::size_t n) {
  const S* s = reinterpret_cast<const S*>(src);
  for (std::size_t i = 0; i < n; ++i) dst[i] = static_cast<T>(s[i]);
}

/// Reads any raw-family format (TIFF, slices, NRRD, MetaImage, raw) into a Volume<T>, converting each
/// streamed chunk: peak memory is the output volume plus one chunk.
template <typename T>
Volume<T> readAs(const std::string& path, const VolumeReadOptions& o, Fmt f) {
  Volume<T> v;
  VoxelType type = VoxelType::U8;
  readRawAny(path, o, f, [&](const VolumeInfo& info) -> detail::VoxelSink {
    const Vec3i& d = info.dims;
    checkDims(path, d.x(), d.y(), d.z(), sizeof(T), o.maxBytes);
    if constexpr (std::is_integral_v<T>) {
      if (!isIntegerType(info.type))
        throwFormat(path, "type", voxelTypeName(info.type), "a label volume needs integer voxels",
                    "u8, i8, u16, i16, u32 or i32");
    }
    v = Volume<T>(d.x(), d.y(), d.z(), 1.0, info.origin, T{}, o.maxBytes);
    v.setVoxelSize(info.voxelSize);
    type = info.type;
    return [&, ts = voxelTypeSize(info.type)](const unsigned char* s, std::size_t nBytes, std::uint64_t offset) {
      const std::size_t first = static_cast<std::size_t>(offset / ts), n = nBytes / ts;
      if (offset % ts || nBytes % ts || first + n > v.size()) throw Error(ErrorKind::Internal, "voxel stream out of bounds");
      T* out = v.data() + first;
      switch (type) {
        case VoxelType::U8: convertInto<std::uint8_t>(s, out, n); break;
        case VoxelType::I8: convertInto<std::int8_t>(s, out, n); break;
        case VoxelType::U16: convertInto<std::uint16_t>(s, out, n); break;
        case VoxelType::I16: convertInto<std::int16_t>(s, out, n); break;
        case VoxelType::U32:
          if constexpr (std::is_integral_v<T>) {
            const std::uint32_t* u = reinterpret_cast<const std::uint32_t*>(s);
            for (std::size_t i = 0; i < n; ++i)
              if (u[i] > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max()))
                throwValue(path, "label", std::to_string(u[i]),
                           fmt::format("label at voxel index {} does not fit int32", first + i), "labels <= 2147483647");
          }
          convertInto<std::uint32_t>(s, out, n);
          break;
        case VoxelType::I32: convertInto<std::int32_t>(s, out, n); break;
        case VoxelType::F32: convertInto<float>(s, out, n); break;
        case VoxelType::F64: convertInto<double>(s, out, n); break;
      }
    };
  });
  return v;
}

struct WriteTarget {
  Fmt fmt;
  std::string path;
};

void writeNrrdFile(const std::string& path, const RawView& v, const VolumeWriteOptions& o) {
  if (lowerExtension(path) == ".nhdr") {
    fs::path p(path);
    std::string dataName = p.stem().string() + (o.compress ? ".raw.gz" : ".raw");
    std::string dataPath = (p.parent_path() / dataName).string();
    writeBinaryAtomic(dataPath, v, o.compress, o.compressionLevel, true);
    writeTextFileAtomic(path, nrrdHeaderText(v, o.compress, dataName));
  } else {
    writeBinaryAtomic(path, v, o.compress, o.compressionLevel, true, nrrdHeaderText(v, o.compress, {}) + "\n");
  }
}

void writeMetaFile(const std::string& path, const RawView& v, const VolumeWriteOptions& o) {
  fs::path p(path);
  if (lowerExtension(path) == ".mha") {
    // attached: header then data; compressed size is unknown up front -> write uncompressed
    writeBinaryAtomic(path, v, false, 0, false, metaHeaderText(v, false, 0, "LOCAL"));
    return;
  }
  std::string dataName = p.stem().string() + (o.compress ? ".zraw" : ".raw");
  std::string dataPath = (p.parent_path() / dataName).string();
  writeBinaryAtomic(dataPath, v, o.compress, o.compressionLevel, false);
  std::size_t csize = o.compress ? static_cast<std::size_t>(fileSize(dataPath)) : 0;
  writeTextFileAtomic(path, metaHeaderText(v, o.compress, csize, dataName));
}

void writeAny(const std::string& path, const RawView& v, const VolumeWriteOptions& o, const char* defaultDataset) {
  if (v.count() == 0) throwValue(path, "dimensions", dimsText(v.dims), "cannot write an empty volume", "nx, ny, nz >= 1");
  Fmt f = formatOf(path, VolumeReadOptions{}, true);
  switch (f) {
    case Fmt::Tiff: detail::writeTiff(path, v, o.compress); return;
    case Fmt::Nrrd: writeNrrdFile(path, v, o); return;
    case Fmt::Meta: writeMetaFile(path, v, o); return;
    case Fmt::Raw: writeBinaryAtomic(path, v, false, 0, false); return;
    case Fmt::Hdf5:
      detail::writeH5Volume(path, v, o.dataset.empty() ? defaultDataset : o.dataset, o.compress ? o.compressionLevel : 0);
      return;
    default: break;
  }
  throw Error(ErrorKind::Internal, "writeAny: unexpected format");
}

}  // namespace

VolumeInfo probeVolume(const std::string& path, const VolumeReadOptions& options) {
  Fmt f = formatOf(path, options, false);
  VolumeInfo info;
  switch (f) {
    case Fmt::Tiff: info = detail::probeTiff(path); break;
    case Fmt::TiffSlices: info = detail::probeTiffSlices(path); break;
    case Fmt::Nrrd: info = parseNrrd(path, std::numeric_limits<std::uint64_t>::max()).info; break;
    case Fmt::Meta: info = parseMeta(path, std::numeric_limits<std::uint64_t>::max()).info; break;
    case Fmt::Raw: {
      VolumeReadOptions o = options;
      o.maxBytes = std::numeric_limits<std::uint64_t>::max();
      DataHeader h = rawHeader(path, o);
      // 64-bit product: dims.prod() is int and overflows for large volumes
      std::uint64_t need = h.offset + static_cast<std::uint64_t>(h.info.dims.x()) * static_cast<std::uint64_t>(h.info.dims.y()) *
                                          static_cast<std::uint64_t>(h.info.dims.z()) * voxelTypeSize(h.info.type);
      std::uint64_t have = fileSize(path);
      if (have != need)
        throwFormat(path, "data", fmt::format("{} bytes", have),
                    have < need ? "truncated voxel data" : "file holds more voxel data than the given dimensions",
                    fmt::format("{} bytes", need));
      info = h.info;
      break;
    }
    case Fmt::Hdf5: info = detail::probeH5(path, options.dataset); break;
    case Fmt::Vdb: info = detail::probeVdb(path, options.dataset); break;
    case Fmt::Vti: throwFormat(path, "extension", ".vti", "VTK image data are written, not read, by grainlab", "another format");
  }
  applyOverrides(info, options, path);
  return info;
}

Volume<float> readVolumeF(const std::string& path, const VolumeReadOptions& options) {
  Fmt f = formatOf(path, options, false);
  Volume<float> v;
  if (f == Fmt::Hdf5) {
    H5File h5(path, H5File::Mode::Read);
    std::string ds = detail::resolveH5Dataset(path, options.dataset, {kH5GreyDataset, "/grey", kH5LabelDataset, kH5MaskDataset});
    v = h5.readVolume<float>(ds, options.maxBytes);
  } else if (f == Fmt::Vdb) {
    v = detail::readVdbF(path, options.dataset, options.maxBytes);
  } else if (f == Fmt::Vti) {
    throwFormat(path, "extension", ".vti", "VTK image data are written, not read, by grainlab", "another format");
  } else {
    v = readAs<float>(path, options, f);
  }
  VolumeInfo info;
  info.voxelSize = v.voxelSize3();
  applyOverrides(info, options, path);
  if (options.voxelSize) v.setVoxelSize(info.voxelSize);
  return v;
}

LabelVolume readLabels(const std::string& path, const VolumeReadOptions& options) {
  Fmt f = formatOf(path, options, false);
  LabelVolume v;
  if (f == Fmt::Hdf5) {
    std::string ds = detail::resolveH5Dataset(path, options.dataset, {kH5LabelDataset, kH5MaskDataset});
    VolumeInfo info = detail::probeH5(path, ds);
    if (!isIntegerType(info.type))
      throwFormat(path, ds, voxelTypeName(info.type), "a label volume needs integer voxels", "an integer dataset");
    H5File h5(path, H5File::Mode::Read);
    v = h5.readVolume<std::int32_t>(ds, options.maxBytes);
  } else if (f == Fmt::Vdb) {
    v = detail::readVdbLabels(path, options.dataset, options.maxBytes);
  } else if (f == Fmt::Vti) {
    throwFormat(path, "extension", ".vti", "VTK image data are written, not read, by grainlab", "another format");
  } else {
    v = readAs<std::int32_t>(path, options, f);
  }
  if (options.voxelSize) {
    VolumeInfo info;
    applyOverrides(info, options, path);
    v.setVoxelSize(info.voxelSize);
  }
  return v;
}

void writeVolume(const std::string& path, const Volume<float>& v, const VolumeWriteOptions& o) {
  std::string e = lowerExtension(path);
  if (e == ".vti") { writeImageVti(path, v); return; }
  if (e == ".vdb") { detail::writeVdb(path, v); return; }
  writeAny(path, detail::viewOf(v), o, kH5GreyDataset);
}

void writeVolume(const std::string& path, const LabelVolume& v, const VolumeWriteOptions& o) {
  std::string e = lowerExtension(path);
  if (e == ".vti") { writeImageVti(path, v); return; }
  if (e == ".vdb") { detail::writeVdb(path, v); return; }
  if (e == ".tif" || e == ".tiff") {
    bool fits = !v.empty();
    for (std::size_t i = 0; i < v.size() && fits; ++i) fits = v[i] >= 0 && v[i] <= 65535;
    if (fits) {
      Volume<std::uint16_t> u = v.like<std::uint16_t>();
      for (std::size_t i = 0; i < v.size(); ++i) u[i] = static_cast<std::uint16_t>(v[i]);
      detail::writeTiff(path, detail::viewOf(u), o.compress);
      return;
    }
  }
  writeAny(path, detail::viewOf(v), o, kH5LabelDataset);
}

void writeVolume(const std::string& path, const Volume<std::uint8_t>& v, const VolumeWriteOptions& o) {
  std::string e = lowerExtension(path);
  if (e == ".vti") { writeImageVti(path, v); return; }
  if (e == ".vdb") {
    Volume<float> f = v.like<float>();
    for (std::size_t i = 0; i < v.size(); ++i) f[i] = v[i];
    detail::writeVdb(path, f);
    return;
  }
  writeAny(path, detail::viewOf(v), o, kH5MaskDataset);
}

void writeVolume(const std::string& path, const Volume<std::uint16_t>& v, const VolumeWriteOptions& o) {
  std::string e = lowerExtension(path);
  if (e == ".vti" || e == ".vdb") {
    LabelVolume l = v.like<std::int32_t>();
    for (std::size_t i = 0; i < v.size(); ++i) l[i] = v[i];
    writeVolume(path, l, o);
    return;
  }
  writeAny(path, detail::viewOf(v), o, kH5GreyDataset);
}

void writeVolume(const std::string& path, const Volume<float>& v) { writeVolume(path, v, VolumeWriteOptions{}); }
void writeVolume(const std::string& path, const LabelVolume& v) { writeVolume(path, v, VolumeWriteOptions{}); }
void writeVolume(const std::string& path, const Volume<std::uint8_t>& v) { writeVolume(path, v, VolumeWriteOptions{}); }

void writeTiffSlices(const std::string& dir, const Volume<float>& v, bool compress) {
  detail::writeTiffSlices(dir, detail::viewOf(v), compress);
}
void writeTiffSlices(const std::string& dir, const Volume<std::uint16_t>& v, bool compress) {
  detail::writeTiffSlices(dir, detail::viewOf(v), compress);
}
void writeTiffSlices(const std::string& dir, const Volume<std::uint8_t>& v, bool compress) {
  detail::writeTiffSlices(dir, detail::viewOf(v), compress);
}

void requireFiniteVolume(const Volume<float>& v, const std::string& file) {
  const std::size_t n = v.size();
  const float* p = v.data();
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(p[i])) {
      std::size_t nx = static_cast<std::size_t>(v.nx()), ny = static_cast<std::size_t>(v.ny());
      std::size_t x = i % nx, y = (i / nx) % ny, z = i / (nx * ny);
      throwValue(file, fmt::format("voxel ({}, {}, {})", x, y, z), fmt::format("{}", p[i]),
                 "non-finite grey value", "finite values (mask NaN voxels before this step)");
    }
  }
}

}  // namespace grainlab::io
