// View scripts, ParaView renders, figures and the report of any run folder (outputs.h, docs/outputs.md).
#include "outputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <set>
#include <unistd.h>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/core/plot.h"
#include "grainlab/core/progress.h"
#include "grainlab/core/report.h"
#include "grainlab/io/vtk.h"
#include "grainlab/xrd/load_series.h"

namespace grainlab::cli {
namespace fs = std::filesystem;

// ================================================================ view scripts
std::string writeSimulationView(const std::string& dir, const std::string& title) {
  const fs::path d(dir);
  io::ParaviewView v;
  v.title = title;
  if (fs::exists(d / "particles.pvd")) {
    v.particles = "particles.pvd";
    v.colourBy = "fractured";
    v.particleOpacity = 0.45;  // force chains and broken bonds inside the specimen stay visible
  }
  if (fs::exists(d / "contacts.pvd")) v.contacts = "contacts.pvd";
  if (fs::exists(d / "broken_bonds.pvd")) v.brokenBonds = "broken_bonds.pvd";
  if (fs::exists(d / "walls.pvd")) v.walls = "walls.pvd";
  if (fs::exists(d / "membrane.pvd")) v.membrane = "membrane.pvd";
  const std::string path = (d / "view.py").string();
  io::writeParaviewScript(path, v);
  return path;
}

std::string writeImageView(const std::string& vtiPath, const std::string& array, const std::string& title) {
  io::ParaviewView v;
  v.title = title;
  v.image = fs::path(vtiPath).filename().string();
  v.imageArray = array;
  const std::string path = io::viewScriptPathFor(vtiPath);
  io::writeParaviewScript(path, v);
  return path;
}

std::string writeSurfaceView(const std::string& vtpPath, const std::string& title) {
  io::ParaviewView v;
  v.title = title;
  v.surfaces = fs::path(vtpPath).filename().string();
  const std::string path = io::viewScriptPathFor(vtpPath);
  io::writeParaviewScript(path, v);
  return path;
}

std::string writeSpheresView(const std::string& vtuPath, const std::string& colourBy, const std::string& title) {
  io::ParaviewView v;
  v.title = title;
  v.particles = fs::path(vtuPath).filename().string();
  v.colourBy = colourBy;
  const std::string path = io::viewScriptPathFor(vtuPath);
  io::writeParaviewScript(path, v);
  return path;
}

std::string writePackView(const std::string& dir, const std::string& title) {
  io::ParaviewView v;
  v.title = title;
  v.particles = "agglomerate.vtp";  // sphere centres with a radius point array, bonds as lines
  v.colourBy = "coordination";
  v.particleOpacity = 0.35;
  v.bonds = "agglomerate.vtp";
  const std::string path = (fs::path(dir) / "view.py").string();
  io::writeParaviewScript(path, v);
  return path;
}

// ================================================================ renders
namespace {

std::string shellQuote(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'') o += "'\\''";
    else o += c;
  }
  return o + "'";
}

bool onPath(const std::string& prog) {
  return std::system(("command -v " + prog + " >/dev/null 2>&1").c_str()) == 0;
}

/// ParaView's Python modules: GRAINLAB_PV_PYTHON, else the private copy of scripts/setup (python3-paraview
/// conflicts with libvtk9-dev, so it is unpacked, not installed), else "" when `import paraview` works.
std::string paraviewPythonPath(bool* found) {
  *found = false;
  if (const char* e = std::getenv("GRAINLAB_PV_PYTHON"); e && *e) {
    *found = fs::is_directory(fs::path(e) / "paraview");
    return e;
  }
  std::string cache;
  if (const char* c = std::getenv("GRAINLAB_CACHE"); c && *c) cache = c;
  else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) cache = std::string(x) + "/grainlab";
  else if (const char* h = std::getenv("HOME"); h && *h) cache = std::string(h) + "/.cache/grainlab";
  const std::string p = cache + "/paraview-python/root/usr/lib/python3/dist-packages";
  if (!cache.empty() && fs::is_directory(fs::path(p) / "paraview")) {
    *found = true;
    return p;
  }
  *found = std::system("python3 -c 'import paraview' >/dev/null 2>&1") == 0;
  return {};
}

// pvbatch driver: runs each view script as __main__ with --screenshot, in a fresh session each time.
constexpr const char* kDriver = R"PY(import os, runpy, sys
from paraview import simple as pv
jobs = [l.rstrip('\n').split('\t') for l in open(sys.argv[1]) if l.strip()]


def reset():
    """Deletes every view and pipeline object so that each view script starts from an empty session."""
    for v in list(pv.GetViews()):
        pv.Delete(v)
    for _ in range(20):
        left = list(pv.GetSources().values())
        if not left:
            break
        for s in left:
            try:
                pv.Delete(s)
            except Exception:  # still has consumers: deleted in a later pass
                pass


for script, png in jobs:
    try:
        reset()
        sys.argv = [script, '--screenshot', png]
        runpy.run_path(script, run_name='__main__')
        print('RENDERED', png, flush=True)
    except Exception as e:  # one failed view must not stop the others
        print('FAILED', script, repr(e), flush=True)
)PY";

}  // namespace

std::string paraviewRenderUnavailable() {
  if (std::getenv("GRAINLAB_NO_RENDER")) return "GRAINLAB_NO_RENDER is set";
  if (!onPath("pvbatch")) return "pvbatch not found (Debian package paraview)";
  bool found = false;
  paraviewPythonPath(&found);
  if (!found) return "ParaView's Python modules not found (scripts/setup unpacks python3-paraview privately)";
  const char* disp = std::getenv("DISPLAY");
  if (!(disp && *disp) && !onPath("xvfb-run")) return "no $DISPLAY and no xvfb-run (Debian package xvfb)";
  return {};
}

