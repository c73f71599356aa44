// TIFF volumes with libtiff: multi-page files (one page per z) and folders of 2-D slices.
// Voxel size: grainlab's own description keys, else the ImageJ description (unit=, spacing=), else the
// TIFF resolution tags with a centimetre/inch unit.
#include <tiffio.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <unistd.h>

#include "grainlab/core/atomic_file.h"
#include "io_detail.h"

namespace grainlab::io::detail {
namespace fs = std::filesystem;

namespace {

thread_local std::string tlsTiffError;

void tiffErrorHandler(const char* module, const char* fmtStr, va_list ap) {
  char buf[1024];
  std::vsnprintf(buf, sizeof buf, fmtStr, ap);
  if (!tlsTiffError.empty()) tlsTiffError += "; ";
  tlsTiffError += (module ? std::string(module) + ": " : std::string()) + buf;
}
void tiffWarningHandler(const char*, const char*, va_list) {}

void installHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    TIFFSetErrorHandler(tiffErrorHandler);
    TIFFSetWarningHandler(tiffWarningHandler);
  });
}

std::string takeTiffError() {
  std::string s = tlsTiffError;
  tlsTiffError.clear();
  return s.empty() ? std::string("libtiff reported no detail") : s;
}

struct TiffCloser {
  void operator()(TIFF* t) const { if (t) TIFFClose(t); }
};
using TiffPtr = std::unique_ptr<TIFF, TiffCloser>;

TiffPtr openTiff(const std::string& path) {
  installHandlers();
  std::error_code ec;
  if (!fs::exists(path, ec)) throwIo(path, "file does not exist");
  if (fs::is_directory(path, ec)) throwIo(path, "is a directory, expected a TIFF file");
  tlsTiffError.clear();
  TIFF* t = TIFFOpen(path.c_str(), "rm");  // m: no memory-mapping (truncated files fail cleanly)
  if (!t) throwFormat(path, "header", {}, "not a readable TIFF file (" + takeTiffError() + ")");
  return TiffPtr(t);
}

struct PageInfo {
  std::uint32_t width = 0, height = 0;
  VoxelType type = VoxelType::U8;
  std::uint16_t compression = COMPRESSION_NONE;
  bool tiled = false;
};

PageInfo pageInfo(TIFF* t, const std::string& path, int page) {
  PageInfo p;
  std::uint16_t bps = 1, spp = 1, fmtv = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
  if (!TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &p.width) || !TIFFGetField(t, TIFFTAG_IMAGELENGTH, &p.height))
    throwFormat(path, fmt::format("page {} ImageWidth/ImageLength", page), {}, "missing TIFF tag");
  TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &fmtv);
  TIFFGetFieldDefaulted(t, TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &p.compression);
  if (spp != 1)
    throwFormat(path, fmt::format("page {} SamplesPerPixel", page), std::to_string(spp),
                "colour / multi-channel TIFF is not a grey voxel stack", "1");
  std::optional<VoxelType> ty;
  if (fmtv == SAMPLEFORMAT_UINT || fmtv == SAMPLEFORMAT_VOID) {
    if (bps == 8) ty = VoxelType::U8;
    if (bps == 16) ty = VoxelType::U16;
    if (bps == 32) ty = VoxelType::U32;
  } else if (fmtv == SAMPLEFORMAT_INT) {
    if (bps == 8) ty = VoxelType::I8;
    if (bps == 16) ty = VoxelType::I16;
    if (bps == 32) ty = VoxelType::I32;
  } else if (fmtv == SAMPLEFORMAT_IEEEFP) {
    if (bps == 32) ty = VoxelType::F32;
    if (bps == 64) ty = VoxelType::F64;
  }
  if (!ty)
    throwFormat(path, fmt::format("page {} BitsPerSample/SampleFormat", page), fmt::format("{} bits, format {}", bps, fmtv),
                "unsupported TIFF sample type", "8/16/32-bit unsigned or signed integers, 32/64-bit float");
  p.type = *ty;
  p.tiled = TIFFIsTiled(t) != 0;
  return p;
}

