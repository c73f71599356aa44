/// @file volume_fuzz.h
/// @brief Shared body of the voxel-format fuzz targets: probe the header, then read the voxels as
/// grey values and as labels, all under the kMaxBytes (4 MiB) limit.
#pragma once
#include "fuzz_common.h"
#include "grainlab/io/volume_io.h"

namespace grainlab::fuzz {
inline int fuzzVolume(const std::string& path, io::VolumeReadOptions o = {}) {
  o.maxBytes = kMaxBytes;
  guarded([&] { (void)io::probeVolume(path, o); });
  guarded([&] { (void)io::readVolumeF(path, o); });
  guarded([&] { (void)io::readLabels(path, o); });
  return 0;
}
}  // namespace grainlab::fuzz
