#include "commands.h"

namespace grainlab::cli {
void registerFusion(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
