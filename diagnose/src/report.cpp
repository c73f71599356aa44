#include "grainlab/diagnose/report.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <sstream>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"

namespace grainlab::diagnose {
namespace fs = std::filesystem;

namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '<') o += "&lt;";
    else if (ch == '>') o += "&gt;";
    else if (ch == '&') o += "&amp;";
    else o += ch;
  }
  return o;
}

std::string gpEsc(const std::string& s) {
  std::string o;
  for (char ch : s) o += (ch == '"' || ch == '\\') ? '\'' : (ch == '_' ? ' ' : ch);
  return o;
}

const Observable* find(const ObservableSet& s, const std::string& n) {
  auto it = s.find(n);
  return it == s.end() ? nullptr : &it->second;
}

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : "NaN"; }

}  // namespace

int writeDiagnosisOutputs(const Diagnosis& d, const std::string& outDir, const ReportOptions& opt) {
  ensureDirectory(outDir);
  writeJsonAtomic((fs::path(outDir) / "diagnosis.json").string(), diagnosisJson(d));
  ensureDirectory((fs::path(outDir) / "plots").string());
  std::string gp = "set terminal pngcairo size 760,480 font 'Sans,10'\nset grid\nset key outside bottom center horizontal\n";
  std::vector<std::pair<std::string, std::string>> figures;  // png, caption
  std::set<std::string> all = d.compared;
  all.insert(d.notCompared.begin(), d.notCompared.end());
  for (const std::string& name : all) {
    const Observable* R = find(d.recorded, name);
    if (!R) continue;
    const Observable* B = d.compared.count(name) ? find(d.baselineObs, name) : nullptr;
    const Observable* F = d.compared.count(name) ? find(d.finalObs, name) : nullptr;
    std::ostringstream dat;
    int blocks = 0;
    double lastStrain = std::nan("");
    for (std::size_t i = 0; i < R->y.size(); ++i) {
      if (R->isProfile && R->strain[i] != lastStrain) {
        if (i) dat << "\n\n";
        ++blocks;
        lastStrain = R->strain[i];
      }
      dat << num(R->x[i]) << ' ' << num(R->y[i]) << ' ' << (B && i < B->y.size() ? num(B->y[i]) : "NaN") << ' '
          << (F && i < F->y.size() ? num(F->y[i]) : "NaN") << ' ' << num(R->strain[i]) << '\n';
    }
    writeTextFileAtomic((fs::path(outDir) / "plots" / (name + ".dat")).string(), dat.str());
    gp += fmt::format("set output 'plots/{0}.png'\nset title \"{1}\"\nset xlabel \"{2}\"\nset ylabel \"{3}\"\n", name, gpEsc(name),
                      gpEsc(R->xLabel), gpEsc(R->yLabel));
    if (R->isProfile) {
      gp += fmt::format(
          "plot for [i=0:{0}] 'plots/{1}.dat' index i u 1:2 w p pt 7 lc i+1 title sprintf('recorded, scan %d', i+1)", blocks - 1, name);
      if (B) gp += fmt::format(", for [i=0:{0}] 'plots/{1}.dat' index i u 1:3 w l dt 2 lc i+1 title 'baseline'", blocks - 1, name);
      if (F) gp += fmt::format(", for [i=0:{0}] 'plots/{1}.dat' index i u 1:4 w l lw 2 lc i+1 title 'final'", blocks - 1, name);
    } else {
      gp += fmt::format("plot 'plots/{0}.dat' u 1:2 w p pt 7 ps 0.5 lc rgb 'black' title 'recorded'", name);
      if (B) gp += fmt::format(", '' u 1:3 w l dt 2 lw 2 lc rgb '#d62728' title 'calibrated baseline'");
      if (F) gp += fmt::format(", '' u 1:4 w l lw 2 lc rgb '#1f77b4' title 'final model'");
    }
    gp += "\n";
    figures.push_back({"plots/" + name + ".png",
                       d.compared.count(name) ? "recorded vs calibrated baseline vs final model"
                                              : "recorded only: the forward model does not predict this observable"});
    // residual of the baseline with the located mismatch shaded
    if (d.baseline.misfit.per.count(name)) {
      const ObservableScore& sc = d.baseline.misfit.per.at(name);
      const ObservableScore* fs = d.final.misfit.per.count(name) ? &d.final.misfit.per.at(name) : nullptr;
      std::ostringstream rd;
      for (std::size_t i = 0; i < sc.residual.size(); ++i)
        if (sc.used[i])
          rd << num(R->isProfile ? R->strain[i] + 0.004 * (R->x[i] - 0.5) : R->x[i]) << ' ' << num(sc.residual[i]) << ' '
             << (fs ? num(fs->residual[i]) : "NaN") << '\n';
      writeTextFileAtomic((fs::path(outDir) / "plots" / (name + "_residual.dat")).string(), rd.str());
      gp += fmt::format("set output 'plots/{0}_residual.png'\nset title \"normalised residual (model - recorded)/s, {1}\"\n", name, gpEsc(name));
      gp += "set xlabel 'axial strain'\nset ylabel 'residual / scale'\nunset object\n";
      int obj = 1;
      for (const auto& m : d.mismatches)
        if (m.observable == name) {
          double lo = m.strainLo, hi = m.strainHi;
          if (hi - lo < 1e-4) lo -= 0.002, hi += 0.002;
          gp += fmt::format("set object {} rect from {},graph 0 to {},graph 1 fc rgb '#ffbbbb' fs solid 0.4 noborder behind\n", obj++, lo, hi);
        }
      gp += fmt::format("plot 'plots/{0}_residual.dat' u 1:2 w lp pt 7 ps 0.4 lc rgb '#d62728' title 'baseline', '' u 1:3 w lp pt 5 ps 0.4 "
                        "lc rgb '#1f77b4' title 'final', {1} w l dt 3 lc rgb 'gray' title 'severity threshold', -{1} w l dt 3 lc rgb 'gray' notitle\n"
                        "unset object\n",
                        name, 3.0);
      figures.push_back({"plots/" + name + "_residual.png",
                         "normalised residual of the calibrated baseline and of the final model; shaded: located mismatch"});
    }
  }
  // rotation histogram of the last scan (recorded)
  if (d.recorded.count("rotation_mean") && !d.experimentDir.empty()) {
    try {
      Recording rec = readRecording(d.experimentDir);
      const Scan& last = rec.scans.back();
      std::ostringstream h;
      for (const auto& g : last.grains) h << num(rotationAngle(g.qw, g.qx, g.qy, g.qz)) << '\n';
      writeTextFileAtomic((fs::path(outDir) / "plots" / "rotation_hist.dat").string(), h.str());
      gp += "set output 'plots/rotation_hist.png'\nset title 'grain rotation angles, last scan (recorded)'\nset xlabel 'rotation angle, rad'\n"
            "set ylabel 'grains'\nbw=0.01\nbin(x)=bw*floor(x/bw)+bw/2\nset style fill solid 0.6\n"
            "plot 'plots/rotation_hist.dat' u (bin($1)):(1.0) smooth freq w boxes lc rgb '#2ca02c' title 'recorded'\nset style fill empty\n";
      figures.push_back({"plots/rotation_hist.png", "rotation statistics of the recording (last scan)"});
    } catch (const Error&) {
    }
  }
  // candidate ranking bar chart
  {
    std::ostringstream rk;
    int i = 0;
    for (const auto& r : d.ranking) rk << i++ << " \"" << r.name << "\" " << num(r.testable ? 100 * r.predictedGain : 0) << '\n';
    writeTextFileAtomic((fs::path(outDir) / "plots" / "ranking.dat").string(), rk.str());
    gp += "set output 'plots/ranking.png'\nset title 'candidate effects: predicted share of the misfit removed'\nset xlabel ''\n"
          "set ylabel 'predicted gain, %'\nset style fill solid 0.7\nset boxwidth 0.6\nset xtics rotate by -30\n"
          "plot 'plots/ranking.dat' u 1:3:xtic(2) w boxes lc rgb '#9467bd' notitle\nset xtics norotate\nset style fill empty\n";
    figures.push_back({"plots/ranking.png", "candidate ranking (first round)"});
  }
  writeTextFileAtomic((fs::path(outDir) / "plots.gp").string(), gp);
  int drawn = 0;
  std::string plotNote;
  if (opt.plots) {
    std::string cmd = fmt::format("cd '{}' && {} plots.gp > plots.log 2>&1", outDir, opt.gnuplot);
    int rc = std::system(cmd.c_str());
    if (rc != 0) plotNote = fmt::format("gnuplot failed (exit {}); see plots.log. Plot data are in plots/*.dat.", rc);
    for (auto& f : figures)
      if (fs::exists(fs::path(outDir) / f.first)) ++drawn;
  } else {
    plotNote = "plots disabled";
  }

  // HTML
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset='utf-8'><title>grainlab diagnosis</title><style>"
       "body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:4px 8px;font-size:13px;vertical-align:top}th{background:#eee}"
       ".kept{background:#dfd}.rej{background:#fee}img{max-width:100%}</style></head><body>\n";
  h << "<h1>grainlab diagnosis</h1>\n<p><b>Recording:</b> " << esc(d.experimentDir) << " (" << esc(d.setup.test)
    << ")<br><b>Forward model:</b> " << esc(d.simulator) << "<br><b>Starting model:</b> " << esc(d.modelSource) << "</p>\n";
  h << "<h2>In plain words</h2>\n<p>" << esc(d.summary) << "</p>\n";
  h << "<h2>Missing physics</h2>\n";
  if (d.missing.empty()) h << "<p>None: <code>missing_physics = []</code>.</p>\n";
  else {
    h << "<table><tr><th>effect</th><th>parameters (±1σ)</th><th>misfit before → after</th><th>evidence</th><th>selection</th></tr>\n";
    for (const auto& m : d.missing) {
      h << "<tr class='kept'><td>" << esc(m.name) << "</td><td>";
      for (auto& [n, v] : m.parameters) {
        h << esc(n) << " = " << num(v);
        if (m.sigma.count(n) && std::isfinite(m.sigma.at(n))) h << " ± " << num(m.sigma.at(n));
        h << "<br>";
      }
      h << "</td><td>" << num(m.misfitBefore) << " → " << num(m.misfitAfter) << "</td><td>" << esc(m.evidence) << "</td><td>"
        << esc(m.selection) << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  h << "<h2>Located mismatches (calibrated baseline)</h2>\n";
  if (d.mismatches.empty()) h << "<p>No window or region with severity above the threshold.</p>\n";
  else {
    h << "<table><tr><th>observable</th><th>where</th><th>strain range</th><th>severity</th><th>direction</th></tr>\n";
    for (const auto& m : d.mismatches)
      h << "<tr><td>" << esc(m.observable) << "</td><td>" << esc(m.where) << "</td><td>" << num(m.strainLo) << " – " << num(m.strainHi)
        << "</td><td>" << fmt::format("{:.2f}", m.severity) << "</td><td>" << (m.meanResidual > 0 ? "model high" : "model low")
        << "</td></tr>\n";
    h << "</table>\n";
  }
  h << "<h2>Candidate ranking</h2>\n<table><tr><th>effect</th><th>predicted gain</th><th>reason</th><th>fit and selection</th></tr>\n";
  for (const auto& r : d.ranking)
    h << "<tr class='" << (r.kept ? "kept" : (r.tried ? "rej" : "")) << "'><td>" << esc(r.name) << "</td><td>"
      << (r.testable ? fmt::format("{:.1f} %", 100 * r.predictedGain) : "—") << "</td><td>" << esc(r.reason) << "</td><td>"
      << esc(r.tried ? r.selection : "not fitted") << "</td></tr>\n";
  h << "</table>\n";
  h << "<h2>Parameters</h2>\n<table><tr><th>parameter</th><th>baseline (±1σ)</th><th>final (±1σ)</th></tr>\n";
  std::set<std::string> names;
  for (auto& [n, v] : d.baseline.state.params) names.insert(n);
  for (auto& [n, v] : d.final.state.params) names.insert(n);
  auto cell = [](const FitResult& f, const std::string& n) {
    auto it = f.state.params.find(n);
    if (it == f.state.params.end()) return std::string("—");
    std::string s = num(it->second);
    auto sg = f.sigma.find(n);
    if (sg != f.sigma.end()) s += std::isfinite(sg->second) ? " ± " + num(sg->second) : " (not identifiable)";
    else s += " (fixed)";
    return s;
  };
  for (auto& n : names) h << "<tr><td>" << esc(n) << "</td><td>" << cell(d.baseline, n) << "</td><td>" << cell(d.final, n) << "</td></tr>\n";
  h << "</table>\n<h2>Misfit per observable</h2>\n<table><tr><th>observable</th><th>baseline</th><th>final</th><th>reduction</th></tr>\n";
  for (auto& [n, o] : d.baseline.misfit.per) {
    double f = d.final.misfit.per.count(n) ? d.final.misfit.per.at(n).misfit : NAN;
    h << "<tr><td>" << esc(n) << "</td><td>" << num(o.misfit) << "</td><td>" << num(f) << "</td><td>"
      << (f > 0 ? fmt::format("{:.1f}×", o.misfit / f) : "—") << "</td></tr>\n";
  }
  h << "<tr><th>total</th><th>" << num(d.baseline.misfit.total) << "</th><th>" << num(d.final.misfit.total) << "</th><th>"
    << (d.final.misfit.total > 0 ? fmt::format("{:.1f}×", d.baseline.misfit.total / d.final.misfit.total) : "—") << "</th></tr></table>\n";
  if (!d.notCompared.empty())
    h << "<p>Recorded but not predicted by the forward model (shown, not scored): " << esc(fmt::format("{}", fmt::join(d.notCompared, ", ")))
      << ".</p>\n";
  h << "<h2>Plots</h2>\n";
  if (!plotNote.empty()) h << "<p>" << esc(plotNote) << "</p>\n";
  for (auto& f : figures)
    if (fs::exists(fs::path(outDir) / f.first)) h << "<figure><img src='" << f.first << "'><figcaption>" << esc(f.second) << "</figcaption></figure>\n";
  h << fmt::format("<p><small>{} simulations, {} cache hits, {} threads, {:.1f} s.</small></p>\n", d.simulations, d.cacheHits, d.threads,
                   d.runtimeSeconds);
  h << "</body></html>\n";
  writeTextFileAtomic((fs::path(outDir) / "report.html").string(), h.str());
  return drawn;
}

}  // namespace grainlab::diagnose