std::vector<std::string> renderViewScripts(const std::vector<RenderJob>& jobs, std::string* log) {
  std::vector<std::string> done;
  if (jobs.empty()) return done;
  if (std::string why = paraviewRenderUnavailable(); !why.empty()) {
    if (log) *log = why;
    return done;
  }
  bool found = false;
  const std::string pvpy = paraviewPythonPath(&found);
  // temporaries in a private folder; each PNG is rendered to a temporary name and renamed when complete
  char tmpl[] = "/tmp/grainlab-render-XXXXXX";
  if (!::mkdtemp(tmpl)) {
    if (log) *log = "cannot create a temporary folder";
    return done;
  }
  const fs::path tmp(tmpl);
  writeTextFileAtomic((tmp / "driver.py").string(), kDriver);
  const char* disp = std::getenv("DISPLAY");
  const bool xvfb = !(disp && *disp);
  std::vector<std::size_t> todo(jobs.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) todo[i] = i;
  std::string text;
  // A pvbatch that dies before a job printed RENDERED/FAILED (an X server that was not ready, or
  // pvbatch's abort at exit) leaves that job and the later ones: they are run again, twice at most.
  for (int attempt = 0; attempt < 3 && !todo.empty(); ++attempt) {
    std::string list;
    for (std::size_t i : todo)
      list += fs::absolute(jobs[i].script).string() + "\t" + (tmp / fmt::format("render_{}.png", i)).string() + "\n";
    writeTextFileAtomic((tmp / "jobs.txt").string(), list);
    std::string cmd = "cd " + shellQuote(tmp.string()) + " && ";
    if (!pvpy.empty()) cmd += "PYTHONPATH=" + shellQuote(pvpy) + "${PYTHONPATH:+:$PYTHONPATH} ";
    cmd += "timeout " + std::to_string(60 + 60 * todo.size()) + " ";
    if (xvfb) cmd += "xvfb-run -a -s '-screen 0 1280x1024x24' ";
    cmd += "pvbatch --force-offscreen-rendering driver.py jobs.txt > log.txt 2>&1";
    (void)std::system(cmd.c_str());
    std::string out;
    try {
      out = readTextFile((tmp / "log.txt").string());
    } catch (const Error&) {
    }
    text += out;
    std::vector<std::size_t> again;
    for (std::size_t i : todo) {
      const std::string t = (tmp / fmt::format("render_{}.png", i)).string();
      std::error_code ec;
      if (fs::exists(t) && fs::file_size(t, ec) > 100 && out.find("RENDERED " + t) != std::string::npos) {
        fs::rename(t, jobs[i].png, ec);
        if (ec) fs::copy_file(t, jobs[i].png, fs::copy_options::overwrite_existing, ec);
        if (!ec) done.push_back(jobs[i].png);
      } else if (out.find("FAILED " + fs::absolute(jobs[i].script).string()) == std::string::npos) {
        again.push_back(i);
      }
    }
    todo = again;
  }
  if (log) *log = text;
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return done;
}

// ================================================================ report
namespace {

std::string num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "n/a";
  return fmt::format("{:.{}g}", v, digits);
}
std::string jsonText(const Json& v) {
  if (v.is_number_float()) return num(v.get<double>(), 6);
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}
std::vector<double> scaled(std::vector<double> v, double f) {
  for (auto& x : v) x *= f;
  return v;
}
/// First line of a text file ("" if unreadable).
std::string headerLine(const fs::path& p) {
  std::ifstream in(p);
  std::string l;
  std::getline(in, l);
  if (!l.empty() && l.back() == '\r') l.pop_back();
  return l;
}
std::set<std::string> headerColumns(const fs::path& p) {
  std::set<std::string> c;
  std::string l = headerLine(p), cur;
  for (char ch : l) {
    if (ch == ',') { c.insert(cur); cur.clear(); }
    else if (ch != '"' && ch != ' ') cur += ch;
  }
  if (!cur.empty()) c.insert(cur);
  return c;
}
bool hasAll(const std::set<std::string>& have, std::initializer_list<const char*> want) {
  for (const char* w : want)
    if (!have.count(w)) return false;
  return true;
}
std::vector<fs::path> filesWith(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ext) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

/// Collects the sections of a report: figures are made only when gnuplot is there.
class Builder {
 public:
  Builder(fs::path dir, const RunReportOptions& o) : mDir(std::move(dir)), mOpt(o) {
    mPlots = o.plots && gnuplotAvailable();
  }
  fs::path dir() const { return mDir; }
  bool plotting() const { return mPlots; }
  /// Renders a plot into figures/<name>.png and records it under the current section.
  void plot(const Plot& p, const std::string& name, const std::string& caption) {
    if (!mPlots) return;
    ensureDirectory((mDir / "figures").string());
    try {
      p.render((mDir / "figures" / name).string());
      mFigures.push_back({"figures/" + name + ".png", caption});
      mShown.insert("figures/" + name + ".png");
    } catch (const Error& e) {
      mNotes.push_back(fmt::format("figure {} could not be made: {}", name, e.what()));
    }
  }
  void figure(const std::string& rel, const std::string& caption) {
    if (mShown.count(rel) || !fs::exists(mDir / rel)) return;
    mFigures.push_back({rel, caption});
    mShown.insert(rel);
  }
  void section(const std::string& heading, const std::string& text = {}) {
    flush();
    mSections.push_back({heading, text, {}, {}, {}});
  }
  void keys(const std::vector<std::pair<std::string, std::string>>& kv) {
    if (mSections.empty()) section("Run");
    auto& k = mSections.back().keys;
    k.insert(k.end(), kv.begin(), kv.end());
  }
  void table(std::vector<std::string> header, std::vector<std::vector<std::string>> rows) {
    if (mSections.empty()) section("Run");
    mSections.back().tableHeader = std::move(header);
    mSections.back().tableRows = std::move(rows);
  }
  void note(const std::string& n) { mNotes.push_back(n); }
  void addRenderJob(const fs::path& script, const std::string& caption) {
    std::string rel = fs::relative(script, mDir).generic_string();
    std::string name = rel;
    for (auto& c : name)
      if (c == '/' || c == '.') c = '_';
    mRenders.push_back({script.string(), (mDir / "figures" / ("render_" + name + ".png")).string(), caption, rel});
  }
  bool anything() const { return !mSections.empty(); }
  std::set<std::string>& shown() { return mShown; }