/// Parses "key=value" lines of an ImageJ/grainlab ImageDescription.
std::map<std::string, std::string> descriptionKeys(TIFF* t) {
  std::map<std::string, std::string> m;
  char* desc = nullptr;
  if (!TIFFGetField(t, TIFFTAG_IMAGEDESCRIPTION, &desc) || !desc) return m;
  std::istringstream is(desc);
  std::string line;
  while (std::getline(is, line)) {
    auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    m[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return m;
}

std::optional<double> unitToMetres(std::string u) {
  std::transform(u.begin(), u.end(), u.begin(), [](unsigned char c) { return std::tolower(c); });
  if (u == "m" || u == "meter" || u == "metre") return 1.0;
  if (u == "mm" || u == "millimeter" || u == "millimetre") return 1e-3;
  if (u == "cm") return 1e-2;
  if (u == "micron" || u == "microns" || u == "um" || u == "\xc2\xb5m" || u == "\\u00b5m" || u == "micrometer") return 1e-6;
  if (u == "nm" || u == "nanometer") return 1e-9;
  if (u == "inch" || u == "in") return 0.0254;
  return std::nullopt;
}

bool parse3(const std::string& s, Vec3& out) {
  double a, b, c;
  if (std::sscanf(s.c_str(), "%lf,%lf,%lf", &a, &b, &c) != 3) return false;
  out = Vec3(a, b, c);
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}

/// Fills voxel size and origin of `info` from the first page's tags.
void geometryFromTags(TIFF* t, VolumeInfo& info) {
  auto keys = descriptionKeys(t);
  Vec3 h, o;
  if (keys.count("grainlab_voxel_size_m") && parse3(keys["grainlab_voxel_size_m"], h) && (h.array() > 0).all()) {
    info.voxelSize = h;
    info.voxelSizeKnown = true;
    if (keys.count("grainlab_origin_m") && parse3(keys["grainlab_origin_m"], o)) info.origin = o;
    return;
  }
  float xr = 0, yr = 0;
  std::uint16_t resUnit = RESUNIT_NONE;
  bool haveRes = TIFFGetField(t, TIFFTAG_XRESOLUTION, &xr) && TIFFGetField(t, TIFFTAG_YRESOLUTION, &yr) && xr > 0 && yr > 0;
  TIFFGetFieldDefaulted(t, TIFFTAG_RESOLUTIONUNIT, &resUnit);
  std::optional<double> unit;
  if (keys.count("ImageJ") && keys.count("unit")) unit = unitToMetres(keys["unit"]);
  else if (resUnit == RESUNIT_CENTIMETER) unit = 1e-2;
  else if (resUnit == RESUNIT_INCH) unit = 0.0254;
  if (haveRes && unit) {
    info.voxelSize.x() = *unit / xr;
    info.voxelSize.y() = *unit / yr;
    info.voxelSize.z() = info.voxelSize.x();
    if (keys.count("spacing")) {
      double s = std::atof(keys["spacing"].c_str());
      if (s > 0 && std::isfinite(s)) info.voxelSize.z() = s * *unit;
    }
    info.voxelSizeKnown = true;
    for (int a = 0; a < 3; ++a) {
      const char* k[] = {"xorigin", "yorigin", "zorigin"};
      if (keys.count(k[a])) info.origin[a] = -std::atof(keys[k[a]].c_str()) * info.voxelSize[a];
    }
  }
}

/// Checks that the strips/tiles of the current page lie inside the file (truncation) before decoding.
void checkStrips(TIFF* t, const std::string& path, int page, const PageInfo& p, std::uint64_t fileBytes) {
  std::uint32_t n = p.tiled ? TIFFNumberOfTiles(t) : TIFFNumberOfStrips(t);
  std::uint64_t total = 0;
  for (std::uint32_t s = 0; s < n; ++s) {
    int err = 0;
    std::uint64_t off = TIFFGetStrileOffsetWithErr(t, s, &err);
    std::uint64_t cnt = TIFFGetStrileByteCountWithErr(t, s, &err);
    if (err) throwFormat(path, fmt::format("page {} strip offsets", page), {}, "corrupt strip table");
    if (off + cnt > fileBytes)
      throwFormat(path, fmt::format("page {} strip {}", page, s), fmt::format("ends at byte {}", off + cnt),
                  "truncated TIFF: image data run past the end of the file", fmt::format("file of {} bytes", fileBytes));
    total += cnt;
  }
  if (p.compression == COMPRESSION_NONE && !p.tiled) {
    std::uint64_t need = static_cast<std::uint64_t>(p.width) * p.height * voxelTypeSize(p.type);
    if (total < need)
      throwFormat(path, fmt::format("page {} data", page), fmt::format("{} bytes", total), "truncated TIFF page",
                  fmt::format("{} bytes for {}x{} {} pixels", need, p.width, p.height, voxelTypeName(p.type)));
  }
}

/// Decodes the current page into `dst` (width*height*typesize bytes).
void readPage(TIFF* t, const std::string& path, int page, const PageInfo& p, unsigned char* dst) {
  const std::size_t ts = voxelTypeSize(p.type);
  const std::size_t rowBytes = static_cast<std::size_t>(p.width) * ts;
  tlsTiffError.clear();
  if (!p.tiled) {
    std::uint32_t rps = p.height;
    TIFFGetFieldDefaulted(t, TIFFTAG_ROWSPERSTRIP, &rps);
    if (rps == 0 || rps > p.height) rps = p.height;
    std::uint32_t nStrips = TIFFNumberOfStrips(t);
    for (std::uint32_t s = 0; s < nStrips; ++s) {
      std::uint32_t row0 = s * rps;
      if (row0 >= p.height) break;
      std::uint32_t rows = std::min(rps, p.height - row0);
      tmsize_t want = static_cast<tmsize_t>(rows * rowBytes);
      tmsize_t got = TIFFReadEncodedStrip(t, s, dst + row0 * rowBytes, want);
      if (got != want)
        throwFormat(path, fmt::format("page {} strip {}", page, s), got < 0 ? "unreadable" : fmt::format("{} bytes", got),
                    "corrupt or truncated TIFF image data (" + takeTiffError() + ")", fmt::format("{} bytes", want));
    }
  } else {
    std::uint32_t tw = 0, th = 0;
    TIFFGetField(t, TIFFTAG_TILEWIDTH, &tw);
    TIFFGetField(t, TIFFTAG_TILELENGTH, &th);
    if (tw == 0 || th == 0) throwFormat(path, fmt::format("page {} TileWidth", page), "0", "invalid tile size");
    std::vector<unsigned char> tile(static_cast<std::size_t>(TIFFTileSize(t)));
    const std::size_t tileRow = static_cast<std::size_t>(tw) * ts;
    if (tile.size() < tileRow * th) throwFormat(path, fmt::format("page {} tiles", page), {}, "inconsistent tile size");
    for (std::uint32_t y = 0; y < p.height; y += th)
      for (std::uint32_t x = 0; x < p.width; x += tw) {
        if (TIFFReadTile(t, tile.data(), x, y, 0, 0) < 0)
          throwFormat(path, fmt::format("page {} tile at ({}, {})", page, x, y), "unreadable",
                      "corrupt or truncated TIFF tile (" + takeTiffError() + ")");
        std::uint32_t cw = std::min(tw, p.width - x), ch = std::min(th, p.height - y);
        for (std::uint32_t r = 0; r < ch; ++r)
          std::memcpy(dst + (static_cast<std::size_t>(y + r) * p.width + x) * ts, tile.data() + r * tileRow, cw * ts);
      }
  }
}

std::uint64_t bytesOf(const std::string& path) {
  std::error_code ec;
  auto n = fs::file_size(path, ec);
  if (ec) throwIo(path, "cannot determine file size: " + ec.message());
  return n;
}

int countPages(TIFF* t, const std::string& path) {
  // TIFFNumberOfDirectories walks the IFD chain (libtiff guards against loops)
  tlsTiffError.clear();
  tdir_t n = TIFFNumberOfDirectories(t);
  if (!tlsTiffError.empty())
    throwFormat(path, "directories", std::to_string(n), "corrupt or truncated TIFF page chain (" + takeTiffError() + ")");
  if (n == 0) throwFormat(path, "directories", "0", "TIFF file without images");
  if (!TIFFSetDirectory(t, 0)) throwFormat(path, "directory 0", {}, "cannot read first TIFF directory (" + takeTiffError() + ")");
  return static_cast<int>(n);
}

bool naturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

struct StackLayout {
  int pages = 0;
  bool contiguous = false;   ///< ImageJ "big stack": one IFD, pixels of all pages back to back
  std::uint64_t offset = 0;  ///< file offset of the first page's pixels (contiguous only)
};

/// Page count and layout. ImageJ writes stacks over 4 GiB as a single IFD whose description says
/// images=N, with the N pages' pixels stored contiguously; a description stating more pages than the
/// file holds otherwise means a truncated stack.
StackLayout stackLayout(TIFF* t, const std::string& path, int ifdPages, const PageInfo& p0, std::uint64_t fileBytes) {
  StackLayout l;
  l.pages = ifdPages;
  if (!TIFFSetDirectory(t, 0)) throwFormat(path, "directory 0", {}, "cannot read first TIFF directory");
  auto keys = descriptionKeys(t);
  if (!keys.count("images")) return l;
  long stated = std::atol(keys["images"].c_str());
  if (stated <= 0 || stated == ifdPages) return l;
  const std::uint64_t pageBytes = static_cast<std::uint64_t>(p0.width) * p0.height * voxelTypeSize(p0.type);
  if (ifdPages == 1 && stated > 1 && stated <= 0x7fffffffL && p0.compression == COMPRESSION_NONE && !p0.tiled) {
    std::uint32_t n = TIFFNumberOfStrips(t);
    int err = 0;
    std::uint64_t off0 = TIFFGetStrileOffsetWithErr(t, 0, &err), end = off0;
    bool contiguous = !err;
    for (std::uint32_t s = 0; s < n && contiguous; ++s) {
      std::uint64_t off = TIFFGetStrileOffsetWithErr(t, s, &err);
      std::uint64_t cnt = TIFFGetStrileByteCountWithErr(t, s, &err);
      contiguous = !err && off == end;
      end = off + cnt;
    }
    if (contiguous && end - off0 >= pageBytes) {
      std::uint64_t need = off0 + pageBytes * static_cast<std::uint64_t>(stated);
      if (fileBytes < need)
        throwFormat(path, "data", fmt::format("{} bytes", fileBytes), "truncated ImageJ stack",
                    fmt::format("{} bytes for {} pages of {}x{} {}", need, stated, p0.width, p0.height, voxelTypeName(p0.type)));
      l.pages = static_cast<int>(stated);
      l.contiguous = true;
      l.offset = off0;
      return l;
    }
  }
  throwFormat(path, "pages", std::to_string(ifdPages), "truncated TIFF stack: fewer pages than the description states",
              fmt::format("{} pages (ImageDescription images={})", stated, stated));
}

}  // namespace

VolumeInfo probeTiff(const std::string& path) {
  TiffPtr t = openTiff(path);
  int pages = countPages(t.get(), path);
  PageInfo p = pageInfo(t.get(), path, 0);
  pages = stackLayout(t.get(), path, pages, p, bytesOf(path)).pages;
  VolumeInfo info;
  info.format = "tiff";
  info.dims = Vec3i(static_cast<int>(p.width), static_cast<int>(p.height), pages);
  info.type = p.type;
  geometryFromTags(t.get(), info);
  if (p.width == 0 || p.height == 0 || p.width > 0x7fffffffu || p.height > 0x7fffffffu)
    throwFormat(path, "ImageWidth/ImageLength", fmt::format("{}x{}", p.width, p.height), "invalid TIFF image size");
  return info;
}

void readTiff(const std::string& path, std::uint64_t maxBytes, const SinkFactory& start) {
  TiffPtr t = openTiff(path);
  const std::uint64_t fileBytes = bytesOf(path);
  int pages = countPages(t.get(), path);
  PageInfo p0 = pageInfo(t.get(), path, 0);
  StackLayout layout = stackLayout(t.get(), path, pages, p0, fileBytes);
  checkDims(path, p0.width, p0.height, layout.pages, voxelTypeSize(p0.type), maxBytes);
  VolumeInfo info;
  info.format = "tiff";
  info.dims = Vec3i(static_cast<int>(p0.width), static_cast<int>(p0.height), layout.pages);
  info.type = p0.type;
  geometryFromTags(t.get(), info);
  const std::size_t ts = voxelTypeSize(p0.type);
  const std::size_t pageBytes = static_cast<std::size_t>(p0.width) * p0.height * ts;
  if (layout.contiguous) {
    VoxelSink sink = start(info);
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
    if (!f) throwIo(path, "cannot open for reading");
    if (::fseeko(f.get(), static_cast<off_t>(layout.offset), SEEK_SET) != 0) throwIo(path, "cannot seek to the pixels");
    const std::uint64_t total = static_cast<std::uint64_t>(pageBytes) * static_cast<std::uint64_t>(layout.pages);
    std::vector<unsigned char> buf(static_cast<std::size_t>(std::min<std::uint64_t>(total, kStreamChunk)));
    const bool swap = TIFFIsByteSwapped(t.get()) && ts > 1;
    for (std::uint64_t done = 0; done < total;) {
      std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(total - done, buf.size()));
      if (std::fread(buf.data(), 1, n, f.get()) != n)
        throwFormat(path, "data", {}, "truncated ImageJ stack", fmt::format("{} bytes at offset {}", total, layout.offset));
      if (swap)
        for (std::size_t i = 0; i + ts <= n; i += ts) std::reverse(buf.begin() + i, buf.begin() + i + ts);
      sink(buf.data(), n, done);
      done += n;
    }
    return;
  }
  // validate every page before allocating the volume; directories are visited in order
  // (TIFFSetDirectory(z) would re-walk the chain: O(pages^2))
  for (int z = 0; z < pages; ++z) {
    if (!(z == 0 ? TIFFSetDirectory(t.get(), 0) : TIFFReadDirectory(t.get())))
      throwFormat(path, fmt::format("page {}", z), {}, "cannot read TIFF directory (" + takeTiffError() + ")");
    PageInfo p = pageInfo(t.get(), path, z);
    if (p.width != p0.width || p.height != p0.height || p.type != p0.type)
      throwFormat(path, fmt::format("page {}", z), fmt::format("{}x{} {}", p.width, p.height, voxelTypeName(p.type)),
                  "pages differ in size or type",
                  fmt::format("{}x{} {} like page 0", p0.width, p0.height, voxelTypeName(p0.type)));
    checkStrips(t.get(), path, z, p, fileBytes);
  }
  VoxelSink sink = start(info);
  std::vector<unsigned char> page(pageBytes);
  for (int z = 0; z < pages; ++z) {
    if (!(z == 0 ? TIFFSetDirectory(t.get(), 0) : TIFFReadDirectory(t.get())))
      throwFormat(path, fmt::format("page {}", z), {}, "cannot read TIFF directory (" + takeTiffError() + ")");
    PageInfo p = pageInfo(t.get(), path, z);  // strip/tile layout may differ between pages
    readPage(t.get(), path, z, p, page.data());
    sink(page.data(), pageBytes, static_cast<std::uint64_t>(pageBytes) * static_cast<std::uint64_t>(z));
  }
}

