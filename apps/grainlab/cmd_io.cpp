// `grainlab convert` and `grainlab info`: voxel volumes between formats, and what a volume file holds.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <limits>
#include <memory>
#include <sstream>

#include "commands.h"
#include "grainlab/core/provenance.h"
#include "grainlab/core/units.h"
#include "grainlab/io/volume_io.h"

namespace grainlab::cli {
namespace {

struct ReadArgs {
  std::string voxelSize;  // text with unit, default um
  std::string rawDims;    // "X,Y,Z"
  std::string rawType;
  std::uint64_t rawHeaderBytes = 0;
  bool rawBigEndian = false;
  std::string dataset;
};

void addReadOptions(CLI::App* c, ReadArgs& a) {
  c->add_option("--voxel-size", a.voxelSize,
                "voxel size, overriding or supplying the file's (number in um, or with a unit: 6.5um, 0.0065mm)");
  c->add_option("--raw-dims", a.rawDims, "headerless .raw input: dimensions X,Y,Z (x fastest)");
  c->add_option("--raw-type", a.rawType, "headerless .raw input: voxel type u8|i8|u16|i16|u32|i32|f32|f64");
  c->add_option("--raw-header-bytes", a.rawHeaderBytes, "headerless .raw input: bytes to skip before the voxels");
  c->add_flag("--raw-big-endian", a.rawBigEndian, "headerless .raw input: big-endian voxels (default little)");
  c->add_option("--dataset", a.dataset, "HDF5 dataset / VDB grid name to read (default: grainlab layout)");
}

io::VolumeReadOptions readOptions(const ReadArgs& a) {
  io::VolumeReadOptions o;
  o.maxBytes = static_cast<std::uint64_t>(globals().maxMemoryGiB * double(1ull << 30));
  if (!a.voxelSize.empty()) o.voxelSize = units::parseQuantity(a.voxelSize, units::um, "--voxel-size");
  if (o.voxelSize && !(*o.voxelSize > 0))
    throwValue({}, "--voxel-size", a.voxelSize, "voxel size must be positive", "> 0");
  if (!a.rawDims.empty()) {
    std::vector<int> d;
    std::stringstream ss(a.rawDims);
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      long v = std::strtol(item.c_str(), &end, 10);
      if (item.empty() || *end != '\0' || v <= 0 || v > std::numeric_limits<int>::max())
        throw Error(Error::Info{ErrorKind::Usage, {}, "--raw-dims", a.rawDims, "malformed dimensions", "X,Y,Z positive integers"});
      d.push_back(static_cast<int>(v));
    }
    if (d.size() != 3)
      throw Error(Error::Info{ErrorKind::Usage, {}, "--raw-dims", a.rawDims, "need three dimensions", "X,Y,Z"});
    o.rawDims = Vec3i(d[0], d[1], d[2]);
  }
  if (!a.rawType.empty()) o.rawType = io::parseVoxelType(a.rawType, "--raw-type");
  o.rawHeaderBytes = a.rawHeaderBytes;
  o.rawBigEndian = a.rawBigEndian;
  o.dataset = a.dataset;
  return o;
}

std::string lengthText(double m) { return fmt::format("{:.6g} um", m / units::um); }

template <typename T, typename S>
Volume<T> castVolume(const Volume<S>& s, const std::string& file) {
  Volume<T> t = s.template like<T>();
  const double lo = static_cast<double>(std::numeric_limits<T>::lowest()), hi = static_cast<double>(std::numeric_limits<T>::max());
  for (std::size_t n = 0; n < s.size(); ++n) {
    double x = static_cast<double>(s[n]);
    if constexpr (std::is_integral_v<T>) {
      if (!std::isfinite(x) || x < lo || x > hi) {
        std::size_t nx = static_cast<std::size_t>(s.nx()), ny = static_cast<std::size_t>(s.ny());
        throwValue(file, fmt::format("voxel ({}, {}, {})", n % nx, (n / nx) % ny, n / (nx * ny)), fmt::format("{}", x),
                   "value does not fit the output type", fmt::format("values in [{}, {}]", lo, hi));
      }
      t[n] = static_cast<T>(std::lround(x));
    } else {
      t[n] = static_cast<T>(x);
    }
  }
  return t;
}

struct ConvertArgs {
  std::string in, out, toType;
  bool compress = false;
  std::string outDataset;
  ReadArgs read;
};

void runConvert(const ConvertArgs& a) {
  io::VolumeReadOptions ro = readOptions(a.read);
  io::VolumeInfo info = io::probeVolume(a.in, ro);
  // refuse a volume beyond --max-memory before hashing it for the provenance (a 2 GiB file takes
  // seconds to hash; the readers below would refuse it anyway)
  checkVolumeSize(info.dims.x(), info.dims.y(), info.dims.z(), sizeof(float) /* labels: int32, grey: float */,
                  ro.maxBytes, a.in);
  if (std::filesystem::is_regular_file(a.in)) Provenance::addInput(a.in);
  io::VolumeWriteOptions wo;
  wo.compress = a.compress;
  wo.dataset = a.outDataset;
  bool slices = !a.out.empty() && (a.out.back() == '/' || std::filesystem::path(a.out).extension().empty());
  // the output keeps the input's voxel type class unless --type asks otherwise
  std::string type = a.toType;
  if (type.empty()) {
    switch (info.type) {
      case io::VoxelType::U8: type = "u8"; break;
      case io::VoxelType::U16: type = "u16"; break;
      case io::VoxelType::F32:
      case io::VoxelType::F64: type = "f32"; break;
      default: type = "i32"; break;
    }
  }
  io::VoxelType t = io::parseVoxelType(type, "--type");
  const bool integerIn = info.type != io::VoxelType::F32 && info.type != io::VoxelType::F64;
  auto write = [&](const auto& vol) {
    using V = std::decay_t<decltype(vol)>;
    if (slices) {
      if constexpr (std::is_same_v<V, LabelVolume>)
        throwValue(a.out, "--type", "i32", "TIFF slice folders hold u8, u16 or f32 voxels", "--type u8, u16 or f32");
      else
        io::writeTiffSlices(a.out, vol, a.compress);
    } else {
      io::writeVolume(a.out, vol, wo);
    }
  };
  if (integerIn) {
    LabelVolume l = io::readLabels(a.in, ro);
    if (t == io::VoxelType::U8) write(castVolume<std::uint8_t>(l, a.in));
    else if (t == io::VoxelType::U16) write(castVolume<std::uint16_t>(l, a.in));
    else if (t == io::VoxelType::I32) write(l);
    else if (t == io::VoxelType::F32) write(castVolume<float>(l, a.in));
    else throwValue({}, "--type", type, "unsupported output type", "u8, u16, i32 or f32");
  } else {
    Volume<float> f = io::readVolumeF(a.in, ro);
    if (t == io::VoxelType::U8) write(castVolume<std::uint8_t>(f, a.in));
    else if (t == io::VoxelType::U16) write(castVolume<std::uint16_t>(f, a.in));
    else if (t == io::VoxelType::I32) write(castVolume<std::int32_t>(f, a.in));
    else if (t == io::VoxelType::F32) write(f);
    else throwValue({}, "--type", type, "unsupported output type", "u8, u16, i32 or f32");
  }
  if (!globals().quiet)
    fmt::print("{} ({} {}x{}x{}) -> {} ({})\n", a.in, io::voxelTypeName(info.type), info.dims.x(), info.dims.y(), info.dims.z(),
               a.out, type);
}

struct InfoArgs {
  std::string file;
  bool headerOnly = false;
  ReadArgs read;
};

void runInfo(const InfoArgs& a) {
  io::VolumeReadOptions ro = readOptions(a.read);
  io::VolumeInfo info = io::probeVolume(a.file, ro);
  fmt::print("file:        {}\n", a.file);
  fmt::print("format:      {}\n", info.format);
  fmt::print("dimensions:  {} x {} x {} ({} voxels)\n", info.dims.x(), info.dims.y(), info.dims.z(),
             static_cast<std::uint64_t>(info.dims.x()) * info.dims.y() * info.dims.z());
  fmt::print("voxel type:  {} ({} bytes)\n", io::voxelTypeName(info.type), io::voxelTypeSize(info.type));
  fmt::print("voxel size:  {} x {} x {}{}\n", lengthText(info.voxelSize.x()), lengthText(info.voxelSize.y()),
             lengthText(info.voxelSize.z()), info.voxelSizeKnown ? "" : " (not stated in the file; give --voxel-size)");
  fmt::print("origin:      ({:.6g}, {:.6g}, {:.6g}) m\n", info.origin.x(), info.origin.y(), info.origin.z());
  if (a.headerOnly) return;
  Volume<float> v = io::readVolumeF(a.file, ro);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
  std::size_t nonFinite = 0, finite = 0, zero = 0;
  for (float x : v.values()) {
    if (!std::isfinite(x)) { ++nonFinite; continue; }
    ++finite;
    lo = std::min(lo, double(x));
    hi = std::max(hi, double(x));
    sum += x;
    zero += x == 0.0f;
  }
  if (finite) fmt::print("value range: [{:.7g}, {:.7g}], mean {:.7g}\n", lo, hi, sum / double(finite));
  else fmt::print("value range: (no finite voxels)\n");
  fmt::print("zero voxels: {}\n", zero);
  fmt::print("NaN/Inf:     {}\n", nonFinite);
}

}  // namespace