  std::string write(const std::string& title, const std::string& intro, const std::string& outName) {
    flush();
    // 3-D renders of the view scripts (one pvbatch process)
    if (!mRenders.empty()) {
      if (!mOpt.renders) {
        note("3-D renders not made (--no-renders)");
      } else if (std::string why = paraviewRenderUnavailable(); !why.empty()) {
        note("3-D renders not made: " + why);
      } else {
        ensureDirectory((mDir / "figures").string());
        std::vector<RenderJob> jobs;
        for (const auto& r : mRenders) jobs.push_back({r.script, r.png});
        std::string log;
        auto made = renderViewScripts(jobs, &log);
        std::set<std::string> ok(made.begin(), made.end());
        Section s{"3-D views (ParaView)", "Rendered by pvbatch from the view scripts beside the outputs "
                                          "(open them with `paraview --script=SCRIPT`).", {}, {}, {}};
        for (const auto& r : mRenders) {
          if (ok.count(r.png)) {
            std::string rel = fs::relative(r.png, mDir).generic_string();
            s.figures.push_back({rel, r.caption + " (" + r.rel + ")"});
            mShown.insert(rel);
          } else {
            note("render of " + r.rel + " failed" + (log.empty() ? std::string() : ": " + lastLines(log, 3)));
          }
        }
        if (!s.figures.empty()) mSections.insert(mSections.begin(), s);
      }
    }
    HtmlReport r(title);
    if (!intro.empty()) r.paragraph(intro);
    for (const auto& s : mSections) {
      r.heading(s.heading);
      if (!s.text.empty()) r.paragraph(s.text);
      if (!s.keys.empty()) r.keyValues(s.keys);
      if (!s.tableHeader.empty()) r.table(s.tableHeader, s.tableRows);
      for (const auto& [f, c] : s.figures) r.figure(f, c);
    }
    // any further PNG of the folder (and figures/ or plots/) not shown yet; check artefacts excluded
    std::vector<std::string> extra;
    for (const char* sub : {"", "figures", "plots"}) {
      fs::path d = std::string(sub).empty() ? mDir : mDir / sub;
      if (!fs::is_directory(d)) continue;
      for (const auto& p : filesWith(d, ".png")) {
        std::string rel = fs::relative(p, mDir).generic_string();
        std::string base = p.filename().string();
        if (mShown.count(rel) || base.rfind("pv_", 0) == 0) continue;
        extra.push_back(rel);
      }
    }
    if (!extra.empty()) {
      r.heading("Other figures");
      for (const auto& f : extra) r.figure(f, f);
    }
    if (!mNotes.empty()) {
      r.heading("Notes");
      std::string t;
      for (const auto& n : mNotes) t += n + "\n";
      r.preformatted(t);
    }
    const std::string out = (mDir / outName).string();
    r.write(out);
    return out;
  }

 private:
  struct Fig { std::string file, caption; };
  struct Section {
    std::string heading, text;
    std::vector<std::pair<std::string, std::string>> keys;
    std::vector<Fig> figures;
    std::vector<std::string> tableHeader;
    std::vector<std::vector<std::string>> tableRows;
  };
  struct Render { std::string script, png, caption, rel; };
  static std::string lastLines(const std::string& s, int n) {
    std::size_t pos = s.size();
    for (int i = 0; i <= n && pos > 0; ++i) pos = s.rfind('\n', pos - 1);
    return s.substr(pos == std::string::npos ? 0 : pos + 1);
  }
  void flush() {
    if (mSections.empty()) return;
    auto& f = mSections.back().figures;
    f.insert(f.end(), mFigures.begin(), mFigures.end());
    mFigures.clear();
  }
  fs::path mDir;
  RunReportOptions mOpt;
  bool mPlots = false;
  std::vector<Section> mSections;
  std::vector<Fig> mFigures;
  std::vector<std::string> mNotes;
  std::vector<Render> mRenders;
  std::set<std::string> mShown;
};

// ---- summary.json with key_numbers (demo, or any run that prepared its own summary) -----------
bool prepared(Builder& b, const Json& s) {
  if (!s.contains("key_numbers") || !s["key_numbers"].is_object()) return false;
  b.section("Key numbers", s.value("summary", std::string()));
  std::vector<std::pair<std::string, std::string>> kv;
  for (auto it = s["key_numbers"].begin(); it != s["key_numbers"].end(); ++it) kv.emplace_back(it.key(), jsonText(it.value()));
  b.keys(kv);
  if (s.contains("figures") && s["figures"].is_array())
    for (const auto& f : s["figures"]) b.figure(f.value("file", std::string()), f.value("caption", std::string()));
  if (s.contains("outputs") && s["outputs"].is_array()) {
    std::vector<std::vector<std::string>> rows;
    for (const auto& o : s["outputs"]) {
      std::string file = o.value("file", std::string());
      std::error_code ec;
      const bool there = fs::exists(b.dir() / file);
      rows.push_back({file, o.value("what", std::string()), there ? fmt::format("{} B", fs::file_size(b.dir() / file, ec)) : "missing"});
    }
    b.section("Output files");
    b.table({"file", "what", "size"}, rows);
  }
  if (s.contains("paraview") && s["paraview"].is_string()) b.section("Viewing in ParaView", s["paraview"].get<std::string>());
  return true;
}

// ---- simulate: load.csv + summary.json (dem::writeSimulationResult) ----------------------------
/// Linear interpolation of (x, y) at xq (x ascending); NaN outside.
double interp(const std::vector<double>& x, const std::vector<double>& y, double xq) {
  if (x.size() < 2 || xq < x.front() || xq > x.back()) return std::nan("");
  auto it = std::lower_bound(x.begin(), x.end(), xq);
  std::size_t i = std::clamp<std::size_t>(static_cast<std::size_t>(it - x.begin()), 1, x.size() - 1);
  double t = (xq - x[i - 1]) / (x[i] - x[i - 1] == 0 ? 1 : x[i] - x[i - 1]);
  return y[i - 1] + t * (y[i] - y[i - 1]);
}

