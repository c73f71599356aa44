// libFuzzer target: the model file as `grainlab diagnose` reads it (diagnose/model_file.h parseModelToml).
#include "fuzz_common.h"
#include "grainlab/diagnose/model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  return grainlab::fuzz::guarded([&] { (void)grainlab::diagnose::parseModelToml(text, "fuzz.toml"); });
}
