// libFuzzer target: ImageD11 text files (.par, .flt, .gve, .ubi, .map; xrd/formats.h). The first
// input byte picks the reader; a .par that parses is also turned into a detector.
#include "fuzz_common.h"
#include "grainlab/xrd/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  namespace x = grainlab::xrd;
  const int which = data[0] % 6;
  static const char* names[] = {"fuzz.par", "fuzz.flt", "fuzz.gve", "fuzz.ubi", "fuzz.map", "fuzz_peaks.csv"};
  const std::string path = grainlab::fuzz::writeInput(names[which], data + 1, size - 1);
  return grainlab::fuzz::guarded([&] {
    switch (which) {
      case 0: {
        x::ParFile p = x::readPar(path);
        (void)p.numberOr("distance", 0);
        grainlab::fuzz::guarded([&] { (void)x::detectorFromImageD11Par(p, 2048, 2048); });
        break;
      }
      case 1: (void)x::readFlt(path); break;
      case 2: (void)x::readGve(path); break;
      case 3:
      case 4: (void)x::readUbi(path); break;
      default: (void)x::readPeaksCsv(path); break;
    }
  });
}