void residualSections(Builder& b, const fs::path& run, const Table& sim, const fs::path& bundle) {
  // load curve residual: simulated - recorded axial stress at the recorded strains
  const fs::path rec = bundle / "load.csv";
  if (!fs::exists(rec)) return;
  Table r;
  try {
    r = readCsv(rec.string());
  } catch (const Error& e) {
    b.note("recorded load.csv not readable: " + std::string(e.what()));
    return;
  }
  if (!r.has("axial_strain") || !sim.has("axial_strain")) return;
  std::vector<std::pair<std::string, std::string>> kv;
  for (const char* col : {"axial_stress", "lateral_stress", "top_force", "bottom_force"}) {
    if (!r.has(col) || !sim.has(col)) continue;
    std::vector<double> e, d, recv, simv;
    double ss = 0, sr = 0;
    int n = 0;
    for (std::size_t i = 0; i < r.rows(); ++i) {
      double x = r.at(i, "axial_strain"), s = interp(sim.col("axial_strain"), sim.col(col), x);
      if (!std::isfinite(s)) continue;
      e.push_back(100 * x);
      d.push_back(s - r.at(i, col));
      recv.push_back(r.at(i, col));
      simv.push_back(s);
      ss += (s - r.at(i, col)) * (s - r.at(i, col));
      sr += r.at(i, col) * r.at(i, col);
      ++n;
    }
    if (n == 0) continue;
    kv.emplace_back(fmt::format("rms residual {} / rms recorded", col), num(std::sqrt(ss / std::max(sr, 1e-300))));
    const bool force = std::string(col).find("force") != std::string::npos;
    const double f = force ? 1.0 : 1e-6;
    Plot p(fmt::format("{}: simulated vs recorded", col), "axial strain (%)", force ? "force (N)" : "stress (MPa)");
    p.add({"recorded", e, scaled(recv, f), "points"}).add({"simulated", e, scaled(simv, f), "lines"});
    p.add({"simulated - recorded", e, scaled(d, f), "lines", 1, "#d62728"});
    b.plot(p, fmt::format("residual_{}", col), fmt::format("{}: simulated, recorded and residual vs strain", col));
  }
  // per-grain displacement residual maps at each later scan present in both folders
  for (const auto& sp : filesWith(run, ".csv")) {
    const std::string name = sp.filename().string();
    if (name.rfind("scan_", 0) != 0 || name == "scan_000.csv" || !fs::exists(bundle / name)) continue;
    Table ts, tr, t0;
    try {
      ts = readCsv(sp.string());
      tr = readCsv((bundle / name).string());
      t0 = readCsv((bundle / "scan_000.csv").string());
    } catch (const Error&) {
      continue;
    }
    bool cols = true;
    for (const Table* tt : {&ts, &tr, &t0})
      for (const char* c : {"id", "x", "y", "z"}) cols = cols && tt->has(c);
    if (!cols) continue;
    std::map<long, std::size_t> rIdx, zIdx;
    for (std::size_t i = 0; i < tr.rows(); ++i) rIdx[std::lround(tr.at(i, "id"))] = i;
    for (std::size_t i = 0; i < t0.rows(); ++i) zIdx[std::lround(t0.at(i, "id"))] = i;
    std::vector<double> x, z, dz, err;
    for (std::size_t i = 0; i < ts.rows(); ++i) {
      long id = std::lround(ts.at(i, "id"));
      if (!rIdx.count(id) || !zIdx.count(id)) continue;
      std::size_t a = rIdx[id], o = zIdx[id];
      x.push_back(1e3 * t0.at(o, "x"));
      z.push_back(1e3 * t0.at(o, "z"));
      dz.push_back(1e6 * ((ts.at(i, "z") - t0.at(o, "z")) - (tr.at(a, "z") - t0.at(o, "z"))));
      double ex = ts.at(i, "x") - tr.at(a, "x"), ey = ts.at(i, "y") - tr.at(a, "y"), ez = ts.at(i, "z") - tr.at(a, "z");
      err.push_back(1e6 * std::sqrt(ex * ex + ey * ey + ez * ez));
    }
    if (x.empty()) continue;
    double amax = 0, mean = 0;
    for (double v : dz) amax = std::max(amax, std::abs(v));
    for (double v : err) mean += v / static_cast<double>(err.size());
    kv.emplace_back(fmt::format("{}: mean |position residual| (um)", name), num(mean));
    const std::string stem = fs::path(name).stem().string();
    Plot p(fmt::format("residual map, {}: simulated - recorded vertical displacement", stem), "x at scan_000 (mm)",
           "z at scan_000 (mm)");
    PlotSeries s{"grains", x, z, "points"};
    s.z = dz;
    p.add(s).cbLabel("dz simulated - recorded (um)").symmetricPalette(amax > 0 ? amax : 1.0).keyPosition("off");
    b.plot(p, "residual_map_" + stem, fmt::format("Residual map at {}: grains at their initial x-z position, coloured by the "
                                                  "simulated minus recorded vertical displacement",
                                                  stem));
  }
  if (!kv.empty()) b.keys(kv);
}

