/// @file io_detail.h
/// @brief Internal helpers shared by the grainlab::io readers and writers (not installed, not public).
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "grainlab/io/volume_io.h"

namespace grainlab::io::detail {

/// Receives voxel bytes in file order, converted to host byte order: `n` bytes starting at byte
/// `offset` of the volume (chunks hold whole voxels). Readers stream through it so that a volume is
/// never held twice (file type and output type) in memory.
using VoxelSink = std::function<void(const unsigned char* bytes, std::size_t n, std::uint64_t offset)>;
/// Called once with the validated header, before any voxel is delivered; returns the sink.
using SinkFactory = std::function<VoxelSink(const VolumeInfo&)>;
/// Size of the chunks readers stream (a multiple of every voxel size).
inline constexpr std::size_t kStreamChunk = 16u << 20;

/// A read-only view of typed voxels to be written.
struct RawView {
  const void* data = nullptr;
  VoxelType type = VoxelType::F32;
  Vec3i dims = Vec3i::Zero();
  Vec3 voxelSize = Vec3::Ones();
  Vec3 origin = Vec3::Zero();
  std::size_t count() const {
    return static_cast<std::size_t>(dims.x()) * static_cast<std::size_t>(dims.y()) * static_cast<std::size_t>(dims.z());
  }
  std::size_t bytes() const { return count() * voxelTypeSize(type); }
};

template <typename T> constexpr VoxelType voxelTypeOf();
template <> constexpr VoxelType voxelTypeOf<std::uint8_t>() { return VoxelType::U8; }
template <> constexpr VoxelType voxelTypeOf<std::int8_t>() { return VoxelType::I8; }
template <> constexpr VoxelType voxelTypeOf<std::uint16_t>() { return VoxelType::U16; }
template <> constexpr VoxelType voxelTypeOf<std::int16_t>() { return VoxelType::I16; }
template <> constexpr VoxelType voxelTypeOf<std::uint32_t>() { return VoxelType::U32; }
template <> constexpr VoxelType voxelTypeOf<std::int32_t>() { return VoxelType::I32; }
template <> constexpr VoxelType voxelTypeOf<float>() { return VoxelType::F32; }
template <> constexpr VoxelType voxelTypeOf<double>() { return VoxelType::F64; }

template <typename T>
RawView viewOf(const Volume<T>& v) {
  return RawView{v.data(), voxelTypeOf<T>(), v.dims(), v.voxelSize3(), v.origin()};
}

bool isIntegerType(VoxelType t);
std::string dimsText(const Vec3i& d);
std::string lowerExtension(const std::string& path);
/// Resource error if dims x bytesPerVoxel > maxBytes; Format error for non-positive dims.
void checkDims(const std::string& file, std::int64_t nx, std::int64_t ny, std::int64_t nz, std::size_t bytesPerVoxel,
               std::uint64_t maxBytes);

// TIFF (tiff_io.cpp)
VolumeInfo probeTiff(const std::string& path);
void readTiff(const std::string& path, std::uint64_t maxBytes, const SinkFactory& start);
VolumeInfo probeTiffSlices(const std::string& dir);
void readTiffSlices(const std::string& dir, std::uint64_t maxBytes, const SinkFactory& start);
std::vector<std::string> listTiffSlices(const std::string& dir);
void writeTiff(const std::string& path, const RawView& v, bool compress);
void writeTiffSlices(const std::string& dir, const RawView& v, bool compress);

// HDF5 (hdf5.cpp)
VolumeInfo probeH5(const std::string& path, const std::string& dataset);
/// Resolves the dataset name: `requested` if given, else the first of `defaults` present, else the only
/// 3-D dataset in the file.
std::string resolveH5Dataset(const std::string& path, const std::string& requested, const std::vector<std::string>& defaults);
void writeH5Volume(const std::string& path, const RawView& v, const std::string& dataset, int compressionLevel);

// OpenVDB (vdb.cpp)
VolumeInfo probeVdb(const std::string& path, const std::string& gridName);
Volume<float> readVdbF(const std::string& path, const std::string& gridName, std::uint64_t maxBytes);
LabelVolume readVdbLabels(const std::string& path, const std::string& gridName, std::uint64_t maxBytes);
void writeVdb(const std::string& path, const Volume<float>& v);
void writeVdb(const std::string& path, const LabelVolume& v);

}  // namespace grainlab::io::detail
