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

}  // namespace grainlab::io
