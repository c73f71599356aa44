// libFuzzer target: NRRD files (attached header, raw or gzip voxels).
#include "volume_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return grainlab::fuzz::fuzzVolume(grainlab::fuzz::writeInput("fuzz.nrrd", data, size));
}
