#include "commands.h"

namespace grainlab::cli {
void registerBench(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
