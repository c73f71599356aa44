// Contact-force inversion on DEM truth from a random polydisperse oedometer (fusion::makeOedometerCase):
// errors vs stress noise at several axial strains. Prints markdown tables (bench/RESULTS.md, fusion).
// usage: bench_oedometer [grains=250] [seed=1] [noise list MPa, comma separated] [axial strains, comma separated]
// diagnostics: FUSION_MAXIT (ADMM iteration cap), FUSION_PRIOR (prior sigma / F0) override the solver defaults.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "grainlab/fusion/contact_forces.h"
#include "grainlab/fusion/synthetic_case.h"
#include "bench_common.h"

using namespace grainlab;
using namespace grainlab::fusion;
using benchfusion::median;

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  OedometerCaseOptions oo;
  if (argc > 1) oo.grains = std::atoi(argv[1]);
  if (argc > 2) oo.seed = std::strtoull(argv[2], nullptr, 10);
  std::vector<double> noises{0, 3e6, 10e6, 30e6};
  if (argc > 3) {
    noises.clear();
    std::stringstream ss(argv[3]);
    std::string t;
    while (std::getline(ss, t, ',')) noises.push_back(std::atof(t.c_str()) * 1e6);
  }
  if (argc > 4) {
    oo.axialStrains.clear();
    std::stringstream ss(argv[4]);
    std::string t;
    while (std::getline(ss, t, ',')) oo.axialStrains.push_back(std::atof(t.c_str()));
  }
  const auto t0 = std::chrono::steady_clock::now();
  const OedometerCase oc = makeOedometerCase(oo);
  std::printf("DEM oedometer: %zu grains, box %.3g mm, %d rattlers, %.1f s\n", oc.states[0].truth.grains.size(),
              oc.boxMax.x() * 1e3, oc.rattlers, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  std::printf("| axial strain | axial stress (MPa) | mean grain |σ| (MPa) | contacts | stress noise (MPa) | median |f| rel. err "
              "| median dir err (deg) | top-10%% overlap | identifiable | ADMM it | conv | time (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const OedometerState& st : oc.states) {
    const SyntheticForceCase& dc = st.truth;
    double ms = 0;
    int nst = 0;
    for (const ForceGrain& g : dc.grains)
      if (g.stress.norm() > 0) { ms += fromVoigt(g.stress).norm(); ++nst; }
    ms /= std::max(1, nst);
    for (double sigma : noises) {
      const std::vector<ForceGrain> g = withStressNoise(dc.grains, sigma, 11);
      ForceOptions fo;
      if (const char* e = std::getenv("FUSION_MAXIT")) fo.maxIterations = std::atoi(e);
      if (const char* e = std::getenv("FUSION_PRIOR")) fo.priorRelativeSigma = std::atof(e);
      const auto t1 = std::chrono::steady_clock::now();
      const ForceSolution s = solveContactForces(g, dc.contacts, dc.loads, fo);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      std::vector<double> rel, ang;
      int ident = 0;
      for (std::size_t c = 0; c < dc.contacts.size(); ++c) {
        const Vec3& t = dc.trueForce[c];
        rel.push_back(std::abs(s.force[c].norm() - t.norm()) / t.norm());
        const double ca = s.force[c].norm() > 0 ? std::clamp(s.force[c].dot(t) / (s.force[c].norm() * t.norm()), -1.0, 1.0) : -1.0;
        ang.push_back(std::acos(ca) * 180 / std::numbers::pi);
        ident += s.identifiable[c];
      }
      std::printf("| %.0e | %.1f | %.0f | %zu | %.0f | %.4f | %.2f | %.2f | %d | %d | %d | %.1f |\n", st.axialStrain,
                  st.axialStress / 1e6, ms / 1e6, dc.contacts.size(), sigma / 1e6, median(rel), median(ang),
                  strongChainOverlap(dc.trueForce, s.force, 0.1), ident, s.iterations, s.converged ? 1 : 0, secs);
    }
  }
  return 0;
}
