#include "grainlab/core/plot.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <sys/wait.h>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"

namespace grainlab {
namespace fs = std::filesystem;

Plot::Plot(std::string title, std::string xlabel, std::string ylabel)
    : mTitle(std::move(title)), mXLabel(std::move(xlabel)), mYLabel(std::move(ylabel)) {}

Plot& Plot::add(PlotSeries s) {
  if (s.x.size() != s.y.size())
    throw Error(ErrorKind::Internal, fmt::format("plot series '{}' has {} x and {} y values", s.title, s.x.size(), s.y.size()));
  if (!s.z.empty() && s.z.size() != s.x.size())
    throw Error(ErrorKind::Internal, fmt::format("plot series '{}' has {} x and {} z values", s.title, s.x.size(), s.z.size()));
  mSeries.push_back(std::move(s));
  return *this;
}

namespace {
std::string quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}
}  // namespace

std::string Plot::script(const std::string& dataFile, const std::string& terminal, const std::string& output) const {
  std::string s;
  s += fmt::format("set terminal {} size {},{} enhanced font 'Sans,11'\n", terminal, mWidth, mHeight);
  s += fmt::format("set output {}\n", quote(output));
  s += fmt::format("set title {} noenhanced\nset xlabel {} noenhanced\nset ylabel {} noenhanced\n", quote(mTitle),
                   quote(mXLabel), quote(mYLabel));
  if (!mY2Label.empty()) s += fmt::format("set y2label {} noenhanced\nset y2tics\nset ytics nomirror\n", quote(mY2Label));
  s += "set grid lc rgb '#dddddd'\n";
  s += fmt::format("set key {} noenhanced\n", mKey);
  if (mLogX) s += "set logscale x\n";
  if (mLogY) s += "set logscale y\n";
  s += "set style fill solid 0.5 border -1\n";
  bool anyZ = false;
  for (const auto& ser : mSeries) anyZ = anyZ || !ser.z.empty();
  if (anyZ) {
    if (!mCbLabel.empty()) s += fmt::format("set cblabel {} noenhanced\n", quote(mCbLabel));
    if (mSymmetric > 0)
      s += fmt::format("set cbrange [{:.9g}:{:.9g}]\nset palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\n", -mSymmetric,
                       mSymmetric);
  }
  bool any = false;
  std::string plot = "plot ";
  for (std::size_t i = 0; i < mSeries.size(); ++i) {
    const auto& ser = mSeries[i];
    if (ser.x.empty()) continue;
    if (any) plot += ", \\\n     ";
    if (!ser.z.empty()) {
      plot += fmt::format("{} index {} using 1:2:3 with points pt 7 ps 1.2 palette ", quote(dataFile), i);
    } else {
      plot += fmt::format("{} index {} using 1:2 with {} lw {} ", quote(dataFile), i, ser.style, ser.width);
      if (ser.style == "points" || ser.style == "linespoints") plot += "pt 7 ps 0.8 ";
      if (!ser.color.empty()) plot += fmt::format("lc rgb {} ", quote(ser.color));
    }
    plot += fmt::format("axes x1y{} title {}", ser.axis == 2 ? 2 : 1, quote(ser.title));
    any = true;
  }
  if (!any) s += "set label 1 'no data' at graph 0.5,0.5 center\nplot 2 notitle lc rgb '#ffffff'\n";
  else s += plot + "\n";
  s += "unset output\n";
  return s;
}

std::string Plot::render(const std::string& stem) const {
  if (!gnuplotAvailable()) throwIo("gnuplot", "gnuplot is not installed (Debian package gnuplot-nox); cannot render " + stem);
  std::string data;
  for (std::size_t i = 0; i < mSeries.size(); ++i) {
    data += fmt::format("# {}\n", mSeries[i].title);
    for (std::size_t k = 0; k < mSeries[i].x.size(); ++k) {
      double x = mSeries[i].x[k], y = mSeries[i].y[k];
      if (!mSeries[i].z.empty()) {
        double z = mSeries[i].z[k];
        if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) data += fmt::format("{:.9g} {:.9g} {:.9g}\n", x, y, z);
        continue;
      }
      if (std::isfinite(x) && std::isfinite(y)) data += fmt::format("{:.9g} {:.9g}\n", x, y);
    }
    if (mSeries[i].x.empty()) data += mSeries[i].z.empty() ? "nan nan\n" : "nan nan nan\n";
    data += "\n\n";
  }
  std::string dat = stem + ".dat";
  writeTextFileAtomic(dat, data);
  std::string png = stem + ".png", svg = stem + ".svg";
  AtomicOutput pngOut(png), svgOut(svg);
  std::string datName = fs::path(dat).string();
  std::string gp = script(datName, "pngcairo", pngOut.tempPath()) + script(datName, "svg", svgOut.tempPath());
  writeTextFileAtomic(stem + ".gp", script(fs::path(dat).filename().string(), "pngcairo", fs::path(png).filename().string()) +
                                        script(fs::path(dat).filename().string(), "svg", fs::path(svg).filename().string()));
  std::string runScript = stem + ".run.gp";
  writeTextFileAtomic(runScript, gp);
  std::string cmd = fmt::format("gnuplot {} 2>&1", quote(runScript));
  std::FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  if (p) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
  }
  int rc = p ? ::pclose(p) : -1;
  std::error_code ec;
  fs::remove(runScript, ec);
  if (rc != 0) throwIo(png, "gnuplot failed: " + out);
  pngOut.commit();
  svgOut.commit();
  return png;
}

std::pair<std::vector<double>, std::vector<double>> histogram(const std::vector<double>& values, int bins, double lo,
                                                              double hi) {
  if (bins < 1 || !(hi > lo)) throw Error(ErrorKind::Internal, "histogram needs bins >= 1 and hi > lo");
  std::vector<double> c(bins), n(bins, 0.0);
  double w = (hi - lo) / bins;
  for (int b = 0; b < bins; ++b) c[b] = lo + (b + 0.5) * w;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    int b = static_cast<int>(std::floor((v - lo) / w));
    if (b == bins && v == hi) b = bins - 1;
    if (b >= 0 && b < bins) n[b] += 1.0;
  }
  return {c, n};
}

bool gnuplotAvailable() {
  static const bool ok = std::system("command -v gnuplot >/dev/null 2>&1") == 0;
  return ok;
}

}  // namespace grainlab
