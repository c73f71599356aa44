#include <grainlab/xrd/load_series.h>

#include <grainlab/core/atomic_file.h>
#include <grainlab/core/error.h>

#include <cmath>
#include <sstream>

namespace grainlab::xrd {
namespace {
void check(const std::vector<double>& x, const std::vector<double>& y, std::size_t nmin) {
  if (x.size() != y.size())
    throwValue({}, "series", std::to_string(x.size()) + " vs " + std::to_string(y.size()), "x and y differ in length");
  if (x.size() < nmin) throwValue({}, "series", std::to_string(x.size()), "too few points for a linear fit",
                                  ">= " + std::to_string(nmin));
  for (std::size_t i = 0; i < x.size(); ++i) {
    requireFinite(x[i], "x[" + std::to_string(i) + "]");
    requireFinite(y[i], "y[" + std::to_string(i) + "]");
  }
}
}  // namespace

LinearFit fitThroughOrigin(const std::vector<double>& x, const std::vector<double>& y) {
  check(x, y, 2);
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += x[i] * y[i];
    sxx += x[i] * x[i];
    syy += y[i] * y[i];
  }
  if (sxx == 0) throwValue({}, "x", "all zero", "cannot fit a slope to x = 0 only");
  LinearFit f;
  f.slope = sxy / sxx;
  double ssr = 0;
  for (std::size_t i = 0; i < x.size(); ++i) ssr += std::pow(y[i] - f.slope * x[i], 2);
  f.r2 = syy > 0 ? 1 - ssr / syy : 1;
  f.n = static_cast<int>(x.size());
  f.throughOrigin = true;
  return f;
}

LinearFit fitWithIntercept(const std::vector<double>& x, const std::vector<double>& y) {
  check(x, y, 3);
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i] / n;
    my += y[i] / n;
  }
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  if (sxx == 0) throwValue({}, "x", "constant", "cannot fit a slope to constant x");
  LinearFit f;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  f.r2 = syy > 0 ? sxy * sxy / (sxx * syy) : 1;
  f.n = static_cast<int>(x.size());
  f.throughOrigin = false;
  return f;
}

std::vector<LoadSeries> readLoadSeriesCsv(const std::string& path) {
  std::stringstream ss(readTextFile(path));
  std::string line;
  const char* expect[] = {"test", "particle", "load_N", "exx_pct", "eyy_pct", "ezz_pct", "exy_pct", "exz_pct", "eyz_pct"};
  auto split = [](const std::string& l) {
    std::vector<std::string> out;
    std::stringstream s(l);
    std::string c;
    while (std::getline(s, c, ',')) {
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
      out.push_back(c);
    }
    return out;
  };
  if (!std::getline(ss, line)) throwFormat(path, "header", "", "empty file");
  const auto head = split(line);
  if (head.size() < 9) throwFormat(path, "header", line, "expected 9 columns", "test,particle,load_N,exx_pct,...,eyz_pct");
  for (int c = 0; c < 9; ++c)
    if (head[c] != expect[c]) throwFormat(path, "column " + std::to_string(c + 1), head[c], "unexpected column", expect[c]);
  std::vector<LoadSeries> out;
  std::size_t ln = 1;
  while (std::getline(ss, line)) {
    ++ln;
    if (line.empty() || line == "\r") continue;
    const auto c = split(line);
    if (c.size() < 9) throwFormat(path, "line " + std::to_string(ln), line, "expected 9 cells");
    double v[7];
    for (int k = 0; k < 7; ++k) {
      try {
        std::size_t pos = 0;
        v[k] = std::stod(c[2 + k], &pos);
        if (pos != c[2 + k].size()) throw std::invalid_argument("x");
      } catch (const std::exception&) {
        throwFormat(path, std::string(expect[2 + k]) + " (line " + std::to_string(ln) + ")", c[2 + k], "not a number");
      }
      requireFinite(v[k], expect[2 + k], path);
    }
    if (out.empty() || out.back().test != c[0] || out.back().particle != c[1]) {
      LoadSeries s;
      s.test = c[0];
      s.particle = c[1];
      out.push_back(s);
    }
    out.back().load.push_back(v[0]);
    out.back().strainPct.push_back({v[1], v[2], v[3], v[4], v[5], v[6]});
  }
  return out;
}

LinearFit fitLoadSeries(const LoadSeries& s, int component) {
  if (component < 0 || component > 5) throwValue({}, "component", std::to_string(component), "strain component index", "0..5");
  std::vector<double> x;
  for (const auto& e : s.strainPct) x.push_back(e[component]);
  return fitThroughOrigin(x, s.load);
}

}  // namespace grainlab::xrd
