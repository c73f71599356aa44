// Benchmark: hcp agglomerate of ~25,000 spheres from a 300^3 grain mask (issue 4: <= 5 s).
// Usage: bench_packing_hcp [n=300] [target_spheres=25000]
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "grainlab/packing/hcp.h"

using namespace grainlab;
using namespace grainlab::packing;

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 300;
  const double target = argc > 2 ? std::atof(argv[2]) : 25000;
  const double h = 1.96e-6;  // seed SMT voxel size
  Mask m(n, n, n, h, Vec3::Zero(), 0);
  const double c = 0.5 * (n - 1), R = 0.46 * n;
  std::size_t count = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Vec3 p(i - c, j - c, k - c);
        const double rr = p.norm();
        const double ct = rr > 0 ? p.z() / rr : 0, phi = std::atan2(p.y(), p.x());
        const double rs = R * (1.0 + 0.08 * ct * ct * std::cos(2 * phi) + 0.05 * ct - 0.06 * std::sin(3 * phi) * (1 - ct * ct));
        if (rr <= rs) {
          m(i, j, k) = 1;
          ++count;
        }
      }
  HcpOptions o;
  o.radius = std::cbrt(double(count) * h * h * h / (target * 4.0 * std::sqrt(2.0)));
  o.computeFidelity = false;
  auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  Agglomerate a = packHcp(m, o);
  const std::clock_t c1 = std::clock();
  auto t1 = std::chrono::steady_clock::now();
  FidelityOptions f;
  Shape s = maskShape(m);
  auto t2 = std::chrono::steady_clock::now();
  computeFidelity(a, s, f);
  auto t3 = std::chrono::steady_clock::now();
  auto sec = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  std::printf("mask %d^3, %zu grain voxels, radius %.3f voxels\n", n, count, o.radius / h);
  std::printf("hcp: %zu spheres, %zu bonds, components before fix %d, build %.3f s wall, %.3f s CPU (all threads)\n",
              a.size(), a.bonds.size(), a.fidelity.componentsBefore, sec(t0, t1), double(c1 - c0) / CLOCKS_PER_SEC);
  std::printf("fidelity: volume error %.4f, Hausdorff %.3f r, mean %.3f r, density factor %.4f, %.3f s (+ sdf %.3f s)\n",
              a.fidelity.volumeError, a.fidelity.hausdorffDistance / o.radius, a.fidelity.meanSurfaceDistance / o.radius,
              a.fidelity.densityFactor, sec(t2, t3), sec(t1, t2));
  return 0;
}
