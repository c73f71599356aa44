// Contact-force inversion on DEM-made truth: error vs stress noise at several platen strains, and
// CT <-> diffraction matching accuracy. Prints a markdown table (bench/RESULTS.md, section fusion).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>

#include "grainlab/fusion/contact_forces.h"
#include "grainlab/fusion/synthetic_case.h"
#include "grainlab/xrd/crystal.h"
#include "grainlab/xrd/stiffness.h"
#include "bench_common.h"

using namespace grainlab;
using namespace grainlab::fusion;
using benchfusion::median;

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 4;  // usage: bench_fusion [n] [radiusSpread m] [strain]
  std::printf("| lattice | platen strain | contacts | stress noise (MPa) | mean |σzz| (MPa) | median |f| rel. err | "
              "median direction err (deg) | median bootstrap sd(fn)/fn | top-10%% overlap | ADMM it | time (s) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  for (double strain : argc > 3 ? std::vector<double>{std::atof(argv[3])} : std::vector<double>{2e-4, 5e-4}) {
    SyntheticForceOptions so;
    so.nx = so.ny = so.nz = n;
    so.platenStrain = strain;
    if (argc > 2) so.radiusSpread = std::atof(argv[2]);  // heterogeneity of the contact overlaps (m)
    const SyntheticForceCase dc = makeDemForceCase(so);
    double ms = 0;
    for (const ForceGrain& g : dc.grains) ms += std::abs(g.stress[2]);
    ms /= dc.grains.size();
    for (double sigma : {0.0, 1e6, 10e6, 30e6}) {
      const std::vector<ForceGrain> g = withStressNoise(dc.grains, sigma, 11);
      ForceOptions fo;
      fo.bootstrap = sigma == 10e6 ? 8 : 0;
      const auto t0 = std::chrono::steady_clock::now();
      const ForceSolution s = solveContactForces(g, dc.contacts, dc.loads, fo);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::vector<double> rel, ang, bs;
      for (std::size_t c = 0; c < dc.contacts.size(); ++c) {
        const Vec3& t = dc.trueForce[c];
        rel.push_back(std::abs(s.force[c].norm() - t.norm()) / t.norm());
        const double ca = s.force[c].norm() > 0 ? std::clamp(s.force[c].dot(t) / (s.force[c].norm() * t.norm()), -1.0, 1.0) : -1.0;
        ang.push_back(std::acos(ca) * 180 / std::numbers::pi);
        if (!s.bootstrapNormalSigma.empty()) bs.push_back(s.bootstrapNormalSigma[c] / std::max(1e-12, t.dot(dc.contacts[c].normal)));
      }
      std::printf("| %d³ | %.0e | %zu | %.0f | %.0f | %.4f | %.2f | %s | %.2f | %d | %.1f |\n", n, strain, dc.contacts.size(),
                  sigma / 1e6, ms / 1e6, median(rel), median(ang), bs.empty() ? "-" : std::to_string(median(bs)).substr(0, 6).c_str(),
                  strongChainOverlap(dc.trueForce, s.force, 0.1), s.iterations, secs);
    }
  }
  // Through the xrd stiffness: DEM stress -> lattice strain of a randomly oriented quartz grain
  // (Heyliger 2003, U R frames) -> + Gaussian strain noise -> stress with its full 6x6 covariance.
  std::printf("\nvia xrd (quartz, random orientations, strain noise per tensor component):\n\n");
  std::printf("| strain noise | median stress sd (MPa) | median abs(f) rel. err | median direction err (deg) | top-10%% overlap |\n");
  std::printf("|---|---|---|---|---|\n");
  SyntheticForceOptions so;
  so.nx = so.ny = so.nz = n;
  so.platenStrain = 2e-4;
  if (argc > 2) so.radiusSpread = std::atof(argv[2]);
  const SyntheticForceCase dc = makeDemForceCase(so);
  const xrd::Stiffness q = xrd::quartzHeyliger2003();
  const Mat3 R = xrd::realToReciprocalFrame(xrd::quartzLattice());
  for (double es : {1e-5, 3e-5, 1e-4}) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> nd(0, 1);
    std::vector<ForceGrain> g = dc.grains;
    std::vector<double> sds;
    for (ForceGrain& x : g) {
      Quat qu(nd(rng), nd(rng), nd(rng), nd(rng));
      qu.normalize();
      const Mat3 U = qu.toRotationMatrix();
      xrd::Vector6 sig = -x.stress;  // xrd: tension positive
      xrd::Vector6 eps = xrd::strainFromStress(sig, q, U, R);
      for (int k = 0; k < 6; ++k) eps[k] += es * nd(rng);
      const xrd::StressResult sr = xrd::stressFromStrain(eps, xrd::Matrix6::Identity() * es * es, q, U, R);
      x.stress = -sr.stress;
      x.covariance = sr.covariance;
      for (int k = 0; k < 6; ++k) sds.push_back(std::sqrt(sr.covariance(k, k)) / 1e6);
    }
    const ForceSolution s = solveContactForces(g, dc.contacts, dc.loads);
    std::vector<double> rel, ang;
    for (std::size_t c = 0; c < dc.contacts.size(); ++c) {
      const Vec3& t = dc.trueForce[c];
      rel.push_back(std::abs(s.force[c].norm() - t.norm()) / t.norm());
      const double ca = s.force[c].norm() > 0 ? std::clamp(s.force[c].dot(t) / (s.force[c].norm() * t.norm()), -1.0, 1.0) : -1.0;
      ang.push_back(std::acos(ca) * 180 / std::numbers::pi);
    }
    std::printf("| %.0e | %.1f | %.4f | %.2f | %.2f |\n", es, median(sds), median(rel), median(ang),
                strongChainOverlap(dc.trueForce, s.force, 0.1));
  }
  return 0;
}
