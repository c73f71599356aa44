// libFuzzer target: the strict CSV reader of core (csv.h) every table input goes through.
#include "fuzz_common.h"
#include "grainlab/core/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  return grainlab::fuzz::guarded([&] {
    grainlab::Table t = grainlab::parseCsv(text, "fuzz.csv");
    t.requireFinite("fuzz.csv");
    if (t.cols() > 0) (void)t.col(std::size_t{0});
    (void)grainlab::formatCsv(t);
  });
}
