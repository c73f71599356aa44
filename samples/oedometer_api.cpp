// Sample: grainlab's DEM through its library API.
// Reads an experiment bundle (default: the development recording ../shared/experiments/
// P1_wall_friction_public, a YADE-settled packing of ~200 grains in a cylindrical mould), runs its
// oedometer test with grainlab's baseline model twice — without and with side-wall friction — and
// prints the bottom/top platen force ratio: wall friction makes it < 1 (Janssen), as in the recording.
// Usage: sample_oedometer_api [BUNDLE_DIR] [final_strain (default 0.04)]
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "grainlab/core/error.h"
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/scenario.h"

using namespace grainlab;

int main(int argc, char** argv) {
  try {
    const std::string dir = argc > 1 ? argv[1] : std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public";
    const double strain = argc > 2 ? std::atof(argv[2]) : 0.04;
    if (!std::filesystem::exists(dir + "/experiment.json")) {
      std::printf("SKIP: no experiment bundle at %s\n", dir.c_str());
      return 77;
    }
    dem::ExperimentReadOptions ro;
    ro.loadLaterScans = false;  // only scan_000 (the initial specimen) is needed
    dem::Experiment e = dem::readExperiment(dir, ro);
    // report at 10 strains up to `strain` (the recording's own load.csv may go further)
    e.curves = Table({"axial_strain"});
    for (int i = 1; i <= 10; ++i) e.curves.addRow({strain * i / 10});
    e.scans.resize(1);
    for (double muWall : {0.0, 0.3}) {
      dem::Model m;  // baseline: linear contact, friction 0.5, local damping 0.7, frictionless walls
      m.set("contact.contact_modulus", 1e9);
      m.set("time.density_scaling", 100);
      if (muWall > 0) {
        m.enableEffect("wall_friction");
        m.set("effects.wall_friction.mu_wall", muWall);
      }
      dem::SimulationResult r = dem::runExperiment(e, m);
      const Table& c = r.curves;
      const std::size_t last = c.rows() - 1;
      std::printf("mu_wall %.1f: %zu spheres, %lld steps, axial stress %.3g Pa at %.1f %% strain, bottom/top force %.3f\n",
                  muWall, r.particles, static_cast<long long>(r.steps), c.at(last, "axial_stress"),
                  100 * c.at(last, "axial_strain"), c.at(last, "bottom_force") / c.at(last, "top_force"));
    }
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "sample_oedometer_api: %s\n", e.what());
    return e.exitCode();
  }
}
