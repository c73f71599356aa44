// Outputs people look at (issue 8): `grainlab report` on every kind of run folder (figures and key
// numbers checked against closed forms), view scripts beside the outputs, xrd load-series against seed
// Table 3.1, progress display only on a terminal and honouring --quiet.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <sstream>

#include "cli_util.h"
#include "grainlab/core/atomic_file.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/json.h"
#include "grainlab/core/plot.h"
#include "grainlab/core/progress.h"
#include "grainlab/io/volume_io.h"

namespace fs = std::filesystem;
using grainlab::testing::freshDir;
using grainlab::testing::runGrainlab;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void put(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << s;
}
bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

/// Rows of a gnuplot .dat block written by Plot::render: (x, y) of the first series.
std::vector<std::pair<double, double>> datBlock(const fs::path& p) {
  std::vector<std::pair<double, double>> out;
  std::ifstream in(p);
  std::string l;
  bool started = false;
  while (std::getline(in, l)) {
    if (l.empty()) {
      if (started) break;
      continue;
    }
    if (l[0] == '#') continue;
    started = true;
    std::istringstream ls(l);
    double x, y;
    if (ls >> x >> y) out.emplace_back(x, y);
  }
  return out;
}

/// A small oedometer bundle of 8 spheres (fast: what the progress tests run).
fs::path sphereBundle(const fs::path& dir) {
  put(dir / "experiment.json", R"({"format": "grainlab-experiment/1", "test": "oedometer",
 "specimen": {"shape": "cylinder", "radius": 0.00105, "height": 0.00178, "bottom_z": 0.0},
 "grain_material": {"density": 2650.0}, "loading": {"moving_platen": "top", "axial_strain_rate": 20.0},
 "curves": "load.csv", "scans": [{"file": "scan_000.csv", "axial_strain": 0.0}]})");
  put(dir / "scan_000.csv",
      "id,x,y,z,radius\n1,0,0,3.2e-4,3e-4\n2,6.2e-4,0,3.2e-4,3e-4\n3,-6.2e-4,0,3.2e-4,3e-4\n4,0,4.5e-4,8.7e-4,3e-4\n"
      "5,0,-4.5e-4,8.7e-4,3e-4\n6,0,0,1.42e-3,3e-4\n7,6.2e-4,0,1.42e-3,3e-4\n8,-6.2e-4,0,1.42e-3,3e-4\n");
  put(dir / "load.csv", "axial_strain\n0.005\n0.01\n0.015\n0.02\n");
  return dir;
}

bool haveScript() { return std::system("command -v script >/dev/null 2>&1") == 0; }

}  // namespace

// ---------------------------------------------------------------- progress
TEST(Outputs, ProgressLineWithNoteAndWithoutRate) {
  grainlab::Progress p("grainlab diagnose: budget used", 600, "s");
  p.setEnabled(false);
  p.showRate(false);
  p.update(300, "12 simulations (0.4/s)");  // disabled: records nothing, draws nothing
  std::string l = p.line(300, 30.0);
  EXPECT_TRUE(contains(l, "50.0%")) << l;
  EXPECT_TRUE(contains(l, "ETA 0:30")) << l;
  EXPECT_FALSE(contains(l, "s/s")) << l;
  grainlab::Progress q("grainlab simulate: axial strain", 1000000, "ustrain");
  q.setEnabled(false);
  std::string m = q.line(250000, 5.0);
  EXPECT_TRUE(contains(m, "25.0%")) << m;
  EXPECT_TRUE(contains(m, "5e+04 ustrain/s")) << m;
  EXPECT_TRUE(contains(m, "ETA 0:15")) << m;
}

