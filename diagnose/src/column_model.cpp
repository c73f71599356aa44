#include "grainlab/diagnose/column_model.h"

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "grainlab/core/error.h"

namespace grainlab::diagnose {

namespace {
double param(const ModelState& s, const std::string& n, double fallback) {
  auto it = s.params.find(n);
  return it == s.params.end() ? fallback : it->second;
}
}  // namespace

ColumnModel::ColumnModel(const Recording& rec, ColumnModelOptions options) : mTemplate(rec), mOpt(options) {
  if (rec.setup.test != "oedometer")
    throwValue(rec.dir, "test", rec.setup.test, "the column model reproduces oedometer tests only",
               "oedometer (triaxial/single_particle need the DEM forward model)");
  if (rec.setup.shape != "cylinder")
    throwValue(rec.dir, "specimen.shape", rec.setup.shape, "the column model needs a cylindrical mould", "cylinder");
  mSolid = solidFraction(rec);
  mDiameter = meanDiameter(rec);
  mChi = mOpt.coordination * mSolid / std::numbers::pi;
  mMass = rec.setup.density * std::numbers::pi * mDiameter * mDiameter * mDiameter / 6.0;
  mTemplate.load = Table({"axial_strain"});
  for (double e : rec.load.col("axial_strain")) mTemplate.load.addRow({e});
}

double ColumnModel::janssenRatio(double muWall, double k, double height, double radius) {
  return std::exp(-2.0 * muWall * k * height / radius);
}
double ColumnModel::jakyK(double friction) { return 1.0 - std::sin(std::atan(friction)); }

std::set<std::string> ColumnModel::predicts() const {
  return {"axial_stress", "bottom_stress", "force_ratio", "lateral_stress", "volumetric_strain", "uz_by_height"};
}
std::set<std::string> ColumnModel::supportsEffects() const {
  return {"wall_friction", "gravity", "viscous_damping", "hertz_contact"};
}

std::set<std::string> ColumnModel::faithfulEffects() const { return {"wall_friction", "gravity", "viscous_damping"}; }

std::map<std::string, Simulator::ParamRange> ColumnModel::baselineParameters() const {
  return {
      {"normal_stiffness", {1e2, 1e8, 1e5, true, "N/m", "linear contact normal stiffness kn"}},
      {"densification_strain", {1e-3, 10.0, 0.05, true, "", "column model: strain e_h of fabric stiffening, σ ∝ e(1+e/e_h)"}},
  };
}

Recording ColumnModel::run(const ModelState& st) const {
  const TestSetup& su = mTemplate.setup;
  const bool hertz = st.effects.count("hertz_contact") > 0;
  const double kn = param(st, "normal_stiffness", 1e5);
  const double eh = param(st, "densification_strain", 0.05);
  const double G = param(st, "shear_modulus", 1e9);
  const double friction = param(st, "friction", 0.5);
  const double muW = st.effects.count("wall_friction") ? param(st, "mu_wall", 0.0) : 0.0;
  const double g = st.effects.count("gravity") ? param(st, "g", 9.81) : 0.0;
  const double beta = st.effects.count("viscous_damping") ? param(st, "beta", 0.0) : 0.0;
  for (auto [n, v] : std::initializer_list<std::pair<const char*, double>>{{"normal_stiffness", kn}, {"densification_strain", eh}, {"shear_modulus", G}})
    if (!(v > 0) || !std::isfinite(v)) throwValue("column model", n, fmt::format("{}", v), "must be > 0 and finite");
  const double d = mDiameter;
  const double K = jakyK(friction);
  const double H0 = su.height, R = su.radius;
  const double rhoB = su.density * mSolid;
  // stress-strain law of a slice and its inverse
  const double A = hertz ? mChi * (4.0 / 3.0) * (G / (1 - mOpt.poisson)) * std::sqrt(d / 4.0) / std::sqrt(d) : mChi * kn / d;
  auto law = [&](double e) { return e <= 0 ? 0.0 : A * (hertz ? e * std::sqrt(e) : e) * (1 + e / eh); };
  auto inv = [&](double s) {
    if (s <= 0) return 0.0;
    if (!hertz) return 0.5 * eh * (-1 + std::sqrt(1 + 4 * s / (A * eh)));
    // Newton on e^{3/2}(1 + e/e_h) = s/A from the pure power-law guess (monotone, convex: converges)
    double t = s / A, e = std::min(std::cbrt(t * t), eh * std::pow(t * eh, 0.4));
    for (int it = 0; it < 30; ++it) {
      double r = std::sqrt(e), f = e * r * (1 + e / eh) - t, df = 1.5 * r * (1 + e / eh) + e * r / eh;
      double step = f / df;
      e = std::max(0.5 * e, e - step);
      if (std::abs(step) < 1e-13 * e) break;
    }
    return e;
  };
  const double sigmaV = beta > 0 ? mChi * 2 * beta * std::sqrt(0.5 * mMass * kn) * su.axialStrainRate / d : 0.0;
  const int n = mOpt.slices;
  struct Profile { double top, bottom, lateral; std::vector<double> e; };
  // stress profile through the current height for a given top (static) stress
  auto profile = [&](double sTop, double Hc) {
    Profile p;
    p.e.resize(n);
    const double ds = Hc / n, a = 2 * muW * K / R;
    const double rhoC = rhoB * H0 / Hc;  // current bulk density: the weight is conserved
    double s = sTop, lat = 0;
    for (int j = 0; j < n; ++j) {  // j = 0 at the top
      // exact solution of dσ/ds = −a σ + ρ g over one slice, evaluated at the slice middle and end
      auto adv = [&](double s0, double h) {
        if (a == 0) return s0 + rhoC * g * h;
        double sInf = rhoC * g / a;
        return sInf + (s0 - sInf) * std::exp(-a * h);
      };
      double mid = adv(s, 0.5 * ds);
      p.e[j] = inv(mid);
      lat += K * mid / n;
      s = adv(s, ds);
    }
    p.top = sTop;
    p.bottom = s;
    p.lateral = lat;
    return p;
  };
  auto solve = [&](double strain) {
    const double delta = strain * H0;
    const double Hc = H0 - delta;
    if (muW == 0 && g == 0) {  // uniform column: every slice at the platen strain
      Profile p;
      p.e.assign(n, strain);
      p.top = p.bottom = law(strain);
      p.lateral = K * p.top;
      return p;
    }
    auto shortening = [&](double sTop) {
      Profile p = profile(sTop, Hc);
      double sum = 0;
      for (double e : p.e) sum += e * (H0 / n);
      return sum - delta;
    };
    // bracket, then Illinois regula falsi (shortening is increasing in the top stress)
    double lo = 0, hi = std::max(1.0, law(strain)), flo = shortening(lo), fhi = shortening(hi);
    while (fhi < 0 && hi < 1e15) lo = hi, flo = fhi, hi *= 2, fhi = shortening(hi);
    int side = 0;
    for (int it = 0; it < 100 && hi - lo > 1e-12 * hi; ++it) {
      double m = (lo * fhi - hi * flo) / (fhi - flo);
      if (!(m > lo && m < hi)) m = 0.5 * (lo + hi);
      double fm = shortening(m);
      if (std::abs(fm) <= 1e-14 * delta) { lo = hi = m; break; }
      if (fm < 0) {
        lo = m, flo = fm;
        if (side == -1) fhi *= 0.5;
        side = -1;
      } else {
        hi = m, fhi = fm;
        if (side == 1) flo *= 0.5;
        side = 1;
      }
    }
    return profile(0.5 * (lo + hi), Hc);
  };
  Recording out;
  out.setup = su;
  out.description = name();
  const double area = su.area();
  Table t({"axial_strain", "axial_displacement", "top_force", "bottom_force", "axial_stress", "lateral_stress", "volumetric_strain"});
  for (double e : mTemplate.load.col("axial_strain")) {
    Profile p = solve(e);
    double top = p.top + sigmaV, bot = p.bottom + sigmaV;
    t.addRow({e, e * H0, top * area, bot * area, top, p.lateral, e});
  }
  out.load = std::move(t);
  // scans: grains displaced vertically by the integrated slice strain below them
  for (const Scan& s0 : mTemplate.scans) {
    Scan s;
    s.axialStrain = s0.axialStrain;
    s.hasOrientation = false;
    const Scan& first = mTemplate.scans.front();
    Profile p = solve(s0.axialStrain);
    std::vector<double> cum(n + 1, 0.0);  // displacement at slice boundaries from the bottom
    for (int j = n - 1, b = 1; j >= 0; --j, ++b) cum[b] = cum[b - 1] - p.e[j] * (H0 / n);
    for (const ScanGrain& g0 : first.grains) {
      ScanGrain gg = g0;
      double zf = std::clamp((g0.z - su.bottomZ) / H0, 0.0, 1.0) * n;
      int b = std::min(n - 1, static_cast<int>(zf));
      double w = zf - b;
      gg.z = g0.z + (cum[b] * (1 - w) + cum[b + 1] * w);
      s.grains.push_back(gg);
    }
    out.scans.push_back(std::move(s));
  }
  return out;
}

}  // namespace grainlab::diagnose
