// libFuzzer target: grainlab-model/1 TOML files (dem/model.h parseModel, the parser of --model).
#include "fuzz_common.h"
#include "grainlab/dem/model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  return grainlab::fuzz::guarded([&] {
    grainlab::dem::Model m = grainlab::dem::parseModel(text, "fuzz.toml");
    // a model that parsed must print and re-parse
    (void)grainlab::dem::parseModel(grainlab::dem::formatModel(m), "fuzz-roundtrip.toml");
  });
}
