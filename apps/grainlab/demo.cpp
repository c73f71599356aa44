#include "demo.h"

#include "grainlab/core/error.h"

namespace grainlab::cli {
// Replaced by the real pipeline once imaging/packing/dem land (lead engineer).
void runDemo(const DemoOptions&) { throw Error(ErrorKind::Internal, "demo pipeline not assembled yet"); }
}  // namespace grainlab::cli
