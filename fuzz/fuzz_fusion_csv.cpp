// libFuzzer target: the fusion inputs (fusion/fusion_io.h): CT grain tables, diffraction grain lists,
// grains with stresses, contacts (checked against the grain count) and boundary loads. The first input
// byte picks the reader.
#include "fuzz_common.h"
#include "grainlab/fusion/fusion_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  namespace f = grainlab::fusion;
  const int which = data[0] % 5;
  const std::string path = grainlab::fuzz::writeInput("fuzz_fusion.csv", data + 1, size - 1);
  return grainlab::fuzz::guarded([&] {
    switch (which) {
      case 0: (void)f::readCtGrainsCsv(path); break;
      case 1: (void)f::readXrdGrainsCsv(path); break;
      case 2: (void)f::readForceGrainsCsv(path); break;
      case 3: (void)f::readContactsCsv(path, 8); break;
      default: (void)f::readLoadsCsv(path); break;
    }
  });
}