std::vector<std::string> listTiffSlices(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throwIo(dir, "folder does not exist");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    std::string n = e.path().filename().string();
    if (n.empty() || n[0] == '.') continue;
    std::string ext = lowerExtension(n);
    if (ext == ".tif" || ext == ".tiff") names.push_back(n);
  }
  if (ec) throwIo(dir, "cannot list folder: " + ec.message());
  if (names.empty()) throwFormat(dir, "slices", "0 files", "folder holds no .tif/.tiff slices", "one 2-D TIFF per z");
  std::sort(names.begin(), names.end(), naturalLess);
  std::vector<std::string> out;
  for (auto& n : names) out.push_back((fs::path(dir) / n).string());
  return out;
}

VolumeInfo probeTiffSlices(const std::string& dir) {
  auto files = listTiffSlices(dir);
  VolumeInfo info = probeTiff(files.front());
  if (info.dims.z() != 1)
    throwFormat(files.front(), "pages", std::to_string(info.dims.z()), "a slice folder must hold single-page TIFFs", "1 page");
  info.format = "tiff-slices";
  info.dims.z() = static_cast<int>(files.size());
  return info;
}

void readTiffSlices(const std::string& dir, std::uint64_t maxBytes, const SinkFactory& start) {
  auto files = listTiffSlices(dir);
  VolumeInfo first = probeTiff(files.front());
  checkDims(dir, first.dims.x(), first.dims.y(), static_cast<std::int64_t>(files.size()), voxelTypeSize(first.type), maxBytes);
  for (const auto& f : files) {
    VolumeInfo i = probeTiff(f);
    if (i.dims.z() != 1)
      throwFormat(f, "pages", std::to_string(i.dims.z()), "a slice folder must hold single-page TIFFs", "1 page");
    if (i.dims.x() != first.dims.x() || i.dims.y() != first.dims.y() || i.type != first.type)
      throwFormat(f, "slice", fmt::format("{}x{} {}", i.dims.x(), i.dims.y(), voxelTypeName(i.type)),
                  "slices differ in size or type",
                  fmt::format("{}x{} {} like {}", first.dims.x(), first.dims.y(), voxelTypeName(first.type),
                              fs::path(files.front()).filename().string()));
  }
  VolumeInfo info = first;
  info.format = "tiff-slices";
  info.dims.z() = static_cast<int>(files.size());
  VoxelSink sink = start(info);
  const std::size_t pageBytes = static_cast<std::size_t>(first.dims.x()) * first.dims.y() * voxelTypeSize(first.type);
  std::vector<unsigned char> page(pageBytes);
  for (std::size_t z = 0; z < files.size(); ++z) {
    TiffPtr t = openTiff(files[z]);
    PageInfo p = pageInfo(t.get(), files[z], 0);
    checkStrips(t.get(), files[z], 0, p, bytesOf(files[z]));
    readPage(t.get(), files[z], 0, p, page.data());
    sink(page.data(), pageBytes, static_cast<std::uint64_t>(pageBytes) * z);
  }
}

