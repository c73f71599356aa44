// libFuzzer target: headerless raw volumes and their "header" (--raw-dims/--raw-type/--raw-header-bytes/
// --raw-big-endian): the first 6 input bytes choose the options, the rest is the file.
#include "volume_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 6) return 0;
  using grainlab::io::VoxelType;
  static const VoxelType types[] = {VoxelType::U8,  VoxelType::I8,  VoxelType::U16, VoxelType::I16,
                                    VoxelType::U32, VoxelType::I32, VoxelType::F32, VoxelType::F64};
  grainlab::io::VolumeReadOptions o;
  // dimensions may be zero or large (x up to 255*64): the reader must refuse, not allocate
  o.rawDims = grainlab::Vec3i(int(data[0]) * (data[3] & 0x40 ? 64 : 1), int(data[1]), int(data[2]));
  o.rawType = types[data[3] & 7];
  o.rawBigEndian = (data[3] & 8) != 0;
  o.rawHeaderBytes = data[4] | ((data[5] & 0x0f) << 8);
  if (data[5] & 0x80) o.voxelSize = (data[5] & 0x40) ? -1.0 : 1e-6;
  return grainlab::fuzz::fuzzVolume(grainlab::fuzz::writeInput("fuzz.raw", data + 6, size - 6), o);
}