TEST(Outputs, SimulateProgressOnlyOnTerminalAndNotWithQuiet) {
  if (!haveScript()) GTEST_SKIP() << "util-linux `script` (pseudo-terminal) not installed";
  auto dir = freshDir("progress");
  auto bundle = sphereBundle(dir / "bundle");
  const std::string sim = fmt::format("simulate --from-experiment {} --out {} --no-vtk --no-hdf5", bundle.string(),
                                      (dir / "sim").string());
  // on a terminal (a pseudo-terminal from `script`): percentage, rate and ETA on stderr
  std::string tty = fmt::format("script -qfec \"{} {}\" /dev/null 2>&1", GRAINLAB_EXE, sim);
  std::FILE* p = ::popen(tty.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ::pclose(p);
  EXPECT_TRUE(contains(out, "grainlab simulate: axial strain")) << out;
  EXPECT_TRUE(contains(out, "100.0%")) << out;
  EXPECT_TRUE(contains(out, "ustrain/s")) << out;
  EXPECT_TRUE(contains(out, "ETA")) << out;
  // --quiet on a terminal: nothing on stderr but errors
  std::string quiet = fmt::format("script -qfec \"{} --quiet {}\" /dev/null 2>&1", GRAINLAB_EXE, sim);
  p = ::popen(quiet.c_str(), "r");
  ASSERT_NE(p, nullptr);
  out.clear();
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ::pclose(p);
  EXPECT_FALSE(contains(out, "ETA")) << out;
  // not a terminal (CI, pipes): no progress line, the result line on stdout as before
  auto r = runGrainlab(sim);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(contains(r.output, "ETA")) << r.output;
  EXPECT_TRUE(contains(r.output, "oedometer:")) << r.output;
}

// ---------------------------------------------------------------- plots
TEST(Outputs, PaletteSeriesForResidualMaps) {
  grainlab::Plot p("map", "x", "z");
  grainlab::PlotSeries s{"grains", {0, 1, 2}, {0, 1, 0}, "points"};
  s.z = {-1, 0, 2};
  p.add(s).cbLabel("dz (um)").symmetricPalette(2.0);
  std::string g = p.script("d.dat", "pngcairo", "o.png");
  EXPECT_TRUE(contains(g, "using 1:2:3 with points pt 7 ps 1.2 palette")) << g;
  EXPECT_TRUE(contains(g, "set cbrange [-2:2]")) << g;
  grainlab::PlotSeries bad{"bad", {0, 1}, {0, 1}, "points"};
  bad.z = {1};
  EXPECT_THROW(p.add(bad), grainlab::Error);
  if (!grainlab::gnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed";
  auto dir = freshDir("palette");
  std::string png = p.render((dir / "map").string());
  EXPECT_GT(fs::file_size(png), 1000u);
}

// ---------------------------------------------------------------- reports
TEST(Outputs, ReportOfWeibullFolderRecoversTheFit) {
  auto dir = freshDir("weibull");
  // exact median-rank quantiles of sigma0 = 20 MPa, m = 3: the fit returns them
  std::string csv = "strength\n";
  const int n = 10;
  for (int i = 1; i <= n; ++i) {
    double ps = 1 - (i - 0.3) / (n + 0.4);
    csv += fmt::format("{:.12e}\n", 20e6 * std::pow(-std::log(ps), 1.0 / 3.0));
  }
  put(dir / "in.csv", csv);
  auto w = runGrainlab(fmt::format("--quiet weibull --input {} --out {}", (dir / "in.csv").string(), (dir / "w").string()));
  ASSERT_EQ(w.code, 0) << w.output;
  auto r = runGrainlab(fmt::format("--quiet report {} --no-renders", (dir / "w").string()));
  ASSERT_EQ(r.code, 0) << r.output;
  std::string html = slurp(dir / "w" / "report.html");
  EXPECT_TRUE(contains(html, "Weibull fit of single-particle strengths")) << html;
  EXPECT_TRUE(contains(html, "<th>sigma0 (MPa)</th><td>20</td>")) << html;
  EXPECT_TRUE(contains(html, "<th>Weibull modulus m</th><td>3</td>")) << html;
  if (!grainlab::gnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed";
  EXPECT_TRUE(contains(html, "figures/weibull.png"));
  EXPECT_TRUE(contains(html, "figures/survival.png"));
  // Weibull plot points: y = m (x - ln sigma0) exactly for these quantiles
  auto pts = datBlock(dir / "w" / "figures" / "weibull.dat");
  ASSERT_EQ(pts.size(), static_cast<std::size_t>(n));
  for (auto [x, y] : pts) EXPECT_NEAR(y, 3.0 * (x - std::log(20.0)), 1e-6);
}

TEST(Outputs, ReportOfTrackTableHistograms) {
  auto dir = freshDir("track");
  // 6 matched grains with known rotations and translations, 1 lost (id1 = 0)
  std::string t = "id0,id1,dx,dy,dz,rotation_deg,qw,qx,qy,qz,rotation_reliable,cost,residual,fractured,fragment_count,fragment_volume_sum\n";
  const double rot[] = {1, 2, 2, 3, 5, 8};
  for (int i = 0; i < 6; ++i)
    t += fmt::format("{},{},{},0,{},{},1,0,0,0,1,0,0,{},1,0\n", i + 1, i + 1, 3e-6 * (i + 1), 4e-6 * (i + 1), rot[i], i == 5 ? 1 : 0);
  t += "7,0,0,0,0,0,1,0,0,0,0,0,0,0,0,0\n";
  put(dir / "tracks.csv", t);
  auto r = runGrainlab(fmt::format("--quiet report {} --no-renders", dir.string()));
  ASSERT_EQ(r.code, 0) << r.output;
  std::string html = slurp(dir / "report.html");
  EXPECT_TRUE(contains(html, "<th>matched</th><td>6</td>")) << html;
  EXPECT_TRUE(contains(html, "<th>lost</th><td>1</td>")) << html;
  EXPECT_TRUE(contains(html, "<th>fractured</th><td>1</td>")) << html;
  EXPECT_TRUE(contains(html, "<th>mean rotation (deg)</th><td>3.5</td>")) << html;
  // |d| = 5 um x (i+1): mean 17.5 um
  EXPECT_TRUE(contains(html, "<th>mean translation (um)</th><td>17.5</td>")) << html;
  if (!grainlab::gnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed";
  double total = 0;
  for (auto [c, k] : datBlock(dir / "figures" / "tracks_rotation_hist.dat")) total += k;
  EXPECT_DOUBLE_EQ(total, 6.0);
  total = 0;
  for (auto [c, k] : datBlock(dir / "figures" / "tracks_translation_hist.dat")) total += k;
  EXPECT_DOUBLE_EQ(total, 6.0);
}

TEST(Outputs, ReportOfSimulateFolderWithResidualsAgainstTheBundle) {
  auto dir = freshDir("simreport");
  auto bundle = dir / "bundle";
  // recorded: stress 1 MPa per % strain; simulated: 1.5x that -> rms residual / rms recorded = 0.5
  std::string rec = "axial_strain,axial_displacement,top_force,bottom_force,axial_stress\n";
  std::string sim = "axial_strain,axial_displacement,top_force,bottom_force,axial_stress,lateral_stress,fractured_fraction,broken_bond_fraction\n";
  for (int i = 0; i <= 10; ++i) {
    double e = 0.004 * i, s = 1e8 * e;
    rec += fmt::format("{},{},{},{},{}\n", e, e * 2e-3, s * 1e-6, s * 0.8e-6, s);
    sim += fmt::format("{},{},{},{},{},{},{},{}\n", e, e * 2e-3, 1.5 * s * 1e-6, 1.2 * s * 1e-6, 1.5 * s, 0.5 * s, 0.1 * i, 0.02 * i);
  }
  put(bundle / "load.csv", rec);
  put(bundle / "scan_000.csv", "id,x,y,z,radius\n1,0,0,1e-3,3e-4\n2,1e-3,0,2e-3,3e-4\n");
  put(bundle / "scan_001.csv", "id,x,y,z,radius\n1,0,0,0.99e-3,3e-4\n2,1e-3,0,1.98e-3,3e-4\n");
  auto run = dir / "run";
  put(run / "load.csv", sim);
  put(run / "scan_000.csv", "id,x,y,z,radius,qw,qx,qy,qz\n1,0,0,1e-3,3e-4,1,0,0,0\n2,1e-3,0,2e-3,3e-4,1,0,0,0\n");
  // simulated: grain 1 moves 10 um more down than recorded, grain 2 as recorded; grain 2 rotates 10 deg
  const double q = std::cos(5.0 * M_PI / 180), qs = std::sin(5.0 * M_PI / 180);
  put(run / "scan_001.csv", fmt::format("id,x,y,z,radius,qw,qx,qy,qz\n1,0,0,0.98e-3,3e-4,1,0,0,0\n2,1e-3,0,1.98e-3,3e-4,{},0,0,{}\n", q, qs));
  put(run / "summary.json", R"({"test": "oedometer", "completed": true, "particles": 2, "bonds": 0, "steps": 100})");
  put(run / "run.json", fmt::format(R"({{"command": "simulate", "experiment": "{}"}})", bundle.string()));
  auto r = runGrainlab(fmt::format("--quiet report {} --no-renders", run.string()));
  ASSERT_EQ(r.code, 0) << r.output;
  std::string html = slurp(run / "report.html");
  EXPECT_TRUE(contains(html, "Simulation (oedometer)")) << html;
  EXPECT_TRUE(contains(html, "<th>peak axial stress (Pa)</th><td>6e+06</td>")) << html;
  EXPECT_TRUE(contains(html, "<th>rms residual axial_stress / rms recorded</th><td>0.5</td>")) << html;
  EXPECT_TRUE(contains(html, "<th>rms residual top_force / rms recorded</th><td>0.5</td>")) << html;
  // mean |position residual| = (10 + 0) / 2 um
  EXPECT_TRUE(contains(html, "<th>scan_001.csv: mean |position residual| (um)</th><td>5</td>")) << html;
  if (!grainlab::gnuplotAvailable()) GTEST_SKIP() << "gnuplot not installed";
  for (const char* f : {"stress_strain", "load_displacement", "fracture", "residual_axial_stress", "residual_map_scan_001",
                        "rotation_hist", "translation_hist"}) {
    EXPECT_TRUE(fs::exists(run / "figures" / (std::string(f) + ".png"))) << f;
    EXPECT_TRUE(contains(html, std::string("figures/") + f + ".png")) << f;
  }
  // load-displacement: top and bottom series, in mm and N
  auto top = datBlock(run / "figures" / "load_displacement.dat");
  ASSERT_EQ(top.size(), 11u);
  EXPECT_NEAR(top.back().first, 0.04 * 2e-3 * 1e3, 1e-9);
  EXPECT_NEAR(top.back().second, 1.5 * 1e8 * 0.04 * 1e-6, 1e-9);
  // fractured % vs strain
  auto fr = datBlock(run / "figures" / "fracture.dat");
  ASSERT_EQ(fr.size(), 11u);
  EXPECT_NEAR(fr.back().second, 100.0, 1e-9);
  // rotation histogram: one grain at 0 deg, one at 10 deg
  double total = 0, maxAngle = 0;
  for (auto [c, k] : datBlock(run / "figures" / "rotation_hist.dat")) {
    total += k;
    if (k > 0) maxAngle = c;
  }
  EXPECT_DOUBLE_EQ(total, 2.0);
  EXPECT_GT(maxAngle, 9.0);
}

TEST(Outputs, ReportRefusesAFolderWithNothingFromGrainlab) {
  auto dir = freshDir("empty");
  put(dir / "notes.txt", "hello");
  auto r = runGrainlab(fmt::format("--quiet report {}", dir.string()));
  EXPECT_EQ(r.code, 3) << r.output;  // Io
  EXPECT_TRUE(contains(r.output, "nothing grainlab wrote was found")) << r.output;
  auto m = runGrainlab(fmt::format("--quiet report {}", (dir / "missing").string()));
  EXPECT_EQ(m.code, 3) << m.output;
}

TEST(Outputs, XrdLoadSeriesReproducesSeedTable31) {
  const fs::path data = fs::path(GRAINLAB_SHARED_DIR) / "reference" / "seed" / "table3_1_lattice_strain.csv";
  const fs::path fits = fs::path(GRAINLAB_SHARED_DIR) / "reference" / "seed" / "table3_1_fits.csv";
  if (!fs::exists(data) || !fs::exists(fits)) GTEST_SKIP() << "shared reference data absent: " << data;
  auto dir = freshDir("loadseries");
  auto r = runGrainlab(fmt::format("--quiet xrd load-series {} --out {}", data.string(), dir.string()));
  ASSERT_EQ(r.code, 0) << r.output;
  // expected slopes (N per %) from the seed table; text columns, so parsed by hand
  std::map<std::string, std::pair<double, double>> want, got;
  auto readFits = [](const fs::path& p, int kCol, int r2Col, std::map<std::string, std::pair<double, double>>& out) {
    std::ifstream in(p);
    std::string l;
    std::getline(in, l);
    while (std::getline(in, l)) {
      std::vector<std::string> c;
      std::stringstream ss(l);
      std::string x;
      while (std::getline(ss, x, ',')) c.push_back(x);
      if (c.size() <= static_cast<std::size_t>(std::max(kCol, r2Col))) continue;
      out[c[0] + "/" + c[1]] = {std::stod(c[kCol]), std::stod(c[r2Col])};
    }
  };
  readFits(fits, 2, 3, want);
  readFits(dir / "load_series_fits.csv", 3, 4, got);
  ASSERT_FALSE(want.empty());
  int compared = 0;
  for (const auto& [key, kr] : want) {
    if (key == "1/bottom") continue;  // partial fracture above 14.75 N (seed note): the seed fitted a subset
    ASSERT_TRUE(got.count(key)) << key;
    EXPECT_NEAR(got[key].first, kr.first, 0.002 * kr.first + 0.06) << key;
    EXPECT_NEAR(got[key].second, kr.second, 0.0015) << key;
    ++compared;
  }
  EXPECT_GE(compared, 4);
  auto rep = runGrainlab(fmt::format("--quiet report {} --no-renders", dir.string()));
  ASSERT_EQ(rep.code, 0) << rep.output;
  std::string html = slurp(dir / "report.html");
  EXPECT_TRUE(contains(html, "Lattice strain vs load")) << html;
  if (grainlab::gnuplotAvailable()) EXPECT_TRUE(contains(html, "figures/load_series_ezz_vs_load.png"));
}

TEST(Outputs, ViewScriptsBesideImagingOutputs) {
  auto dir = freshDir("views");
  grainlab::LabelVolume L(12, 12, 12, 20e-6);
  for (int k = 2; k < 10; ++k)
    for (int j = 2; j < 10; ++j)
      for (int i = 2; i < 10; ++i) L(i, j, k) = i < 6 ? 1 : 2;
  grainlab::io::writeVolume((dir / "labels.h5").string(), L);
  auto a = runGrainlab(fmt::format("--quiet label-export {} --out {}", (dir / "labels.h5").string(), (dir / "surf.vtp").string()));
  ASSERT_EQ(a.code, 0) << a.output;
  auto b = runGrainlab(fmt::format("--quiet label-export {} --out {}", (dir / "labels.h5").string(), (dir / "lab.vti").string()));
  ASSERT_EQ(b.code, 0) << b.output;
  auto c = runGrainlab(fmt::format("--quiet grains {} --csv {} --vtp {} --vtu {}", (dir / "labels.h5").string(),
                                   (dir / "grains.csv").string(), (dir / "g.vtp").string(), (dir / "g.vtu").string()));
  ASSERT_EQ(c.code, 0) << c.output;
  std::string s = slurp(dir / "surf_vtp_view.py");
  EXPECT_TRUE(contains(s, "surfaces, surface_by = 'surf.vtp', 'grain_id'")) << s;
  EXPECT_TRUE(contains(s, "camera = 'iso'")) << s;
  std::string v = slurp(dir / "lab_vti_view.py");
  EXPECT_TRUE(contains(v, "image, image_array = 'lab.vti', 'label'")) << v;
  EXPECT_TRUE(contains(slurp(dir / "g_vtp_view.py"), "surfaces, surface_by = 'g.vtp'"));
  std::string u = slurp(dir / "g_vtu_view.py");
  EXPECT_TRUE(contains(u, "particles, colour_by, particle_opacity = 'g.vtu', 'coordination_number'")) << u;
  // the surfaces carry both labels
  auto rep = runGrainlab(fmt::format("--quiet report {} --no-renders", dir.string()));
  ASSERT_EQ(rep.code, 0) << rep.output;
  std::string html = slurp(dir / "report.html");
  EXPECT_TRUE(contains(html, "surf.vtp")) << html;
  EXPECT_TRUE(contains(html, "grain_id (cell)")) << html;
  EXPECT_TRUE(contains(html, "<th>grains</th><td>2</td>")) << html;
}

TEST(Outputs, DiagnoseProgressOnTerminalAndReportKeepsItsOwn) {
  const fs::path rec = fs::path(GRAINLAB_SHARED_DIR) / "experiments" / "P1_wall_friction_public";
  if (!fs::exists(rec / "experiment.json")) GTEST_SKIP() << "shared recording absent: " << rec;
  if (!haveScript()) GTEST_SKIP() << "util-linux `script` (pseudo-terminal) not installed";
  auto dir = freshDir("diagprogress");
  const std::string args = fmt::format("diagnose {} --forward column --budget-minutes 0.05 --threads 1 --no-plots --out {}",
                                       rec.string(), (dir / "d").string());
  std::FILE* p = ::popen(fmt::format("script -qfec \"{} {}\" /dev/null 2>&1", GRAINLAB_EXE, args).c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ::pclose(p);
  EXPECT_TRUE(contains(out, "grainlab diagnose: budget used")) << out;
  EXPECT_TRUE(contains(out, "simulations (")) << out;
  EXPECT_TRUE(contains(out, "ETA")) << out;
  auto piped = runGrainlab(args);
  ASSERT_EQ(piped.code, 0) << piped.output;
  EXPECT_FALSE(contains(piped.output, "budget used")) << piped.output;
  // grainlab report on the diagnose folder: its report.html stays, the summary goes to run_report.html
  const std::string own = slurp(dir / "d" / "report.html");
  auto r = runGrainlab(fmt::format("--quiet report {} --no-renders", (dir / "d").string()));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "run_report.html")) << r.output;
  EXPECT_EQ(slurp(dir / "d" / "report.html"), own);
  std::string html = slurp(dir / "d" / "run_report.html");
  EXPECT_TRUE(contains(html, "<th>missing physics</th>")) << html;
}

TEST(Outputs, ReportOfXrdPredictStrains) {
  auto dir = freshDir("xrdpredict");
  put(dir / "stress.csv", "id,sxx,syy,szz,sxy,sxz,syz\n1,1e6,1e6,5e6,0,0,0\n2,2e6,1e6,8e6,0,0,0\n3,1e6,2e6,3e6,1e5,0,0\n");
  fs::create_directories(dir / "out");
  auto p = runGrainlab(fmt::format("--quiet xrd predict --stress {} --out {}", (dir / "stress.csv").string(),
                                   (dir / "out" / "strains.csv").string()));
  ASSERT_EQ(p.code, 0) << p.output;
  grainlab::Table t = grainlab::readCsv((dir / "out" / "strains.csv").string());
  double mean = 0;
  for (double v : t.col("ezz")) mean += v / 3.0;
  auto r = runGrainlab(fmt::format("--quiet report {} --no-renders", (dir / "out").string()));
  ASSERT_EQ(r.code, 0) << r.output;
  std::string html = slurp(dir / "out" / "report.html");
  EXPECT_TRUE(contains(html, fmt::format("<th>mean eps_zz</th><td>{:.4g}</td>", mean))) << html;
  EXPECT_TRUE(contains(html, "<th>grains</th><td>3</td>")) << html;
  if (grainlab::gnuplotAvailable()) {
    double total = 0;
    for (auto [c, k] : datBlock(dir / "out" / "figures" / "strains_ezz_hist.dat")) total += k;
    EXPECT_DOUBLE_EQ(total, 3.0);
  }
}
