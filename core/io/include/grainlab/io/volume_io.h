/// @file volume_io.h
/// @brief Voxel volumes in the formats beamlines and tools deliver: multi-page TIFF and folders of
/// 2-D TIFF slices, NRRD (raw or gzip; .nrrd attached or .nhdr detached), MetaImage (.mhd + raw),
/// raw + explicit header options, HDF5 (grainlab layout or a named dataset), OpenVDB (.vdb), VTK .vti
/// (write only). Every reader validates dimensions, voxel type and byte counts against the file
/// before allocating (and against VolumeReadOptions::maxBytes).
#pragma once
#include <cstdint>
#include <optional>
#include <string>

#include "grainlab/core/volume.h"

namespace grainlab::io {

enum class VoxelType { U8, I8, U16, I16, U32, I32, F32, F64 };
const char* voxelTypeName(VoxelType t);
std::size_t voxelTypeSize(VoxelType t);
/// Parses "u8", "uint8", "i8", "u16", "uint16", "i16", "u32", "i32", "int32", "f32", "float", "f64", "double".
/// Throws a Value error naming `field` otherwise.
VoxelType parseVoxelType(const std::string& text, const std::string& field = "type");

/// Default HDF5 dataset names of the grainlab layout (see docs/io.md).
inline constexpr const char* kH5GreyDataset = "/volume";
inline constexpr const char* kH5LabelDataset = "/labels";
inline constexpr const char* kH5MaskDataset = "/mask";

struct VolumeInfo {
  std::string format;  ///< "tiff", "tiff-slices", "nrrd", "mhd", "raw", "hdf5", "vdb"
  Vec3i dims = Vec3i::Zero();
  Vec3 voxelSize = Vec3::Ones();  ///< m (1 when the file states none)
  bool voxelSizeKnown = false;
  Vec3 origin = Vec3::Zero();
  VoxelType type = VoxelType::F32;
};

struct VolumeReadOptions {
  std::uint64_t maxBytes = kDefaultMaxVolumeBytes;  ///< refuse volumes needing more (Resource error)
  std::optional<double> voxelSize;                  ///< m; overrides / supplies the file's voxel size
  std::string dataset;                              ///< HDF5 dataset path ("" = grainlab default)
  /// For headerless .raw files: dims, type and little-endian are required here.
  std::optional<Vec3i> rawDims;
  std::optional<VoxelType> rawType;
  std::uint64_t rawHeaderBytes = 0;
  bool rawBigEndian = false;
};

/// Reads only the header; throws Io/Format errors naming the file and the header field.
VolumeInfo probeVolume(const std::string& path, const VolumeReadOptions& options = {});
/// Reads any supported grey volume converted to float (values unscaled).
Volume<float> readVolumeF(const std::string& path, const VolumeReadOptions& options = {});
/// Reads an integer label volume (HDF5 /labels, NRRD/MHD/raw/TIFF with integer voxels).
LabelVolume readLabels(const std::string& path, const VolumeReadOptions& options = {});

/// Writers chosen by extension: .h5/.hdf5, .nrrd, .nhdr, .mhd, .tif/.tiff (multi-page), .vdb, .vti.
/// All atomic. Labels are written as int32 (uint16 in TIFF when they fit).
void writeVolume(const std::string& path, const Volume<float>& v);
void writeVolume(const std::string& path, const LabelVolume& v);
void writeVolume(const std::string& path, const Volume<std::uint8_t>& v);

/// Options of the writers (all optional).
struct VolumeWriteOptions {
  /// Compress the voxel data: gzip for .nrrd/.nhdr, zlib for .mhd, deflate for .h5 and .tif.
  bool compress = false;
  int compressionLevel = 1;  ///< 1 (fast) .. 9 (small)
  std::string dataset;       ///< HDF5 dataset ("" = /volume, /labels or /mask by voxel type)
};
void writeVolume(const std::string& path, const Volume<float>& v, const VolumeWriteOptions& options);
void writeVolume(const std::string& path, const LabelVolume& v, const VolumeWriteOptions& options);
void writeVolume(const std::string& path, const Volume<std::uint8_t>& v, const VolumeWriteOptions& options);
void writeVolume(const std::string& path, const Volume<std::uint16_t>& v, const VolumeWriteOptions& options = {});

/// A folder of 2-D TIFF slices named <prefix>0000.tif ... (one per z); the folder is created next to
/// its final place and renamed into it, so a failed write leaves nothing. The folder must not exist.
void writeTiffSlices(const std::string& dir, const Volume<float>& v, bool compress = false);
void writeTiffSlices(const std::string& dir, const Volume<std::uint16_t>& v, bool compress = false);
void writeTiffSlices(const std::string& dir, const Volume<std::uint8_t>& v, bool compress = false);

/// Throws a Value error naming `file` and the first NaN/Inf voxel (i, j, k) of a grey volume.
/// Readers accept NaN (some reconstructions mark masked voxels so); call this where it is not allowed.
void requireFiniteVolume(const Volume<float>& v, const std::string& file);

}  // namespace grainlab::io
