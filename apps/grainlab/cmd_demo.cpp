#include "commands.h"

namespace grainlab::cli {
void registerDemo(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