void registerIo(CLI::App& app) {
  auto conv = std::make_shared<ConvertArgs>();
  CLI::App* c = app.add_subcommand("convert", "Convert a voxel volume between formats (chosen by extension)");
  c->footer(
      "Inputs: .tif/.tiff (multi-page), a folder of 2-D TIFF slices, .nrrd/.nhdr, .mhd/.mha, .raw (with --raw-dims and\n"
      "--raw-type), .h5 (grainlab layout or --dataset), .vdb. Outputs: .nrrd, .nhdr, .mhd, .mha, .tif, .raw, .h5, .vdb,\n"
      ".vti, or a new folder of TIFF slices (OUT ending in '/' or without extension).\n"
      "The voxel type is kept (u8, u16, float; other integers as i32) unless --type is given; values that do not fit\n"
      "the output type are an error. Example: grainlab convert scan.raw scan.nrrd --raw-dims 512,512,400 --raw-type u16\n"
      "--voxel-size 6.5");
  c->add_option("IN", conv->in, "input volume (file or folder of TIFF slices)")->required();
  c->add_option("OUT", conv->out, "output volume")->required();
  c->add_option("--type", conv->toType, "output voxel type: u8|u16|i32|f32");
  c->add_flag("--compress", conv->compress, "compress the voxel data (gzip NRRD, zlib MHD, deflate HDF5/TIFF)");
  c->add_option("--out-dataset", conv->outDataset, "HDF5 output dataset name (default /volume, /labels or /mask)");
  addReadOptions(c, conv->read);
  c->callback([conv] { runConvert(*conv); });

  auto info = std::make_shared<InfoArgs>();
  CLI::App* i = app.add_subcommand("info", "Print dimensions, voxel type, voxel size, origin and value range of a volume");
  i->footer("Reads any input format of `grainlab convert`. --header-only skips reading the voxels (no value range).");
  i->add_option("FILE", info->file, "volume file or folder of TIFF slices")->required();
  i->add_flag("--header-only", info->headerOnly, "read only the header (fast; no value range)");
  addReadOptions(i, info->read);
  i->callback([info] { runInfo(*info); });
}

}  // namespace grainlab::cli
