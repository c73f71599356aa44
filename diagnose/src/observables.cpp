#include "grainlab/diagnose/observables.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <unordered_map>

namespace grainlab::diagnose {

double rotationAngle(double qw, double qx, double qy, double qz) {
  double n = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  double c = std::min(1.0, std::abs(qw) / (n > 0 ? n : 1));
  return 2 * std::acos(c);
}

namespace {

Observable curve(const std::string& name, const std::string& yl, const std::vector<double>& e, const std::vector<double>& y,
                 const std::vector<char>& keep, const std::string& region) {
  Observable o;
  o.name = name;
  o.xLabel = "axial strain";
  o.yLabel = yl;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (!keep[i]) continue;
    o.x.push_back(e[i]);
    o.y.push_back(y[i]);
    o.strain.push_back(e[i]);
    o.region.push_back(region);
  }
  return o;
}

/// Rows of a non-monotonic strain path that lie on the virgin loading curve (strain above every earlier
/// row); the others belong to unload–reload loops. All rows of a monotonic recording are virgin.
std::vector<char> virginRows(const std::vector<double>& e) {
  std::vector<char> v(e.size(), 1);
  double mx = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < e.size(); ++i) {
    v[i] = e[i] > mx;
    mx = std::max(mx, e[i]);
  }
  return v;
}

/// The loop rows of a curve as "<name>_loop", one region per branch ("loop k unloading|reloading from
/// strain a"), so that noise scales (second differences) and windows stay within a branch.
Observable loopCurve(const std::string& name, const std::string& yl, const std::vector<double>& e, const std::vector<double>& y,
                     const std::vector<char>& virgin, const std::vector<char>& keep) {
  Observable o;
  o.name = name + "_loop";
  o.xLabel = "axial strain";
  o.yLabel = yl + " (unload–reload loops)";
  o.branches = true;
  int loop = 0;
  double from = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (virgin[i]) continue;
    if (i > 0 && virgin[i - 1]) ++loop, from = e[i - 1];
    const bool unloading = i > 0 && e[i] < e[i - 1];
    if (!keep[i]) continue;
    o.x.push_back(e[i]);
    o.y.push_back(y[i]);
    o.strain.push_back(e[i]);
    o.region.push_back(fmt::format("loop {} {} (reversal at strain {:.4g})", loop, unloading ? "unloading" : "reloading", from));
  }
  return o;
}

/// Unloading secant modulus of every unload–reload loop, dσ/dε from the reversal row (the last virgin
/// row) to the loop's lowest strain, as ln(M / 1 Pa); -1 where the stress did not fall.
std::vector<double> loopModuli(const std::vector<double>& e, const std::vector<double>& y, const std::vector<char>& virgin,
                               std::vector<double>* reversalStrain) {
  std::vector<double> out;
  for (std::size_t i = 1; i < e.size(); ++i) {
    if (virgin[i] || !virgin[i - 1]) continue;
    const std::size_t r = i - 1;
    std::size_t v = i;
    for (std::size_t j = i; j < e.size() && !virgin[j]; ++j)
      if (e[j] < e[v]) v = j;
    const double de = e[r] - e[v], ds = y[r] - y[v];
    out.push_back(de > 0 && ds > 0 ? std::log(ds / de) : -1.0);
    if (reversalStrain) reversalStrain->push_back(e[r]);
  }
  return out;
}

}  // namespace

