#include "commands.h"

namespace grainlab::cli {
void registerImaging(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
