// Contact-force inversion on DEM oedometer truth: estimator comparison over several noise realisations.
// The DEM states are cached as CSV in CACHE/seed<S>_<strain>/ (grains, contacts, loads, truth) so repeated
// runs skip the DEM. Prints one markdown row per (state, noise): mean ± sd over the realisations of the
// median |f| error, direction error and top-10 % overlap, for the solver's point estimate.
// usage: bench_estimators CACHE [grains=250] [seeds=1,2] [noise MPa list=0,5,10,20,30] [strains=1e-2,2e-2,3e-2]
//                         [realisations=5]
// environment: FUSION_MAXIT, FUSION_PRIOR (prior sigma / F0; 0 = none), FUSION_EB=0 (no empirical-Bayes prior),
//              FUSION_SOLVER=dense|sparse|auto, FUSION_DUMP=prefix (per-contact CSV of the first realisation),
//              FUSION_IMBALANCE=1 (max grain force imbalance), GRAINLAB_FUSION_TIMING=1 (solver phases)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "grainlab/core/csv.h"
#include "grainlab/fusion/contact_forces.h"
#include "grainlab/fusion/fusion_io.h"
#include "grainlab/fusion/synthetic_case.h"
#include "bench_common.h"

using namespace grainlab;
using namespace grainlab::fusion;
using benchfusion::median;
using benchfusion::parseList;
using benchfusion::loadState;
namespace fs = std::filesystem;

struct State {
  double strain = 0;
  SyntheticForceCase truth;
};