bool simulateRun(Builder& b, const Json& s) {
  const fs::path d = b.dir();
  if (!s.contains("test") || !fs::exists(d / "load.csv")) return false;
  const std::string test = s["test"].is_string() ? s["test"].get<std::string>() : "run";
  b.section(fmt::format("Simulation ({})", test));
  std::vector<std::pair<std::string, std::string>> kv;
  for (const char* k : {"test", "completed", "particles", "bonds", "steps", "timestep", "critical_timestep", "simulated_time",
                        "applied_strain_rate", "max_inertial_number", "final_axial_strain", "bond_breaks", "fractured_fraction",
                        "broken_bond_fraction", "failure_force", "tensile_strength", "wall_seconds"})
    if (s.contains(k)) kv.emplace_back(k, jsonText(s[k]));
  Table t;
  try {
    t = readCsv((d / "load.csv").string());
  } catch (const Error& e) {
    b.note("load.csv not readable: " + std::string(e.what()));
    b.keys(kv);
    return true;
  }
  if (t.has("axial_stress") && t.rows()) {
    const auto& st = t.col("axial_stress");
    kv.emplace_back("peak axial stress (Pa)", num(*std::max_element(st.begin(), st.end())));
  }
  b.keys(kv);
  if (t.has("axial_strain") && t.rows()) {
    auto e = scaled(t.col("axial_strain"), 100.0);
    if (t.has("axial_stress")) {
      Plot p(fmt::format("{}: stress vs strain", test), "axial strain (%)", test == "single_particle" ? "F/d^2 (MPa)" : "stress (MPa)");
      p.add({"axial stress", e, scaled(t.col("axial_stress"), 1e-6), "linespoints"});
      if (t.has("lateral_stress")) p.add({"lateral stress", e, scaled(t.col("lateral_stress"), 1e-6), "lines"});
      if (t.has("deviator_stress")) p.add({"deviator stress", e, scaled(t.col("deviator_stress"), 1e-6), "lines"});
      b.plot(p, "stress_strain", "Stress-strain curve (compression positive)");
    }
    if (t.has("top_force") && t.has("bottom_force")) {
      std::vector<double> u = t.has("axial_displacement") ? scaled(t.col("axial_displacement"), 1e3) : e;
      Plot p(fmt::format("{}: load-displacement, top vs bottom platen", test),
             t.has("axial_displacement") ? "platen displacement (mm)" : "axial strain (%)", "force (N)");
      p.add({"top platen", u, t.col("top_force"), "lines"}).add({"bottom platen", u, t.col("bottom_force"), "lines"});
      b.plot(p, "load_displacement", "Load-displacement: force on the top and the bottom platen (their difference is wall friction)");
    }
    if (t.has("fractured_fraction")) {
      Plot p(fmt::format("{}: fracture vs strain", test), "axial strain (%)", "percent");
      p.add({"fractured agglomerates", e, scaled(t.col("fractured_fraction"), 100.0), "linespoints"});
      if (t.has("broken_bond_fraction")) p.add({"broken bonds", e, scaled(t.col("broken_bond_fraction"), 100.0), "lines"});
      b.plot(p, "fracture", "Fractured agglomerates (>= 5 % of their bonds broken) and broken bonds vs strain");
    }
    if (t.has("volumetric_strain")) {
      Plot p(fmt::format("{}: volumetric strain", test), "axial strain (%)", "volumetric strain (%)");
      p.add({"volumetric strain", e, scaled(t.col("volumetric_strain"), 100.0), "lines"});
      b.plot(p, "volumetric_strain", "Volumetric strain vs axial strain");
    }
  }
  // the bundle the run came from (run.json of `grainlab simulate`): residuals where it has recordings
  if (fs::exists(d / "run.json")) {
    try {
      Json run = readJsonFile((d / "run.json").string());
      if (run.contains("experiment") && run["experiment"].is_string()) {
        fs::path bundle = run["experiment"].get<std::string>();
        if (fs::is_directory(bundle)) {
          b.section("Residuals against the recording", "Bundle " + bundle.string());
          residualSections(b, d, t, bundle);
        }
      }
    } catch (const Error& e) {
      b.note("run.json not readable: " + std::string(e.what()));
    }
  }
  return true;
}

// ---- weibull folder ------------------------------------------------------------------------------
bool weibullRun(Builder& b) {
  const fs::path d = b.dir();
  if (!fs::exists(d / "weibull.json")) return false;
  Json w = readJsonFile((d / "weibull.json").string());
  const double s0 = w.value("sigma0", 0.0), m = w.value("modulus", 0.0);
  b.section("Weibull fit of single-particle strengths",
            w.value("survival_rule", std::string("median ranks")) + "; sigma = F/d^2, Ps = exp(-(sigma/sigma0)^m)");
  b.keys({{"n", jsonText(w.value("n", Json(0)))}, {"sigma0 (Pa)", num(s0)}, {"sigma0 (MPa)", num(s0 / 1e6)}, {"Weibull modulus m", num(m)},
          {"R^2", num(w.value("r2", 0.0))}});
  if (!fs::exists(d / "survival.csv") || !(s0 > 0) || !(m > 0)) return true;
  Table t = readCsv((d / "survival.csv").string());
  t.requireColumns({"strength", "survival"}, (d / "survival.csv").string());
  std::vector<double> lx, ly, sx = scaled(t.col("strength"), 1e-6);
  for (std::size_t i = 0; i < t.rows(); ++i) {
    double s = t.at(i, "strength"), ps = t.at(i, "survival");
    if (s > 0 && ps > 0 && ps < 1) {
      lx.push_back(std::log(s / 1e6));
      ly.push_back(std::log(std::log(1.0 / ps)));
    }
  }
  if (lx.empty()) return true;
  auto [lo, hi] = std::minmax_element(lx.begin(), lx.end());
  std::vector<double> fx, fy;
  for (int i = 0; i <= 40; ++i) {
    double x = *lo - 0.1 + (*hi - *lo + 0.2) * i / 40.0;
    fx.push_back(x);
    fy.push_back(m * (x - std::log(s0 / 1e6)));
  }
  Plot p("Weibull plot", "ln(sigma / MPa)", "ln ln(1/Ps)");
  p.add({"median ranks", lx, ly, "points"}).add({fmt::format("fit m = {:.2f}, sigma0 = {:.3g} MPa", m, s0 / 1e6), fx, fy, "lines"});
  b.plot(p, "weibull", "Weibull plot: ln ln(1/Ps) vs ln sigma; the slope is the modulus m");
  std::vector<double> cx, cy;
  const double smax = *std::max_element(sx.begin(), sx.end()) * 1.2;
  for (int i = 0; i <= 80; ++i) {
    double s = smax * i / 80.0;
    cx.push_back(s);
    cy.push_back(std::exp(-std::pow(s / (s0 / 1e6), m)));
  }
  Plot q("Survival probability", "sigma = F/d^2 (MPa)", "Ps");
  q.add({"median ranks", sx, t.col("survival"), "points"}).add({"Weibull fit", cx, cy, "lines"}).keyPosition("top right");
  b.plot(q, "survival", "Survival probability vs strength with the fitted Weibull distribution");
  return true;
}