ObservableSet extractObservables(const Recording& rec, const ObservableOptions& opt, const Recording* maskFrom) {
  const Recording& m = maskFrom ? *maskFrom : rec;
  ObservableSet out;
  const Table& L = rec.load;
  const auto& e = L.col("axial_strain");
  const double area = rec.setup.area();
  // virgin loading rows keep the observables' names; unload–reload rows (non-monotonic path) become
  // "<name>_loop" observables (monotonic recordings: all rows virgin, nothing changes)
  const std::vector<char> all = virginRows(e);
  const bool loops = std::find(all.begin(), all.end(), 0) != all.end();
  const std::vector<char> every(e.size(), 1);
  auto addLoop = [&](const std::string& name, const std::string& yl, const std::vector<double>& y) {
    if (!loops) return;
    Observable o = loopCurve(name, yl, e, y, all, every);
    if (!o.y.empty()) out[o.name] = std::move(o);
  };
  auto topStress = [&](const Recording& r) -> std::vector<double> {
    if (r.load.has("top_force")) {
      std::vector<double> s = r.load.col("top_force");
      for (double& v : s) v /= area;
      return s;
    }
    if (r.load.has("axial_stress")) return r.load.col("axial_stress");
    return {};
  };
  std::vector<double> top = topStress(rec), mTop = topStress(m);
  if (!top.empty() && top.size() == e.size()) {
    out["axial_stress"] = curve("axial_stress", "axial stress (top platen), Pa", e, top, all, "top platen");
    addLoop("axial_stress", "axial stress (top platen), Pa", top);
    if (loops && mTop.size() == e.size()) {
      // the Hertz signature: how the unloading modulus grows with the reversal stress (σ^{1/3} vs σ^0)
      std::vector<double> at;
      const std::vector<double> lm = loopModuli(e, top, all, &at), mm = loopModuli(e, mTop, virginRows(m.load.col("axial_strain")), nullptr);
      Observable o;
      o.name = "loop_modulus";
      o.xLabel = "axial strain at the reversal";
      o.yLabel = "ln(unloading secant modulus / Pa)";
      o.logValued = true;
      for (std::size_t k = 0; k < lm.size() && k < mm.size(); ++k) {
        if (mm[k] < 0) continue;  // the recording's stress did not fall on this loop
        o.x.push_back(at[k]);
        o.y.push_back(lm[k] < 0 ? 0.0 : lm[k]);
        o.strain.push_back(at[k]);
        o.region.push_back(fmt::format("loop {} (reversal at strain {:.4g})", k + 1, at[k]));
      }
      if (!o.y.empty()) out[o.name] = std::move(o);
    }
  }
  if (L.has("bottom_force") && m.load.has("bottom_force")) {
    std::vector<double> b = L.col("bottom_force");
    for (double& v : b) v /= area;
    out["bottom_stress"] = curve("bottom_stress", "bottom-platen stress, Pa", e, b, all, "bottom platen");
    addLoop("bottom_stress", "bottom-platen stress, Pa", b);
    if (!top.empty() && m.load.has("top_force")) {
      double mx = 0;
      for (double v : mTop) mx = std::max(mx, v);
      std::vector<char> keep(e.size(), 0);
      std::vector<double> r(e.size(), 0.0);
      const auto& mb = m.load.col("bottom_force");
      for (std::size_t i = 0; i < e.size(); ++i) {
        keep[i] = all[i] && mTop[i] > opt.ratioMinFraction * mx && std::isfinite(mb[i] / m.load.col("top_force")[i]);
        r[i] = top[i] != 0 ? b[i] / top[i] : 1.0;
      }
      out["force_ratio"] = curve("force_ratio", "bottom / top force", e, r, keep, "bottom vs top platen");
    }
  }
  for (const char* c : {"lateral_stress", "deviator_stress", "volumetric_strain", "fractured_fraction"})
    if (L.has(c) && m.load.has(c)) {
      out[c] = curve(c, c, e, L.col(c), all, "whole specimen");
      addLoop(c, c, L.col(c));
    }

  // grain fields from the scans (binned on the recording's scan 0)
  if (m.scans.size() >= 2 && rec.scans.size() == m.scans.size()) {
    const Scan& m0 = m.scans.front();
    const double H = rec.setup.specimenHeight(), z0b = rec.setup.shape == "cylinder" ? rec.setup.bottomZ : rec.setup.boxMin[2];
    const double Rl = 0.5 * rec.setup.diameter();
    double cx = 0, cy = 0;
    if (rec.setup.shape == "box") cx = 0.5 * (rec.setup.boxMin[0] + rec.setup.boxMax[0]), cy = 0.5 * (rec.setup.boxMin[1] + rec.setup.boxMax[1]);
    struct Bin { int h, r; };
    std::unordered_map<long, Bin> bins;
    for (const ScanGrain& g : m0.grains) {
      int hb = std::clamp(static_cast<int>((g.z - z0b) / H * opt.heightBins), 0, opt.heightBins - 1);
      double rr = std::hypot(g.x - cx, g.y - cy) / Rl;
      int rb = std::clamp(static_cast<int>(rr * rr * opt.radiusBins), 0, opt.radiusBins - 1);  // equal-area rings
      bins[g.id] = {hb, rb};
    }
    std::unordered_map<long, const ScanGrain*> g0;
    for (const ScanGrain& g : rec.scans.front().grains) g0[g.id] = &g;
    Observable uzh{"uz_by_height", "z0 / H", "u_z / platen displacement", {}, {}, {}, {}, true};
    Observable uzr{"uz_by_radius", "(r0 / R)^2", "u_z / platen displacement", {}, {}, {}, {}, true};
    Observable rotm{"rotation_mean", "axial strain", "mean rotation angle, rad", {}, {}, {}, {}, false};
    Observable roth{"rotation_by_height", "z0 / H", "mean rotation angle, rad", {}, {}, {}, {}, true};
    Observable frh{"fractured_by_height", "z0 / H", "fractured fraction", {}, {}, {}, {}, true};
    const bool rot = m.scans[1].hasOrientation && rec.scans[1].hasOrientation;
    const bool frac = m.scans[1].hasFractured && rec.scans[1].hasFractured;
    for (std::size_t k = 1; k < rec.scans.size(); ++k) {
      const Scan& s = rec.scans[k];
      const double strain = m.scans[k].axialStrain;
      const double delta = strain * H;
      if (!(delta > 0)) continue;
      std::vector<double> sh(opt.heightBins, 0), sr(opt.radiusBins, 0), rh(opt.heightBins, 0), fh(opt.heightBins, 0);
      std::vector<int> nh(opt.heightBins, 0), nr(opt.radiusBins, 0);
      // membership counted on the mask recording so both sides use the same grains
      std::unordered_map<long, char> present;
      for (const ScanGrain& g : m.scans[k].grains) present[g.id] = 1;
      double rsum = 0;
      int rn = 0;
      for (const ScanGrain& g : s.grains) {
        auto b = bins.find(g.id);
        auto o = g0.find(g.id);
        if (b == bins.end() || o == g0.end() || !present.count(g.id)) continue;
        double uz = (g.z - o->second->z) / delta;
        sh[b->second.h] += uz, nh[b->second.h]++;
        sr[b->second.r] += uz, nr[b->second.r]++;
        if (rot) {
          double a = rotationAngle(g.qw, g.qx, g.qy, g.qz);
          rh[b->second.h] += a, rsum += a, ++rn;
        }
        if (frac) fh[b->second.h] += g.fractured;
      }
      for (int h = 0; h < opt.heightBins; ++h) {
        if (nh[h] < opt.minGrainsPerBin) continue;
        double lo = double(h) / opt.heightBins, hi = double(h + 1) / opt.heightBins;
        std::string reg = fmt::format("scan {}, z/H {:.2f}-{:.2f}", k, lo, hi);
        uzh.x.push_back(0.5 * (lo + hi)), uzh.y.push_back(sh[h] / nh[h]), uzh.strain.push_back(strain), uzh.region.push_back(reg);
        if (rot) roth.x.push_back(0.5 * (lo + hi)), roth.y.push_back(rh[h] / nh[h]), roth.strain.push_back(strain), roth.region.push_back(reg);
        if (frac) frh.x.push_back(0.5 * (lo + hi)), frh.y.push_back(fh[h] / nh[h]), frh.strain.push_back(strain), frh.region.push_back(reg);
      }
      for (int r = 0; r < opt.radiusBins; ++r) {
        if (nr[r] < opt.minGrainsPerBin) continue;
        double lo = double(r) / opt.radiusBins, hi = double(r + 1) / opt.radiusBins;
        uzr.x.push_back(0.5 * (lo + hi)), uzr.y.push_back(sr[r] / nr[r]), uzr.strain.push_back(strain);
        uzr.region.push_back(fmt::format("scan {}, (r/R)^2 {:.2f}-{:.2f}", k, lo, hi));
      }
      if (rot && rn > 0) rotm.x.push_back(strain), rotm.y.push_back(rsum / rn), rotm.strain.push_back(strain), rotm.region.push_back(fmt::format("scan {}", k));
    }
    if (!uzh.y.empty()) out[uzh.name] = uzh;
    if (!uzr.y.empty()) out[uzr.name] = uzr;
    if (!rotm.y.empty()) out[rotm.name] = rotm;
    if (!roth.y.empty()) out[roth.name] = roth;
    if (!frh.y.empty()) out[frh.name] = frh;
  }
  return out;
}

}  // namespace grainlab::diagnose
