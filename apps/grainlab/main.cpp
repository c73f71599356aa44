// grainlab — command-line entry point. Errors become one clear line on stderr and the exit code
// of their class (docs/errors.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <fmt/format.h>
#include <new>

#include "commands.h"
#include "grainlab/core/error.h"
#include "grainlab/core/provenance.h"

namespace grainlab::cli {
GlobalOptions& globals() {
  static GlobalOptions g;
  return g;
}
}  // namespace grainlab::cli

int main(int argc, char** argv) {
  using namespace grainlab;
  Provenance::setCommandLine(argc, argv);
  CLI::App app{"grainlab: particle-level mechanics of granular materials (CT imaging, agglomerates, bonded DEM, 3DXRD)",
               "grainlab"};
  app.set_version_flag("--version", std::string("grainlab ") + version());
  app.require_subcommand(1);
  auto& g = cli::globals();
  app.add_flag("-q,--quiet", g.quiet, "no progress display");
  app.add_flag("-v,--verbose", g.verbose, "more detail on stderr");
  app.add_option("--max-memory", g.maxMemoryGiB, "refuse inputs needing more memory than this (GiB)")
      ->check(CLI::PositiveNumber);

  cli::registerDemo(app);
  cli::registerIo(app);
  cli::registerImaging(app);
  cli::registerPacking(app);
  cli::registerDem(app);
  cli::registerBench(app);
  cli::registerXrd(app);
  cli::registerFusion(app);
  cli::registerDiagnose(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : static_cast<int>(ErrorKind::Usage);
  } catch (const Error& e) {
    std::fprintf(stderr, "grainlab: %s\n", e.what());
    return e.exitCode();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "grainlab: resource error: out of memory (try a smaller input or --max-memory)\n");
    return static_cast<int>(ErrorKind::Resource);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grainlab: internal error: %s\n", e.what());
    return static_cast<int>(ErrorKind::Internal);
  }
  return 0;
}
