// grainlab — command-line entry point. Errors become one clear line on stderr and the exit code
// of their class (docs/errors.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <fmt/format.h>
#include <new>
#include <regex>
#include <cstdlib>
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>  // mallopt
#endif

#include "commands.h"
#include "grainlab/core/error.h"
#include "grainlab/core/progress.h"
#include "grainlab/core/provenance.h"

namespace grainlab::cli {
GlobalOptions& globals() {
  static GlobalOptions g;
  return g;
}
}  // namespace grainlab::cli

namespace {
/// OpenMP threads that busy-wait at barriers (libgomp's default) steal the core the working thread
/// needs as soon as anything else runs on the machine: on the 2-core box, 2 DEM threads fell from
/// 1.2e7 to 4e5 sphere-steps/s with one other job running (bench/RESULTS.md). libgomp reads
/// OMP_WAIT_POLICY once, when it is loaded, so grainlab re-executes itself with PASSIVE (threads
/// sleep at barriers) unless the user chose a policy. If the re-exec fails, it runs on as it is.
void preferPassiveOpenMpWait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  if (::setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
  ::execv("/proc/self/exe", argv);
}
}  // namespace

int main(int argc, char** argv) {
  using namespace grainlab;
  preferPassiveOpenMpWait(argv);
#if defined(__GLIBC__)
  // Blocks of 1 MiB and more always come from mmap and go back to the system when freed. Without this,
  // glibc raises its mmap threshold after the first large free (up to 32 MiB), so the DEM's pair list
  // and contact histories, re-allocated a few times as a packing densifies, are then served from the
  // heap and every outgrown copy stays resident: the 50k shared benchmark grew 24 MB (480 B/sphere)
  // over 20,000 steps that way (docs/performance.md, "Memory").
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
  Provenance::setCommandLine(argc, argv);
  CLI::App app{"grainlab: particle-level mechanics of granular materials (CT imaging, agglomerates, bonded DEM, 3DXRD)",
               "grainlab"};
  app.set_version_flag("--version", std::string("grainlab ") + version());
  app.require_subcommand(1);
  auto& g = cli::globals();
  // the process-wide verbosity (progress.h) follows the flags, before any subcommand callback runs
  // (each() runs when the flag is given, before the variable is assigned)
  app.add_flag("-q,--quiet", g.quiet, "no progress display")->each([](const std::string&) { setVerbosity(Verbosity::Quiet); });
  app.add_flag("-v,--verbose", g.verbose, "more detail on stderr")->each([](const std::string&) {
    if (verbosity() != Verbosity::Quiet) setVerbosity(Verbosity::Verbose);
  });
  app.add_option("--max-memory", g.maxMemoryGiB, "refuse inputs needing more memory than this (GiB)")
      ->check(CLI::PositiveNumber);

  // CLI11's PositiveNumber / NonNegativeNumber validators print their upper bound, DBL_MAX, as a
  // 309-digit number: say "a number >= X" instead, so every usage error stays one readable line
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    static const std::regex unbounded(R"(Value (\S+) not in range (\S+) to [0-9]{30,}(\.[0-9]*)?)");
    return std::regex_replace(CLI::FailureMessage::simple(a, e), unbounded, "value $1 is out of range: expected a number >= $2");
  });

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
