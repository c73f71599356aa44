#include "commands.h"

namespace grainlab::cli {
void registerIo(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
