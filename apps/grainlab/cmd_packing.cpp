#include "commands.h"

namespace grainlab::cli {
void registerPacking(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
