#include "commands.h"

namespace grainlab::cli {
void registerDiagnose(CLI::App& /*app*/) {}
}  // namespace grainlab::cli
