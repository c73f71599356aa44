// Benchmark (issue 6): strain fits of 10,000 grains x 150 g-vectors must take < 1 s.
// Build: the bench/xrd/run.sh script compiles this against grainlab::xrd (or use the CMake target
// bench_xrd_strain_fit when bench/ is wired into the build). Prints the timing and the accuracy.
#include <grainlab/xrd/crystal.h>
#include <grainlab/xrd/simulate.h>
#include <grainlab/xrd/strain_fit.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <random>

using namespace grainlab;
using namespace grainlab::xrd;

int main(int argc, char** argv) {
  const int nGrains = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int nG = 150;
  const Lattice lat = quartzLattice();
  const Mat3 B0 = bMatrix(lat);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> nd(0, 1);
  std::uniform_real_distribution<double> ue(-2e-3, 2e-3);
  // one realistic g-vector set per grain: simulate 100 distinct grains, reuse their spot sets with new strains
  ScanOptions o;
  o.tthMax = 9 * M_PI / 180;
  o.sigmaPixel = 0.1;
  o.sigmaOmega = 0.02 * M_PI / 180;
  std::vector<std::vector<GObservation>> sets(nGrains);
  std::vector<Mat3> Us(nGrains), truth(nGrains);
  // simulate 500 distinct grains (orientation + strain); grain i of the fit uses spot set i % 500
  const int nSim = std::min(nGrains, 500);
  std::vector<SimGrain> batch;
  for (int i = 0; i < nSim; ++i) {
    Quat q(nd(rng), nd(rng), nd(rng), nd(rng));
    q.normalize();
    SimGrain g;
    g.id = i;
    g.U = q.toRotationMatrix();
    Mat3 e;
    e << ue(rng), ue(rng), ue(rng), 0, ue(rng), ue(rng), 0, 0, ue(rng);
    e(1, 0) = e(0, 1);
    e(2, 0) = e(0, 2);
    e(2, 1) = e(1, 2);
    g.strain = e;
    Us[i] = g.U;
    truth[i] = e;
    batch.push_back(g);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto spots = simulateScan(batch, lat, SpaceGroup::P3221, o);
  for (const auto& s : spots) sets[s.grain].push_back({s.hkl, gSample({s.tth, s.eta, s.omega}, o.wavelength), 1.0});
  for (int i = 0; i < nSim; ++i) {
    std::shuffle(sets[i].begin(), sets[i].end(), rng);  // a random 150 of the grain's spots
    sets[i].resize(nG);
  }
  for (int i = nSim; i < nGrains; ++i) {
    sets[i] = sets[i % nSim];
    Us[i] = Us[i % nSim];
    truth[i] = truth[i % nSim];
  }
  const auto t1 = std::chrono::steady_clock::now();
  StrainFitOptions fo;
  fo.sign = SignConvention::TensionPositive;
  double maxErr = 0;
  long nUsed = 0;
  const auto t2 = std::chrono::steady_clock::now();
  for (int i = 0; i < nGrains; ++i) {
    const auto r = fitStrain(sets[i], Us[i], B0, fo);
    nUsed += r.nUsed;
    maxErr = std::max(maxErr, (r.strainSample - truth[i]).cwiseAbs().maxCoeff());
  }
  const auto t3 = std::chrono::steady_clock::now();
  const double fitS = std::chrono::duration<double>(t3 - t2).count();
  std::printf("simulate %zu spots: %.3f s\n", spots.size(), std::chrono::duration<double>(t1 - t0).count());
  std::printf("strain fits: %d grains x %d g-vectors (mean used %.1f, outlier rejection on): %.3f s "
              "(%.1f us/grain), max |strain error| %.3g\n",
              nGrains, nG, double(nUsed) / nGrains, fitS, 1e6 * fitS / nGrains, maxErr);
  return fitS < 1.0 ? 0 : 1;
}
