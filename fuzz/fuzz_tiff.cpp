// libFuzzer target: multi-page TIFF (libtiff through io/tiff_io.cpp: page layout, strips/tiles, types).
#include "volume_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return grainlab::fuzz::fuzzVolume(grainlab::fuzz::writeInput("fuzz.tif", data, size));
}