static void saveState(const fs::path& dir, const SyntheticForceCase& c) {
  fs::create_directories(dir);
  writeForceGrainsCsv((dir / "grains.csv").string(), c.grains);
  writeContactsCsv((dir / "contacts.csv").string(), c.contacts);
  writeLoadsCsv((dir / "loads.csv").string(), c.loads);
  Table t({"fx", "fy", "fz"});
  for (const Vec3& f : c.trueForce) t.addRow({f.x(), f.y(), f.z()});
  writeCsv((dir / "truth.csv").string(), t);
}

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_estimators CACHE [grains] [seeds] [noise MPa] [strains] [realisations]\n");
    return 2;
  }
  const fs::path cache = argv[1];
  const int grains = argc > 2 ? std::atoi(argv[2]) : 250;
  const std::vector<double> seeds = argc > 3 ? parseList(argv[3]) : std::vector<double>{1, 2};
  const std::vector<double> noises = argc > 4 ? parseList(argv[4]) : std::vector<double>{0, 5, 10, 20, 30};
  const std::vector<double> strains = argc > 5 ? parseList(argv[5]) : std::vector<double>{1e-2, 2e-2, 3e-2};
  const int reals = argc > 6 ? std::atoi(argv[6]) : 5;
  ForceOptions fo;
  if (const char* e = std::getenv("FUSION_MAXIT")) fo.maxIterations = std::atoi(e);
  if (const char* e = std::getenv("FUSION_PRIOR")) fo.priorRelativeSigma = std::atof(e);
  if (const char* e = std::getenv("FUSION_EB")) fo.empiricalBayesPrior = std::atoi(e) != 0;
  if (const char* e = std::getenv("FUSION_SOLVER")) {
    const std::string s = e;
    fo.solver = s == "dense" ? ForceSolver::Dense : s == "sparse" ? ForceSolver::Sparse : ForceSolver::Auto;
  }
  std::printf("| seed | axial strain | mean grain abs(σ) (MPa) | contacts | noise (MPa) | median abs(f) rel. err | "
              "median dir err (deg) | top-10%% overlap | min overlap | conv | prior σ/F0 | time (s) |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (double seedD : seeds) {
    const auto seed = static_cast<std::uint64_t>(seedD);
    std::vector<State> states;
    bool cached = true;
    for (double s : strains) {
      char name[64];
      std::snprintf(name, sizeof name, "n%d_seed%llu_%.0e", grains, static_cast<unsigned long long>(seed), s);
      const fs::path d = cache / name;
      if (!fs::exists(d / "truth.csv")) { cached = false; break; }
      states.push_back({s, loadState(d)});
    }
    if (!cached) {
      states.clear();
      OedometerCaseOptions oo;
      oo.grains = grains;
      oo.seed = seed;
      oo.axialStrains = strains;
      const OedometerCase oc = makeOedometerCase(oo);
      for (const OedometerState& st : oc.states) {
        char name[64];
        std::snprintf(name, sizeof name, "n%d_seed%llu_%.0e", grains, static_cast<unsigned long long>(seed), st.axialStrain);
        saveState(cache / name, st.truth);
        states.push_back({st.axialStrain, st.truth});
      }
    }
    for (const State& st : states) {
      const SyntheticForceCase& dc = st.truth;
      double ms = 0;
      int nst = 0;
      for (const ForceGrain& g : dc.grains)
        if (g.stress.norm() > 0) { ms += fromVoigt(g.stress).norm(); ++nst; }
      ms /= std::max(1, nst);
      for (double sigmaMPa : noises) {
        const double sigma = sigmaMPa * 1e6;
        std::vector<double> err, dir, ov;
        int conv = 0;
        double secs = 0, prior = 0;
        const int nr = sigma > 0 ? reals : 1;
        for (int k = 0; k < nr; ++k) {
          const std::vector<ForceGrain> g = withStressNoise(dc.grains, sigma, 11 + 1000 * k);
          const auto t1 = std::chrono::steady_clock::now();
          const ForceSolution s = solveContactForces(g, dc.contacts, dc.loads, fo);
          secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
          std::vector<double> rel, ang;
          for (std::size_t c = 0; c < dc.contacts.size(); ++c) {
            const Vec3& t = dc.trueForce[c];
            if (!(t.norm() > 0)) continue;
            rel.push_back(std::abs(s.force[c].norm() - t.norm()) / t.norm());
            const double ca =
                s.force[c].norm() > 0 ? std::clamp(s.force[c].dot(t) / (s.force[c].norm() * t.norm()), -1.0, 1.0) : -1.0;
            ang.push_back(std::acos(ca) * 180 / std::numbers::pi);
          }
          if (const char* dump = std::getenv("FUSION_DUMP"); dump && k == 0) {
            Table t({"a", "b", "ra", "rb", "tx", "ty", "tz", "ex", "ey", "ez", "nx", "ny", "nz", "sx", "sy", "sz", "sa", "sb"});
            const std::vector<Vector6d> sg = loveWeberStress(dc.grains, dc.contacts, dc.trueForce);
            for (std::size_t c = 0; c < dc.contacts.size(); ++c) {
              const ForceContact& q = dc.contacts[c];
              auto rad = [&](int i) { return i < 0 ? 0.0 : std::cbrt(3 * dc.grains[i].volume / (4 * std::numbers::pi)); };
              auto sn = [&](int i) { return i < 0 ? 0.0 : fromVoigt(sg[i]).norm(); };
              t.addRow({double(q.a), double(q.b), rad(q.a), rad(q.b), dc.trueForce[c].x(), dc.trueForce[c].y(),
                        dc.trueForce[c].z(), s.force[c].x(), s.force[c].y(), s.force[c].z(), q.normal.x(), q.normal.y(),
                        q.normal.z(), s.forceSigma[c].x(), s.forceSigma[c].y(), s.forceSigma[c].z(), sn(q.a), sn(q.b)});
            }
            writeCsv(std::string(dump) + "_" + std::to_string(int(sigmaMPa)) + ".csv", t);
          }
          if (std::getenv("FUSION_IMBALANCE") && k == 0) {
            double mf = 0, mi = 0;
            for (const Vec3& f : s.force) mf += f.norm() / s.force.size();
            for (const Vec3& f : s.forceImbalance) mi = std::max(mi, f.norm());
            std::fprintf(stderr, "max |force imbalance| / mean |f| = %.2e (polished %d, converged %d)\n", mi / mf,
                         s.polished ? 1 : 0, s.converged ? 1 : 0);
          }
          err.push_back(median(rel));
          dir.push_back(median(ang));
          ov.push_back(strongChainOverlap(dc.trueForce, s.force, 0.1));
          conv += s.converged ? 1 : 0;
          prior += s.priorRelativeSigma;
        }
        auto mean = [](const std::vector<double>& v) {
          double a = 0;
          for (double x : v) a += x;
          return a / v.size();
        };
        auto sd = [&](const std::vector<double>& v) {
          if (v.size() < 2) return 0.0;
          const double m = mean(v);
          double a = 0;
          for (double x : v) a += (x - m) * (x - m);
          return std::sqrt(a / (v.size() - 1));
        };
        std::printf("| %llu | %.0e | %.0f | %zu | %.0f | %.3f ± %.3f | %.2f ± %.2f | %.3f ± %.3f | %.3f | %d/%d | %.2f | %.1f |\n",
                    static_cast<unsigned long long>(seed), st.strain, ms / 1e6, dc.contacts.size(), sigmaMPa, mean(err),
                    sd(err), mean(dir), sd(dir), mean(ov), sd(ov), *std::min_element(ov.begin(), ov.end()), conv, nr,
                    prior / nr, secs / nr);
      }
    }
  }
  return 0;
}
