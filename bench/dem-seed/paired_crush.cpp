// Paired crushes (bench/RESULTS.md, weibull session 5): the same random BPM agglomerates (diameters,
// packings, strength draws: crushStudy with one seed) crushed with two model files; prints each pair's
// strengths, tension/shear breaks and median bonded-pair gap, and the geometric mean of the strength
// ratios with its standard error. Build: as break_components.cpp (links grainlab_dem).
// Usage: paired_crush BASE.toml VARIANT.toml N SEED RMIN[,RMIN2] [D_MIN D_MAX]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "grainlab/dem/model.h"
#include "grainlab/dem/single_particle.h"
using namespace grainlab;
using namespace grainlab::dem;

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: paired_crush BASE.toml VARIANT.toml N SEED RMIN[,RMIN2] [D_MIN D_MAX]\n");
    return 2;
  }
  const Model a = readModel(argv[1]), b = readModel(argv[2]);
  CrushStudyOptions o;
  o.count = std::atoi(argv[3]);
  o.seed = std::strtoull(argv[4], nullptr, 10);
  o.packing = packing::PackingKind::Random;
  std::stringstream ss(argv[5]);
  for (std::string t; std::getline(ss, t, ',');) o.rmin.push_back(std::atof(t.c_str()));
  if (argc > 7) {
    o.diameterMin = std::atof(argv[6]);
    o.diameterMax = std::atof(argv[7]);
  }
  double s = 0, s2 = 0;
  const auto ra = crushStudy(a, o);
  const auto rb = crushStudy(b, o);
  for (int k = 0; k < o.count; ++k) {
    const double q = std::log(rb[k].tensileStrength / ra[k].tensileStrength);
    s += q;
    s2 += q * q;
    std::printf("%2d d %.3f mm spheres %zu  base %7.1f MPa (t %zu s %zu gap %.4f bonds %zu)  variant %7.1f MPa (t %zu s %zu gap %.4f bonds %zu, +%zu)  ratio %.3f\n",
                k, ra[k].diameter * 1e3, ra[k].spheres, ra[k].tensileStrength / 1e6, ra[k].tensionBreaks, ra[k].shearBreaks,
                ra[k].medianBondGap, ra[k].bonds, rb[k].tensileStrength / 1e6, rb[k].tensionBreaks, rb[k].shearBreaks,
                rb[k].medianBondGap, rb[k].bonds, rb[k].addedBonds, std::exp(q));
    std::fflush(stdout);
  }
  const double n = o.count, m = s / n, sd = n > 1 ? std::sqrt(std::max(0.0, (s2 - n * m * m) / (n - 1))) : 0.0;
  std::printf("pairs %d: geometric-mean ratio %.3f (standard error in ln %.3f, per-pair sd %.3f)\n", o.count, std::exp(m),
              sd / std::sqrt(n), sd);
  return 0;
}
