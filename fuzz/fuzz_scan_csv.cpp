// libFuzzer target: scan_NNN.csv grain tables of a bundle (dem/experiment.h readScan).
#include "fuzz_common.h"
#include "grainlab/dem/experiment.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = grainlab::fuzz::writeInput("scan_000.csv", data, size);
  return grainlab::fuzz::guarded([&] { (void)grainlab::dem::readScan(path); });
}