namespace {

void setPageTags(TIFF* t, const RawView& v, int z, int pages, bool compress, const std::string& description) {
  std::uint16_t bps = static_cast<std::uint16_t>(8 * voxelTypeSize(v.type));
  std::uint16_t fmtv = v.type == VoxelType::F32 || v.type == VoxelType::F64 ? SAMPLEFORMAT_IEEEFP
                       : (v.type == VoxelType::I8 || v.type == VoxelType::I16 || v.type == VoxelType::I32)
                           ? SAMPLEFORMAT_INT
                           : SAMPLEFORMAT_UINT;
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(v.dims.x()));
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(v.dims.y()));
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, bps);
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, static_cast<std::uint16_t>(1));
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, fmtv);
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(t, TIFFTAG_COMPRESSION, compress ? COMPRESSION_ADOBE_DEFLATE : COMPRESSION_NONE);
  TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, static_cast<std::uint32_t>(v.dims.y()));
  if (pages > 1) {
    TIFFSetField(t, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
    TIFFSetField(t, TIFFTAG_PAGENUMBER, static_cast<std::uint16_t>(std::min(z, 65535)),
                 static_cast<std::uint16_t>(std::min(pages, 65535)));
  }
  // resolution in pixels per micron (ImageJ reads unit= from the description)
  TIFFSetField(t, TIFFTAG_XRESOLUTION, static_cast<float>(1e-6 / v.voxelSize.x()));
  TIFFSetField(t, TIFFTAG_YRESOLUTION, static_cast<float>(1e-6 / v.voxelSize.y()));
  TIFFSetField(t, TIFFTAG_RESOLUTIONUNIT, RESUNIT_NONE);
  if (!description.empty()) TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, description.c_str());
  TIFFSetField(t, TIFFTAG_SOFTWARE, "grainlab");
}

