// Gap statistics of the bonded pairs of random BPM agglomerates as grainlab weibull --packing random builds
// them (bench/RESULTS.md, weibull session 5): after packRandom, after the per-sphere overlap removal, and
// after the bond-gap closure (packing::closeBondGaps). Gaps in units of min(r_i, r_j); a bonded pair whose
// gap is > 0 has no linear contact until the gap closes (PFC's BPM: every bond sits at a contact).
// Build: as break_components.cpp. Usage: bond_gaps N RMIN SEED [D=0.7e-3]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <utility>
#include <vector>

#include "grainlab/packing/bond_closure.h"
#include "grainlab/packing/overlap_removal.h"
#include "grainlab/packing/random_packing.h"
#include "grainlab/packing/shape.h"
using namespace grainlab;

static void report(const char* tag, const packing::Agglomerate& a, double d) {
  std::vector<double> g;
  for (const auto& b : a.bonds) {
    const double dist = (a.centers[b.i] - a.centers[b.j]).norm();
    g.push_back((dist - a.radii[b.i] - a.radii[b.j]) / std::min(a.radii[b.i], a.radii[b.j]));
  }
  std::sort(g.begin(), g.end());
  auto q = [&](double p) { return g[static_cast<std::size_t>(p * (g.size() - 1))]; };
  std::size_t open = 0;
  for (double x : g) open += x > 1e-3;
  double ovMax = 0;  // largest overlap of any pair (bonded or not)
  std::size_t touchingUnbonded = 0;  // unbonded pairs within 1e-3 min r of touching (PFC would bond them)
  std::set<std::pair<int, int>> bonded;
  for (const auto& b : a.bonds) bonded.insert({std::min(b.i, b.j), std::max(b.i, b.j)});
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      const double gap = (a.centers[i] - a.centers[j]).norm() - a.radii[i] - a.radii[j];
      const double rm = std::min(a.radii[i], a.radii[j]);
      if (gap < 0) ovMax = std::max(ovMax, -gap / rm);
      if (gap < 1e-3 * rm && !bonded.count({static_cast<int>(i), static_cast<int>(j)})) ++touchingUnbonded;
    }
  double zlo = 1e300, zhi = -1e300, rs = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    zlo = std::min(zlo, a.centers[k].z() - a.radii[k]);
    zhi = std::max(zhi, a.centers[k].z() + a.radii[k]);
    rs += a.radii[k];
  }
  std::printf("%-10s spheres %zu bonds %zu  gap/r: min %+.4f p10 %+.4f p50 %+.4f p90 %+.4f max %+.4f  open(>1e-3) %.0f %%"
              "  max overlap %.4f  touching unbonded %zu  height/d %.3f  mean r %.3g\n",
              tag, a.size(), a.bonds.size(), g.front(), q(0.1), q(0.5), q(0.9), g.back(), 100.0 * open / g.size(), ovMax, touchingUnbonded,
              (zhi - zlo) / d, rs / a.size());
}

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: bond_gaps N RMIN SEED [D]\n");
    return 2;
  }
  const int n = std::atoi(argv[1]);
  const double rmin = std::atof(argv[2]);
  const unsigned long seed = std::strtoul(argv[3], nullptr, 10);
  const double d = argc > 4 ? std::atof(argv[4]) : 0.7e-3;
  for (int k = 0; k < n; ++k) {
    packing::RandomPackingOptions ro;
    ro.rmin = rmin;
    ro.rmax = 1.2 * rmin;
    ro.countRule = packing::RandomCountRule::MinRadius;
    ro.seed = seed * 7919ULL + k + 1;
    packing::Agglomerate a = packing::packRandom(packing::sphereShape(0.5 * d), ro);
    report("generated", a, d);
    packing::Agglomerate b = a;
    packing::removeSubSphereOverlaps(b, packing::OverlapRemoval::PerSphere);
    report("per-sphere", b, d);
    packing::Agglomerate c = a;
    const packing::BondClosureReport rep = packing::closeBondGaps(c);
    packing::removeSubSphereOverlaps(c, packing::OverlapRemoval::PerSphere);
    report("closed", c, d);
    std::printf("           closure: %d sweeps, residual bond gap %.2e r, overlap %.2e r, max move %.4f r, converged %d\n",
                rep.sweeps, rep.maxBondError, rep.maxOverlap, rep.maxDisplacement, rep.converged ? 1 : 0);
  }
  return 0;
}
