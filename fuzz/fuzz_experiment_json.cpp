// libFuzzer target: experiment.json of a grainlab-experiment/1 bundle (dem/experiment.h readExperiment),
// with a fixed valid load.csv and scan_000.csv beside it; the input is the manifest.
#include "fuzz_common.h"
#include "grainlab/dem/experiment.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  static const fs::path dir = [] {
    fs::path d = grainlab::fuzz::scratch() / "bundle";
    fs::create_directories(d);
    grainlab::fuzz::writeText("bundle/load.csv", "axial_strain,axial_stress\n0,0\n0.01,1000\n0.02,2000\n");
    grainlab::fuzz::writeText("bundle/scan_000.csv", "id,x,y,z,radius\n1,0,0,0.0005,0.0004\n2,0.0009,0,0.0005,0.0004\n");
    grainlab::fuzz::writeText("bundle/scan_001.csv", "id,x,y,z,radius\n1,0,0,0.0005,0.0004\n");
    return d;
  }();
  grainlab::fuzz::writeInput("bundle/experiment.json", data, size);
  return grainlab::fuzz::guarded([&] { (void)grainlab::dem::readExperiment(dir.string()); });
}