std::string describe(const RawView& v, int images, const Vec3& origin) {
  return fmt::format(
      "ImageJ=1.53t\nimages={}\nslices={}\nunit=micron\nspacing={:.17g}\nloop=false\n"
      "xorigin={:.17g}\nyorigin={:.17g}\nzorigin={:.17g}\n"
      "grainlab_voxel_size_m={:.17g},{:.17g},{:.17g}\ngrainlab_origin_m={:.17g},{:.17g},{:.17g}\n",
      images, images, v.voxelSize.z() / 1e-6, -origin.x() / v.voxelSize.x(), -origin.y() / v.voxelSize.y(),
      -origin.z() / v.voxelSize.z(), v.voxelSize.x(), v.voxelSize.y(), v.voxelSize.z(), origin.x(), origin.y(),
      origin.z());
}

void writePages(const std::string& finalPath, const std::string& tempPath, const RawView& v, int z0, int nz, bool compress,
                const Vec3& origin) {
  installHandlers();
  tlsTiffError.clear();
  const std::size_t pageBytes = static_cast<std::size_t>(v.dims.x()) * v.dims.y() * voxelTypeSize(v.type);
  const bool big = pageBytes * static_cast<std::size_t>(nz) > (3ull << 30);
  TIFF* raw = TIFFOpen(tempPath.c_str(), big ? "w8" : "w");
  if (!raw) throwIo(finalPath, "cannot open TIFF for writing (" + takeTiffError() + ")");
  TiffPtr t(raw);
  const unsigned char* base = static_cast<const unsigned char*>(v.data);
  for (int z = 0; z < nz; ++z) {
    setPageTags(t.get(), v, z, nz, compress, z == 0 ? describe(v, nz, origin) : std::string());
    tmsize_t n = static_cast<tmsize_t>(pageBytes);
    if (TIFFWriteEncodedStrip(t.get(), 0, const_cast<unsigned char*>(base + pageBytes * static_cast<std::size_t>(z0 + z)), n) != n)
      throwIo(finalPath, fmt::format("TIFF write failed at page {} ({})", z, takeTiffError()));
    if (!TIFFWriteDirectory(t.get())) throwIo(finalPath, fmt::format("TIFF write failed at page {} ({})", z, takeTiffError()));
  }
  TIFFClose(t.release());
  if (!tlsTiffError.empty()) throwIo(finalPath, "TIFF write failed (" + takeTiffError() + ")");
}

}  // namespace