// ---- track tables (grainlab track --csv) -----------------------------------------------------------
bool trackTables(Builder& b) {
  bool any = false;
  for (const auto& p : filesWith(b.dir(), ".csv")) {
    auto cols = headerColumns(p);
    if (!hasAll(cols, {"id0", "id1", "dx", "dy", "dz", "rotation_deg"})) continue;
    Table t = readCsv(p.string());
    const std::string stem = p.stem().string();
    std::vector<double> rot, tr;
    int fractured = 0, lost = 0;
    for (std::size_t i = 0; i < t.rows(); ++i) {
      if (t.at(i, "id1") <= 0) { ++lost; continue; }
      rot.push_back(t.at(i, "rotation_deg"));
      double dx = t.at(i, "dx"), dy = t.at(i, "dy"), dz = t.at(i, "dz");
      tr.push_back(1e6 * std::sqrt(dx * dx + dy * dy + dz * dz));
      if (t.has("fractured") && t.at(i, "fractured") > 0) ++fractured;
    }
    any = true;
    b.section("Grain tracking: " + p.filename().string());
    double mr = 0, mt = 0;
    for (double v : rot) mr += v / std::max<std::size_t>(1, rot.size());
    for (double v : tr) mt += v / std::max<std::size_t>(1, tr.size());
    b.keys({{"grains", std::to_string(t.rows())},
            {"matched", std::to_string(rot.size())},
            {"lost", std::to_string(lost)},
            {"fractured", std::to_string(fractured)},
            {"mean rotation (deg)", num(mr)},
            {"max rotation (deg)", rot.empty() ? "n/a" : num(*std::max_element(rot.begin(), rot.end()))},
            {"mean translation (um)", num(mt)}});
    if (!rot.empty()) {
      double hi = *std::max_element(rot.begin(), rot.end());
      auto [c, n] = histogram(rot, std::clamp<int>(static_cast<int>(rot.size() / 3), 5, 30), 0.0, hi > 0 ? hi * 1.05 : 1.0);
      Plot h("Grain rotations", "rotation angle (deg)", "grains");
      h.add({"grains", c, n, "boxes"}).keyPosition("off");
      b.plot(h, stem + "_rotation_hist", "Histogram of grain rotation angles between the two scans");
      double thi = *std::max_element(tr.begin(), tr.end());
      auto [c2, n2] = histogram(tr, std::clamp<int>(static_cast<int>(tr.size() / 3), 5, 30), 0.0, thi > 0 ? thi * 1.05 : 1.0);
      Plot h2("Grain translations", "|translation| (um)", "grains");
      h2.add({"grains", c2, n2, "boxes"}).keyPosition("off");
      b.plot(h2, stem + "_translation_hist", "Histogram of grain translation magnitudes between the two scans");
    }
  }
  return any;
}

