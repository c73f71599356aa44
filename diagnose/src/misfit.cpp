#include "grainlab/diagnose/misfit.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "grainlab/core/error.h"

namespace grainlab::diagnose {

std::map<std::string, double> observableScales(const ObservableSet& rec, const MisfitOptions& opt) {
  std::map<std::string, double> s;
  for (const auto& [name, o] : rec) {
    double ms = 0;
    for (double v : o.y) ms += v * v;
    double rms = o.y.empty() ? 0 : std::sqrt(ms / o.y.size());
    double noise = 0;
    if (!o.isProfile && o.y.size() >= 5) {
      double d2 = 0;
      // within one region only (a loop observable has one region per branch: no cusps, no jumps)
      std::size_t n2 = 0;
      for (std::size_t i = 1; i + 1 < o.y.size(); ++i) {
        if (o.branches && (o.region[i - 1] != o.region[i] || o.region[i + 1] != o.region[i])) continue;
        double v = o.y[i + 1] - 2 * o.y[i] + o.y[i - 1];
        d2 += v * v;
        ++n2;
      }
      if (n2 > 0) noise = std::sqrt(d2 / n2 / 6.0);
    }
    // profiles are normalised (u/δ ~ 1): floor on the scale of 1 rather than of the mean
    double floorAbs = o.isProfile ? opt.relFloor : 1e-12;
    if (o.logValued) {  // ln values: a relative floor of the quantity is an absolute one of its logarithm
      s[name] = std::max(noise, opt.relFloor);
      continue;
    }
    s[name] = std::max({noise, opt.relFloor * rms, floorAbs});
  }
  return s;
}

std::vector<double> MisfitResult::stacked() const {
  std::vector<double> r;
  for (const auto& [n, o] : per) {
    int used = std::max(1, o.n);
    for (std::size_t i = 0; i < o.residual.size(); ++i)
      if (o.used[i]) r.push_back(o.residual[i] / std::sqrt(double(used)));
  }
  return r;
}

MisfitResult computeMisfit(const ObservableSet& rec, const ObservableSet& sim, const std::map<std::string, double>& scales,
                           const std::set<std::string>& use, const MisfitOptions& opt) {
  MisfitResult res;
  double sum = 0;
  int count = 0;
  for (const std::string& name : use) {
    auto a = rec.find(name);
    auto b = sim.find(name);
    if (a == rec.end() || b == sim.end()) continue;
    const Observable& R = a->second;
    const Observable& S = b->second;
    if (R.y.size() != S.y.size())
      throw Error({ErrorKind::Internal, "simulation", name, fmt::format("{} vs {} points", S.y.size(), R.y.size()),
                   "simulated observable does not align with the recording", "same points"});
    ObservableScore sc;
    sc.name = name;
    sc.scale = scales.at(name);
    sc.residual.assign(R.y.size(), 0.0);
    sc.used.assign(R.y.size(), 0);
    for (std::size_t i = 0; i < R.y.size(); ++i) {
      if (R.strain[i] > opt.strainMax || R.strain[i] <= opt.strainMin) continue;
      double r = (S.y[i] - R.y[i]) / sc.scale;
      if (!std::isfinite(r)) r = 1e6;
      sc.residual[i] = r;
      sc.used[i] = 1;
      sc.rss += r * r;
      ++sc.n;
    }
    if (sc.n == 0) continue;
    sc.misfit = sc.rss / sc.n;
    // lag-1 autocorrelation of the used residuals (order of the series)
    {
      std::vector<double> u;
      for (std::size_t i = 0; i < R.y.size(); ++i)
        if (sc.used[i]) u.push_back(sc.residual[i]);
      double num = 0, den = 0, mean = 0;
      for (double v : u) mean += v / u.size();
      for (std::size_t i = 0; i < u.size(); ++i) {
        den += (u[i] - mean) * (u[i] - mean);
        if (i) num += (u[i] - mean) * (u[i - 1] - mean);
      }
      sc.lag1 = den > 0 ? num / den : 0;
    }
    // windows: strain windows for curves; one region per (scan, bin) for profiles
    if (R.isProfile || R.name == "rotation_mean" || R.name == "loop_modulus") {
      for (std::size_t i = 0; i < R.y.size(); ++i) {
        if (!sc.used[i]) continue;
        WindowScore w;
        w.where = R.region[i];
        w.strainLo = w.strainHi = R.strain[i];
        w.severity = std::abs(sc.residual[i]);
        w.meanResidual = sc.residual[i];
        w.n = 1;
        sc.windows.push_back(w);
      }
    } else {
      double lo = 1e300, hi = -1e300;
      for (std::size_t i = 0; i < R.y.size(); ++i)
        if (sc.used[i]) lo = std::min(lo, R.strain[i]), hi = std::max(hi, R.strain[i]);
      int nw = std::max(1, opt.strainWindows);
      for (int w = 0; w < nw; ++w) {
        double a0 = lo + (hi - lo) * w / nw, a1 = lo + (hi - lo) * (w + 1) / nw;
        WindowScore ws;
        ws.where = R.region.empty() ? "whole specimen" : R.region.front();
        ws.strainLo = a0, ws.strainHi = a1;
        double ss = 0, sm = 0;
        for (std::size_t i = 0; i < R.y.size(); ++i) {
          if (!sc.used[i]) continue;
          bool in = R.strain[i] >= a0 && (R.strain[i] < a1 || (w == nw - 1 && R.strain[i] <= a1));
          if (!in) continue;
          ss += sc.residual[i] * sc.residual[i], sm += sc.residual[i], ++ws.n;
        }
        if (ws.n == 0) continue;
        ws.severity = std::sqrt(ss / ws.n);
        ws.meanResidual = sm / ws.n;
        sc.windows.push_back(ws);
      }
    }
    sum += sc.misfit;
    ++count;
    res.per[name] = std::move(sc);
  }
  res.total = count ? sum / count : 0;
  return res;
}

std::vector<Mismatch> locateMismatches(const MisfitResult& m, double threshold) {
  std::vector<Mismatch> out;
  for (const auto& [name, sc] : m.per) {
    // merge consecutive windows above threshold with the same region and residual sign
    Mismatch cur;
    bool open = false;
    double sevSq = 0;
    int nPts = 0;
    auto close = [&] {
      if (!open) return;
      cur.severity = std::sqrt(sevSq / std::max(1, nPts));
      out.push_back(cur);
      open = false;
    };
    for (const WindowScore& w : sc.windows) {
      bool bad = w.severity > threshold;
      if (bad && open && w.where == cur.where && (w.meanResidual > 0) == (cur.meanResidual > 0)) {
        cur.strainHi = w.strainHi;
        sevSq += w.severity * w.severity * w.n, nPts += w.n;
        cur.meanResidual = (cur.meanResidual + w.meanResidual) / 2;
        continue;
      }
      close();
      if (bad) {
        cur = {name, w.where, w.strainLo, w.strainHi, w.severity, w.meanResidual};
        sevSq = w.severity * w.severity * w.n, nPts = w.n;
        open = true;
      }
    }
    close();
  }
  std::sort(out.begin(), out.end(), [](const Mismatch& a, const Mismatch& b) { return a.severity > b.severity; });
  return out;
}

}  // namespace grainlab::diagnose
