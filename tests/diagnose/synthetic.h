// Test helper: an in-memory oedometer recording made by the column model with chosen hidden physics
// (plus reproducible noise), so every diagnose stage can be tested against a known truth.
#pragma once
#include <algorithm>
#include <cmath>
#include <random>

#include "grainlab/diagnose/column_model.h"
#include "grainlab/diagnose/recording.h"

namespace grainlab::diagnose::synth {

inline Recording oedometerTemplate(int grains = 200, int samples = 60, unsigned seed = 7) {
  Recording r;
  r.setup.test = "oedometer";
  r.setup.shape = "cylinder";
  r.setup.radius = 2.16e-3;
  r.setup.height = 5.2e-3;
  r.setup.density = 2650;
  r.setup.axialStrainRate = 0.5;
  r.load = Table({"axial_strain"});
  for (int i = 1; i <= samples; ++i) r.load.addRow({0.08 * i / samples});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Scan s0;
  for (int g = 0; g < grains; ++g) {
    double rr = 1.8e-3 * std::sqrt(u(rng)), th = 6.283185307 * u(rng);
    ScanGrain sg;
    sg.id = g;
    sg.x = rr * std::cos(th), sg.y = rr * std::sin(th), sg.z = 0.3e-3 + 4.6e-3 * u(rng);
    sg.radius = 0.3e-3 + 0.12e-3 * u(rng);
    s0.grains.push_back(sg);
  }
  r.scans.push_back(s0);
  for (double e : {0.02, 0.04, 0.06, 0.08}) {
    Scan s = s0;
    s.axialStrain = e;
    r.scans.push_back(s);
  }
  return r;
}

/// Simulates `truth` on the template and adds multiplicative noise of relative size `noise` to the
/// forces and absolute noise (fraction of the platen displacement) to the grain heights.
/// Shrinks the template's grains so that no two overlap (r_i <- min_j r_i d_ij / (r_i + r_j)), in
/// every scan: bundles written to disk must pass the reader's physical-packing check.
inline Recording withoutOverlaps(Recording r) {
  auto& g = r.scans[0].grains;
  std::vector<double> rad(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    rad[i] = g[i].radius;
    for (std::size_t j = 0; j < g.size(); ++j) {
      if (i == j) continue;
      const double d = std::sqrt((g[i].x - g[j].x) * (g[i].x - g[j].x) + (g[i].y - g[j].y) * (g[i].y - g[j].y) +
                                 (g[i].z - g[j].z) * (g[i].z - g[j].z));
      const double s = g[i].radius + g[j].radius;
      if (d < s) rad[i] = std::min(rad[i], g[i].radius * d / s);
    }
  }
  for (auto& scan : r.scans)
    for (std::size_t i = 0; i < scan.grains.size() && i < rad.size(); ++i) scan.grains[i].radius = rad[i];
  return r;
}

inline Recording makeRecording(const Recording& tmpl, const ModelState& truth, double noise, unsigned seed = 11) {
  ColumnModel cm(tmpl);
  Recording r = cm.run(truth);
  r.dir.clear();
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  for (const char* c : {"top_force", "bottom_force", "axial_stress", "lateral_stress"}) {
    auto& col = r.load.col(c);
    for (double& v : col) v *= 1 + noise * n(rng);
  }
  for (std::size_t k = 1; k < r.scans.size(); ++k)
    for (auto& g : r.scans[k].grains) g.z += noise * r.scans[k].axialStrain * tmpl.setup.height * n(rng);
  return r;
}

inline ModelState baselineTruth(double kn = 3e4, double eh = 0.05) {
  ModelState s;
  s.params = {{"normal_stiffness", kn}, {"densification_strain", eh}, {"friction", 0.5}};
  return s;
}

}  // namespace grainlab::diagnose::synth
