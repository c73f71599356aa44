#include "commands.h"

namespace grainlab::cli {
void registerDem(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
