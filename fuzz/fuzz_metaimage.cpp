// libFuzzer target: MetaImage headers (.mhd) with a fixed 4 KiB data file beside them
// (ElementDataFile = data.raw), and .mha files with attached voxels (ElementDataFile = LOCAL).
#include "volume_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool once = [] {
    grainlab::fuzz::writeText("data.raw", std::string(4096, '\x01'));
    return true;
  }();
  (void)once;
  grainlab::fuzz::fuzzVolume(grainlab::fuzz::writeInput("fuzz.mhd", data, size));
  return grainlab::fuzz::fuzzVolume(grainlab::fuzz::writeInput("fuzz.mha", data, size));
}
