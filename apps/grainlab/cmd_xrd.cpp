#include "commands.h"

namespace grainlab::cli {
void registerXrd(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
