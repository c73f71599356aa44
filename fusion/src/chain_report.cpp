// HTML + PNG report of the synthetic fusion chain (core/report.h, core/plot.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include <fmt/format.h>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/core/plot.h"
#include "grainlab/core/report.h"
#include "grainlab/fusion/fusion_io.h"
#include "grainlab/fusion/synthetic_chain.h"

namespace grainlab::fusion {
namespace {

std::string num(double v, int prec = 3) { return fmt::format("{:.{}g}", v, prec); }

/// x–z projection of the force network: one segment per contact (grain a centroid -> grain b
/// centroid, or -> the contact point on a wall), line width by force class (quartiles of the truth).
Plot networkPlot(const std::string& title, const ChainResult& r, const std::vector<Vec3>& forces,
                 const std::vector<double>& classBounds) {
  Plot p(title, "x (mm)", "z (mm)");
  p.size(700, 700).keyPosition("outside bottom");
  const char* colors[4] = {"#c6dbef", "#6baed6", "#2171b5", "#08306b"};
  const double widths[4] = {0.5, 1.2, 2.4, 4.0};
  bool titled[4] = {false, false, false, false};
  for (std::size_t k = 0; k < r.contacts.size(); ++k) {
    const double f = forces[k].norm();
    if (!(f > 0)) continue;
    int cls = 0;
    while (cls < 3 && f > classBounds[cls]) ++cls;
    const ForceContact& c = r.contacts[k];
    const Vec3 a = r.grains[c.a].centroid;
    const Vec3 b = c.b >= 0 ? r.grains[c.b].centroid : c.point;
    PlotSeries s;
    s.x = {a.x() * 1e3, b.x() * 1e3};
    s.y = {a.z() * 1e3, b.z() * 1e3};
    s.color = colors[cls];
    s.width = widths[cls];
    if (!titled[cls]) {
      static const char* names[4] = {"|f| < q25 (truth)", "q25-q50", "q50-q75", "> q75"};
      s.title = names[cls];
      titled[cls] = true;
    }
    p.add(std::move(s));
  }
  return p;
}

}  // namespace

std::string writeChainReport(const std::string& dir, const ChainResult& r, const std::string& title) {
  if (!gnuplotAvailable())
    throw Error(Error::Info{ErrorKind::Io, dir, "gnuplot", "not found", "the chain report renders its plots with gnuplot",
                            "gnuplot on PATH"});
  std::filesystem::create_directories(dir);
  const ForceSolution& s = r.solution;
  // per-contact table: estimate and truth
  {
    std::string csv = "a,b,boundary,dem_contact,fx,fy,fz,abs_f,true_fx,true_fy,true_fz,true_abs_f,direction_err_deg,identifiable\n";
    for (std::size_t k = 0; k < r.contacts.size(); ++k) {
      const ForceContact& c = r.contacts[k];
      const Vec3& e = s.force[k];
      const Vec3& t = r.trueForce[k];
      const double ang = (e.norm() > 0 && t.norm() > 0)
                             ? std::acos(std::clamp(e.dot(t) / (e.norm() * t.norm()), -1.0, 1.0)) * 180 / std::numbers::pi
                             : -1.0;
      csv += fmt::format("{},{},{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.6g},{}\n", c.a, c.b,
                         c.boundary, r.contactToDem[k], e.x(), e.y(), e.z(), e.norm(), t.x(), t.y(), t.z(), t.norm(), ang,
                         static_cast<int>(s.identifiable[k]));
    }
    writeTextFileAtomic(dir + "/forces.csv", csv);
  }
  writeForceNetworkVtp(dir + "/network_inferred.vtp", r.grains, r.contacts, s.force, s.identifiable);
  writeForceNetworkVtp(dir + "/network_true.vtp", r.grains, r.contacts, r.trueForce);

  // 1. inferred vs true magnitudes
  std::vector<double> tx, ey, ang, tmag;
  double fmax = 0;
  for (std::size_t k = 0; k < r.contacts.size(); ++k) {
    if (r.contactToDem[k] < 0) continue;
    const Vec3& e = s.force[k];
    const Vec3& t = r.trueForce[k];
    tx.push_back(t.norm());
    ey.push_back(e.norm());
    tmag.push_back(t.norm());
    fmax = std::max({fmax, t.norm(), e.norm()});
    ang.push_back(e.norm() > 0 ? std::acos(std::clamp(e.dot(t) / (e.norm() * t.norm()), -1.0, 1.0)) * 180 / std::numbers::pi
                               : 180.0);
  }
  {
    Plot p("Contact force magnitudes: inversion vs DEM truth", "DEM |f| (N)", "inferred |f| (N)");
    PlotSeries pts{"contacts found by CT", tx, ey, "points"};
    p.add(pts);
    PlotSeries line{"y = x", {0, fmax}, {0, fmax}, "lines"};
    line.color = "#d62728";
    p.add(line);
    std::vector<double> fx, fy;
    for (std::size_t k = 0; k < r.contacts.size(); ++k)
      if (r.contactToDem[k] < 0) { fx.push_back(0); fy.push_back(s.force[k].norm()); }
    if (!fx.empty()) {
      PlotSeries fs{"false CT contacts (true |f| = 0)", fx, fy, "points"};
      fs.color = "#ff7f0e";
      p.add(fs);
    }
    p.render(dir + "/magnitudes");
  }
  // 2. direction-error histogram
  {
    auto [c, n] = histogram(ang, 36, 0, 90);
    Plot p("Direction error of the inferred contact forces", "angle to the DEM force (deg)", "contacts");
    p.add(PlotSeries{"found contacts", c, n, "boxes"});
    p.render(dir + "/direction_error");
  }
  // 3. force networks, same classes (quartiles of the truth)
  std::vector<double> q = tmag;
  std::sort(q.begin(), q.end());
  const std::vector<double> bounds = q.empty() ? std::vector<double>{0, 0, 0}
                                                : std::vector<double>{q[q.size() / 4], q[q.size() / 2], q[3 * q.size() / 4]};
  networkPlot("Force network, DEM truth (x-z projection)", r, r.trueForce, bounds).render(dir + "/network_true");
  networkPlot("Force network, inferred from CT + 3DXRD (x-z projection)", r, s.force, bounds).render(dir + "/network_inferred");

  HtmlReport h(title);
  h.paragraph(
      "Synthetic specimen with DEM truth: a grainlab DEM oedometer state (random polydisperse spheres, Hertz-Mindlin, "
      "relaxed) is imaged (rasterised CT volume, blur, noise -> segmentation -> grains + contacts) and diffracted (quartz, "
      "random orientations, Love-Weber stress -> lattice strain -> simulated spots -> fitted strain -> stress); CT and "
      "diffraction grains are matched, and every contact force is inferred (Love-Weber stress, exact force and moment "
      "balance, platen loads, Coulomb cones) and compared with the DEM's own contact forces.");
  h.heading("Key numbers");
  int ident = 0;
  for (auto v : s.identifiable) ident += v;
  h.keyValues({
      {"DEM grains / CT labels / labels mapped to a DEM grain", fmt::format("{} / {} / {}", r.demGrains, r.ctGrains, r.ctGrainsMapped)},
      {"DEM contacts (non-zero) / CT contacts found / false CT contacts", fmt::format("{} / {} / {}", r.contactsTrue, r.contactsFound, r.contactsFalse)},
      {"median CT normal error (deg)", num(r.normalAngleMedianDeg)},
      {"diffraction grains / matched / correct / wrong", fmt::format("{} / {} / {} / {}", r.xrdGrains, r.match.pairs.size(), r.matchedCorrect, r.matchedWrong)},
      {"fitted strain error RMS", num(r.strainErrorRms)},
      {"median stress sd from the strain fit (MPa)", num(r.stressSigmaMedian / 1e6)},
      {"unknowns / structural nullity / identifiable contacts", fmt::format("{} / {} / {}", s.unknowns, s.nullity, ident)},
      {"ADMM iterations (converged)", fmt::format("{} ({})", s.iterations, s.converged ? "yes" : "no")},
      {"median relative |f| error (found contacts)", num(r.medianRelativeError)},
      {"median direction error (deg)", num(r.medianDirectionErrorDeg)},
      {"top-10 % force overlap", num(r.strongChainOverlap)},
      {"median inferred |f| on false contacts / median true |f|", num(r.falseContactForceRatio)},
      {"chain run time (s)", num(r.seconds)},
  });
  h.figure("magnitudes.png", "Inferred vs true contact force magnitudes (found contacts; false contacts at x = 0).");
  h.figure("direction_error.png", "Histogram of the angle between inferred and true contact forces.");
  h.figure("network_true.png", "DEM force network (line width and colour by force quartile of the truth).");
  h.figure("network_inferred.png", "Inferred force network, same classes.");
  h.paragraph("Files: forces.csv (per CT contact: estimate and truth), network_true.vtp and network_inferred.vtp "
              "(ParaView: Tube filter scaled by force_magnitude).");
  const std::string path = dir + "/report.html";
  h.write(path);
  return path;
}

}  // namespace grainlab::fusion