void writeTiff(const std::string& path, const RawView& v, bool compress) {
  if (v.count() == 0) throwValue(path, "dimensions", dimsText(v.dims), "cannot write an empty volume", "nx, ny, nz >= 1");
  AtomicOutput out(path);
  writePages(path, out.tempPath(), v, 0, v.dims.z(), compress, v.origin);
  out.commit();
}

void writeTiffSlices(const std::string& dir, const RawView& v, bool compress) {
  if (v.count() == 0) throwValue(dir, "dimensions", dimsText(v.dims), "cannot write an empty volume", "nx, ny, nz >= 1");
  std::error_code ec;
  fs::path finalDir = fs::path(dir);
  if (finalDir.filename().empty()) finalDir = finalDir.parent_path();
  if (fs::exists(finalDir, ec)) throwIo(finalDir.string(), "output folder already exists (slices are never mixed into an existing folder)");
  fs::path parent = finalDir.parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec)) throwIo(finalDir.string(), "parent folder does not exist: " + parent.string());
  fs::path tmp = parent / fmt::format(".{}.tmp{}", finalDir.filename().string(), static_cast<long>(::getpid()));
  fs::remove_all(tmp, ec);
  if (!fs::create_directory(tmp, ec)) throwIo(tmp.string(), "cannot create temporary folder: " + ec.message());
  struct Cleanup {
    fs::path p;
    bool keep = false;
    ~Cleanup() {
      if (!keep) { std::error_code e; fs::remove_all(p, e); }
    }
  } cleanup{tmp};
  int digits = std::max(4, static_cast<int>(std::to_string(v.dims.z() - 1).size()));
  for (int z = 0; z < v.dims.z(); ++z) {
    std::string name = fmt::format("slice_{:0{}}.tif", z, digits);
    Vec3 o = v.origin + Vec3(0, 0, z * v.voxelSize.z());
    writePages((finalDir / name).string(), (tmp / name).string(), v, z, 1, compress, o);
  }
  fs::rename(tmp, finalDir, ec);
  if (ec) throwIo(finalDir.string(), "cannot rename temporary folder into place: " + ec.message());
  cleanup.keep = true;
}

}  // namespace grainlab::io::detail
