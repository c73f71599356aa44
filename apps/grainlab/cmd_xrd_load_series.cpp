// `grainlab xrd load-series`: per-grain applied load vs lattice strain, F = k eps fits (seed Table 3.1),
// written where `grainlab report` turns them into the eps_zz vs load figure (outputs.h, docs/outputs.md).
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <memory>

#include "commands.h"
#include "outputs.h"
#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/xrd/load_series.h"

namespace grainlab::cli {

namespace {
struct LoadSeriesArgs {
  std::string input, out;
  std::string component = "ezz";
  bool report = false;
};

void runLoadSeries(const LoadSeriesArgs& a) {
  static const char* names[] = {"exx", "eyy", "ezz", "exy", "exz", "eyz"};
  int comp = -1;
  for (int c = 0; c < 6; ++c)
    if (a.component == names[c]) comp = c;
  if (comp < 0) throwValue({}, "--component", a.component, "unknown strain component", "exx, eyy, ezz, exy, exz or eyz");
  const auto series = xrd::readLoadSeriesCsv(a.input);  // validates (file, line, column in errors)
  ensureDirectory(a.out);
  // the input in the seed layout (what the report plots), then the fits
  writeTextFileAtomic(a.out + "/load_series.csv", readTextFile(a.input));
  std::string csv = fmt::format("test,particle,points,k_N_per_pct_{0},r2_through_origin,slope_with_intercept,intercept_N,r2_centred\n",
                                a.component);
  Json fits = Json::array();
  for (const auto& s : series) {
    xrd::LinearFit f = xrd::fitLoadSeries(s, comp);
    Json j{{"test", s.test}, {"particle", s.particle}, {"points", f.n}, {"k_N_per_pct", f.slope}, {"r2", f.r2}};
    std::string extra = ",,";
    try {
      std::vector<double> x, y;
      for (std::size_t i = 0; i < s.load.size(); ++i) {
        x.push_back(s.strainPct[i][comp]);
        y.push_back(s.load[i]);
      }
      xrd::LinearFit g = xrd::fitWithIntercept(x, y);
      j["slope_with_intercept"] = g.slope;
      j["intercept_N"] = g.intercept;
      j["r2_centred"] = g.r2;
      extra = fmt::format("{:.10g},{:.10g},{:.10g}", g.slope, g.intercept, g.r2);
    } catch (const Error&) {  // fewer than 3 points or constant strain: the through-origin fit only
    }
    csv += fmt::format("{},{},{},{:.10g},{:.10g},{}\n", s.test, s.particle, f.n, f.slope, f.r2, extra);
    fits.push_back(j);
    if (!globals().quiet)
      std::printf("test %s %s: k = %.4g N per %% %s (R^2 %.3f, %d points)\n", s.test.c_str(), s.particle.c_str(), f.slope,
                  a.component.c_str(), f.r2, f.n);
  }
  writeTextFileAtomic(a.out + "/load_series_fits.csv", csv);
  writeJsonAtomic(a.out + "/load_series_fits.json",
                  Json{{"fit", "F = k eps (through the origin; eps in percent), uncentred R^2 (seed Table 3.1)"},
                       {"component", a.component}, {"input", std::filesystem::absolute(a.input).lexically_normal().string()},
                       {"grains", fits}});
  if (a.report) std::printf("%s\n", buildAnyRunReport(a.out).c_str());
}
}  // namespace

void registerXrdLoadSeries(CLI::App& xrd) {
  auto a = std::make_shared<LoadSeriesArgs>();
  auto* c = xrd.add_subcommand("load-series",
                               "per-grain applied load vs lattice strain: F = k eps fits through the origin (seed Table 3.1) "
                               "and with intercept; writes OUT/load_series.csv, load_series_fits.csv/.json (grainlab report "
                               "OUT plots eps_zz vs load)");
  c->add_option("SERIES", a->input, "CSV test,particle,load_N,exx_pct,eyy_pct,ezz_pct,exy_pct,exz_pct,eyz_pct")->required();
  c->add_option("--out", a->out, "output folder")->required();
  c->add_option("--component", a->component, "strain component fitted (default ezz)");
  c->add_flag("--report", a->report, "also build OUT/report.html (figures + fits)");
  c->callback([a] { runLoadSeries(*a); });
}

}  // namespace grainlab::cli