// ---- simulated scans: rotations and displacements at the last scan (simulate folders) --------------
void simulatedScanHistograms(Builder& b) {
  std::vector<fs::path> scans;
  for (const auto& p : filesWith(b.dir(), ".csv"))
    if (p.filename().string().rfind("scan_", 0) == 0) scans.push_back(p);
  if (scans.size() < 2) return;
  Table t0, tl;
  try {
    t0 = readCsv(scans.front().string());
    tl = readCsv(scans.back().string());
  } catch (const Error&) {
    return;
  }
  if (!t0.has("id") || !tl.has("qw") || !tl.has("x")) return;
  std::map<long, std::size_t> i0;
  for (std::size_t i = 0; i < t0.rows(); ++i) i0[std::lround(t0.at(i, "id"))] = i;
  std::vector<double> rot, tr;
  for (std::size_t i = 0; i < tl.rows(); ++i) {
    auto it = i0.find(std::lround(tl.at(i, "id")));
    if (it == i0.end()) continue;
    double qw = std::clamp(std::abs(tl.at(i, "qw")), 0.0, 1.0);
    rot.push_back(2.0 * std::acos(qw) * 180.0 / M_PI);  // orientations are relative to the start
    double dx = tl.at(i, "x") - t0.at(it->second, "x"), dy = tl.at(i, "y") - t0.at(it->second, "y"),
           dz = tl.at(i, "z") - t0.at(it->second, "z");
    tr.push_back(1e6 * std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  if (rot.empty()) return;
  const std::string last = scans.back().stem().string();
  double hi = *std::max_element(rot.begin(), rot.end()), thi = *std::max_element(tr.begin(), tr.end());
  int bins = std::clamp<int>(static_cast<int>(rot.size() / 4), 5, 30);
  auto [c, n] = histogram(rot, bins, 0.0, hi > 0 ? hi * 1.05 : 1.0);
  Plot h(fmt::format("Grain rotations, {} (simulated)", last), "rotation angle (deg)", "grains");
  h.add({"grains", c, n, "boxes"}).keyPosition("off");
  b.plot(h, "rotation_hist", fmt::format("Histogram of simulated grain rotations from scan_000 to {}", last));
  auto [c2, n2] = histogram(tr, bins, 0.0, thi > 0 ? thi * 1.05 : 1.0);
  Plot h2(fmt::format("Grain translations, {} (simulated)", last), "|displacement| (um)", "grains");
  h2.add({"grains", c2, n2, "boxes"}).keyPosition("off");
  b.plot(h2, "translation_hist", fmt::format("Histogram of simulated grain displacements from scan_000 to {}", last));
}

// ---- xrd load series (grainlab xrd load-series, or a table in the seed layout) ---------------------
bool xrdLoadSeries(Builder& b) {
  bool any = false;
  for (const auto& p : filesWith(b.dir(), ".csv")) {
    auto cols = headerColumns(p);
    if (!hasAll(cols, {"test", "particle", "load_N", "ezz_pct"})) continue;
    std::vector<xrd::LoadSeries> series;
    try {
      series = xrd::readLoadSeriesCsv(p.string());
    } catch (const Error& e) {
      b.note(p.filename().string() + ": " + e.what());
      continue;
    }
    any = true;
    b.section("Lattice strain vs load: " + p.filename().string(),
              "F = k eps_zz fitted through the origin per grain (seed Table 3.1; uncentred R^2).");
    Plot pl("Grain lattice strain eps_zz vs applied load", "eps_zz (%)", "load (N)");
    std::vector<std::vector<std::string>> rows;
    for (const auto& s : series) {
      std::vector<double> e, f;
      for (std::size_t i = 0; i < s.load.size(); ++i) {
        e.push_back(s.strainPct[i][2]);
        f.push_back(s.load[i]);
      }
      std::string label = "test " + s.test + " " + s.particle;
      pl.add({label, e, f, "points"});
      try {
        xrd::LinearFit fit = xrd::fitLoadSeries(s);
        double emax = 0;
        for (double v : e) emax = std::max(emax, v);
        pl.add({label + fmt::format(" fit k = {:.4g} N/%", fit.slope), {0.0, emax}, {0.0, fit.slope * emax}, "lines"});
        rows.push_back({s.test, s.particle, std::to_string(fit.n), num(fit.slope), num(fit.r2, 3)});
      } catch (const Error& e) {
        rows.push_back({s.test, s.particle, std::to_string(s.load.size()), "n/a", e.what()});
      }
    }
    b.table({"test", "particle", "points", "k (N per % eps_zz)", "R^2"}, rows);
    pl.keyPosition("outside right").size(1000, 560);
    b.plot(pl, p.stem().string() + "_ezz_vs_load", "Grain-averaged lattice strain eps_zz vs applied load with the through-origin fits");
  }
  return any;
}

// ---- xrd per-grain strains (xrd predict CSV) and strain fits (xrd fit --json) ----------------------
bool xrdStrains(Builder& b) {
  bool any = false;
  for (const auto& p : filesWith(b.dir(), ".csv")) {
    auto cols = headerColumns(p);
    if (!hasAll(cols, {"id", "exx", "eyy", "ezz", "exy", "exz", "eyz"})) continue;
    Table t;
    try {
      t = readCsv(p.string());
    } catch (const Error& e) {
      b.note(p.filename().string() + ": " + e.what());
      continue;
    }
    if (!t.rows()) continue;
    any = true;
    b.section("Grain lattice strains: " + p.filename().string());
    auto ezz = t.col("ezz");
    double mean = 0, lo = ezz.front(), hi = ezz.front();
    for (double v : ezz) {
      mean += v / static_cast<double>(ezz.size());
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    b.keys({{"grains", std::to_string(t.rows())}, {"mean eps_zz", num(mean)}, {"min eps_zz", num(lo)}, {"max eps_zz", num(hi)}});
    auto [c, n] = histogram(scaled(ezz, 100.0), std::clamp<int>(static_cast<int>(ezz.size() / 3), 5, 30), 100 * lo - 1e-9,
                            100 * hi + 1e-9);
    Plot h("Grain lattice strain eps_zz", "eps_zz (%)", "grains");
    h.add({"grains", c, n, "boxes"}).keyPosition("off");
    b.plot(h, p.stem().string() + "_ezz_hist", "Histogram of the grains' lattice strain eps_zz");
  }
  std::vector<std::vector<std::string>> rows;
  for (const auto& p : filesWith(b.dir(), ".json")) {
    Json j;
    try {
      j = readJsonFile(p.string());
    } catch (const Error&) {
      continue;
    }
    if (!j.is_object() || !j.contains("strain_sample") || !j["strain_sample"].is_array() || j["strain_sample"].size() != 6) continue;
    std::vector<std::string> r = {p.filename().string()};
    for (const auto& v : j["strain_sample"]) r.push_back(v.is_number() ? num(v.get<double>()) : "?");
    r.push_back(jsonText(j.value("n_used", Json(0))));
    r.push_back(j.contains("sign_convention") ? jsonText(j["sign_convention"]) : "");
    rows.push_back(r);
  }
  if (!rows.empty()) {
    any = true;
    b.section("Strain fits (grainlab xrd fit)");
    b.table({"file", "exx", "eyy", "ezz", "exy", "exz", "eyz", "peaks used", "sign"}, rows);
  }
  return any;
}

// ---- diagnose ------------------------------------------------------------------------------------
bool diagnoseRun(Builder& b) {
  const fs::path d = b.dir();
  if (!fs::exists(d / "diagnosis.json")) return false;
  Json j = readJsonFile((d / "diagnosis.json").string());
  b.section("Diagnosis", j.value("summary", std::string()));
  std::vector<std::pair<std::string, std::string>> kv;
  for (const char* k : {"format", "test", "simulator", "simulations", "cache_hits", "runtime_s"})
    if (j.contains(k)) kv.emplace_back(k, jsonText(j[k]));
  if (j.contains("missing_physics") && j["missing_physics"].is_array()) {
    std::string names;
    for (const auto& m : j["missing_physics"]) names += (names.empty() ? "" : ", ") + (m.is_object() ? m.value("name", m.dump()) : jsonText(m));
    kv.emplace_back("missing physics", names.empty() ? "none" : names);
  }
  b.keys(kv);
  if (fs::exists(d / "report.html")) b.keys({{"full diagnosis report", "report.html"}});
  for (const auto& p : fs::is_directory(d / "plots") ? filesWith(d / "plots", ".png") : std::vector<fs::path>{}) {
    std::string n = p.stem().string();
    b.figure("plots/" + p.filename().string(), n.find("residual") != std::string::npos ? "residual map: " + n : n);
  }
  return true;
}

// ---- pack folder -----------------------------------------------------------------------------------
bool packRun(Builder& b) {
  const fs::path d = b.dir();
  if (!fs::exists(d / "agglomerate.vtp") || !fs::exists(d / "spheres.csv")) return false;
  b.section("Agglomerate (grainlab pack)");
  Table s = readCsv((d / "spheres.csv").string());
  std::size_t bonds = 0;
  if (fs::exists(d / "bonds.csv")) bonds = readCsv((d / "bonds.csv").string()).rows();
  b.keys({{"sub-spheres", std::to_string(s.rows())}, {"bonds", std::to_string(bonds)},
          {"mean coordination", num(s.rows() ? 2.0 * static_cast<double>(bonds) / static_cast<double>(s.rows()) : 0.0)}});
  if (s.has("radius") && s.rows()) {
    auto r = scaled(s.col("radius"), 1e6);
    auto [lo, hi] = std::minmax_element(r.begin(), r.end());
    auto [c, n] = histogram(r, 10, *lo * 0.95, *hi * 1.05 + 1e-9);
    Plot h("Sub-sphere radii", "radius (um)", "spheres");
    h.add({"spheres", c, n, "boxes"}).keyPosition("off");
    b.plot(h, "sphere_radii", "Histogram of the agglomerate's sub-sphere radii");
  }
  return true;
}

// ---- imaging outputs (grains.csv, VTK files with view scripts) --------------------------------------
bool imagingOutputs(Builder& b) {
  bool any = false;
  for (const auto& p : filesWith(b.dir(), ".csv")) {
    auto cols = headerColumns(p);
    if (!hasAll(cols, {"id", "volume", "equivalent_radius"})) continue;
    Table t = readCsv(p.string());
    if (!t.rows()) continue;
    any = true;
    b.section("Grain table: " + p.filename().string());
    auto r = scaled(t.col("equivalent_radius"), 1e6);
    double mean = 0;
    for (double v : r) mean += v / static_cast<double>(r.size());
    std::vector<std::pair<std::string, std::string>> kv = {{"grains", std::to_string(t.rows())}, {"mean equivalent radius (um)", num(mean)}};
    if (t.has("coordination_number")) {
      double z = 0;
      for (double v : t.col("coordination_number")) z += v / static_cast<double>(t.rows());
      kv.emplace_back("mean coordination number (all grains)", num(z));
    }
    b.keys(kv);
    auto [lo, hi] = std::minmax_element(r.begin(), r.end());
    auto [c, n] = histogram(r, 10, *lo * 0.95, *hi * 1.05 + 1e-9);
    Plot h("Grain sizes", "equivalent radius (um)", "grains");
    h.add({"grains", c, n, "boxes"}).keyPosition("off");
    b.plot(h, p.stem().string() + "_sizes", "Histogram of equivalent grain radii");
  }
  return any;
}

/// Every view script of the folder (and of dem/, as in the demo), in a stable order.
void collectViews(Builder& b) {
  for (const char* sub : {"", "dem"}) {
    fs::path d = std::string(sub).empty() ? b.dir() : b.dir() / sub;
    if (!fs::is_directory(d)) continue;
    for (const auto& p : filesWith(d, ".py")) {
      const std::string n = p.filename().string();
      if (n != "view.py" && (n.size() < 8 || n.compare(n.size() - 8, 8, "_view.py") != 0)) continue;
      std::string what = n == "view.py" ? "ready view" : n.substr(0, n.size() - 8);
      b.addRenderJob(p, what);
    }
  }
}

}  // namespace

std::string buildAnyRunReport(const std::string& runDir, const RunReportOptions& o) {
  const fs::path dir(runDir);
  if (!fs::is_directory(dir)) throwIo(runDir, "run folder does not exist");
  Builder b(dir, o);
  std::string title = "grainlab run " + fs::absolute(dir).lexically_normal().filename().string();
  std::string intro;
  Json summary;
  if (fs::exists(dir / "summary.json")) {
    summary = readJsonFile((dir / "summary.json").string());
    if (summary.contains("title") && summary["title"].is_string()) title = summary["title"].get<std::string>();
  }
  bool isDiagnose = false;
  if (!summary.is_null()) {
    if (!prepared(b, summary)) {
      if (simulateRun(b, summary)) {
        title = fmt::format("grainlab simulate: {} ({})", summary.value("test", std::string("run")),
                            fs::absolute(dir).lexically_normal().filename().string());
        simulatedScanHistograms(b);
      }
    }
  }
  if (weibullRun(b)) title = "grainlab weibull: " + fs::absolute(dir).lexically_normal().filename().string();
  trackTables(b);
  xrdLoadSeries(b);
  xrdStrains(b);
  if (diagnoseRun(b)) {
    isDiagnose = true;
    if (summary.is_null()) title = "grainlab diagnose: " + fs::absolute(dir).lexically_normal().filename().string();
  }
  packRun(b);
  if (!summary.contains("key_numbers")) imagingOutputs(b);  // a prepared summary (demo) has its own size plot
  collectViews(b);
  if (!b.anything()) {
    // nothing known, but VTK files or figures may still be there: list them rather than refuse
    bool vtk = false;
    for (const char* e : {".vti", ".vtp", ".vtu", ".pvd", ".png"}) vtk = vtk || !filesWith(dir, e).empty();
    if (!vtk)
      throwIo(runDir, "nothing grainlab wrote was found (summary.json, load.csv, weibull.json, diagnosis.json, tracks, "
                      "grain tables, agglomerates, VTK files)");
    b.section("Outputs");
  }
  if (!b.plotting() && o.plots) b.note("figures not made: gnuplot is not installed (Debian package gnuplot-nox)");
  // VTK files of the folder, with their arrays (what ParaView will show)
  std::vector<std::vector<std::string>> rows;
  for (const char* e : {".pvd", ".vti", ".vtp", ".vtu"})
    for (const auto& p : filesWith(dir, e)) {
      std::string arrays;
      if (std::string(e) != ".pvd") {
        try {
          io::VtkSummary s = io::readVtkSummary(p.string());
          for (const auto& a : s.pointArrays) arrays += (arrays.empty() ? "" : ", ") + a;
          for (const auto& a : s.cellArrays) arrays += (arrays.empty() ? "" : ", ") + a + " (cell)";
          arrays = fmt::format("{} points, {} cells; {}", s.points, s.cells, arrays);
        } catch (const Error& er) {
          arrays = er.what();
        }
      } else {
        try {
          arrays = fmt::format("{} time steps", io::readPvd(p.string()).size());
        } catch (const Error& er) {
          arrays = er.what();
        }
      }
      rows.push_back({p.filename().string(), arrays});
    }
  if (!rows.empty()) {
    b.section("ParaView files");
    b.table({"file", "content"}, rows);
  }
  const std::string outName = isDiagnose && fs::exists(dir / "report.html") && !summary.contains("key_numbers") &&
                                      readTextFile((dir / "report.html").string()).find("grainlab-run-report") == std::string::npos
                                  ? "run_report.html"
                                  : "report.html";
  std::string out = b.write(title, intro, outName);
  // mark it as ours (so a later `grainlab report` may replace it)
  std::string html = readTextFile(out);
  const std::string tag = "<meta charset=\"utf-8\">";
  if (auto pos = html.find(tag); pos != std::string::npos) {
    html.insert(pos + tag.size(), "<meta name=\"generator\" content=\"grainlab-run-report\">");
    writeTextFileAtomic(out, html);
  }
  return out;
}

}  // namespace grainlab::cli
