#include <grainlab/xrd/formats.h>

#include <grainlab/core/atomic_file.h>
#include <grainlab/core/error.h>

#include <cmath>
#include <sstream>

namespace grainlab::xrd {
namespace {
std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string l;
  while (std::getline(ss, l)) {
    if (!l.empty() && l.back() == '\r') l.pop_back();
    out.push_back(l);
  }
  return out;
}
std::vector<std::string> words(const std::string& l) {
  std::vector<std::string> w;
  std::stringstream ss(l);
  std::string x;
  while (ss >> x) w.push_back(x);
  return w;
}
std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return {};
  const auto b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}
bool toNumber(const std::string& w, double& v) {
  try {
    std::size_t pos = 0;
    v = std::stod(w, &pos);
    return pos == w.size();
  } catch (const std::exception&) {
    return false;
  }
}
double numberAt(const std::string& w, const std::string& file, std::size_t line, const std::string& field) {
  double v;
  if (!toNumber(w, v))
    throwFormat(file, field, w, "not a number on line " + std::to_string(line), "a number");
  if (!std::isfinite(v)) throwValue(file, field, w, "non-finite value on line " + std::to_string(line));
  return v;
}
std::string fmt(double v, int prec = 8) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(prec);
  os << v;
  return os.str();
}
std::string g17(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}
}  // namespace

GveFile readGve(const std::string& path) {
  const auto L = lines(readTextFile(path));
  GveFile g;
  std::size_t i = 0;
  while (i < L.size() && trim(L[i]).empty()) ++i;
  if (i == L.size()) throwFormat(path, "cell", "", "empty .gve file", "a cell line a b c alpha beta gamma type");
  {
    const auto w = words(L[i]);
    if (w.size() < 6) throwFormat(path, "cell", L[i], "first line must hold the unit cell", "a b c alpha beta gamma [type]");
    g.cell = Lattice{numberAt(w[0], path, i + 1, "cell.a"), numberAt(w[1], path, i + 1, "cell.b"),
                     numberAt(w[2], path, i + 1, "cell.c"), numberAt(w[3], path, i + 1, "cell.alpha"),
                     numberAt(w[4], path, i + 1, "cell.beta"), numberAt(w[5], path, i + 1, "cell.gamma")};
    g.cell.validate(path);
    if (w.size() > 6) g.latticeType = w[6];
    ++i;
  }
  bool inRings = false;
  std::vector<std::string> cols;
  for (; i < L.size(); ++i) {
    const std::string t = trim(L[i]);
    if (t.empty()) continue;
    if (t[0] == '#') {
      const std::string body = trim(t.substr(1));
      const auto eq = body.find('=');
      if (eq != std::string::npos) {
        const std::string key = trim(body.substr(0, eq));
        double v;
        if (toNumber(trim(body.substr(eq + 1)), v)) {
          if (key == "wavelength") g.wavelength = v;
          if (key == "wedge") g.wedge = v;
        }
        continue;
      }
      const auto w = words(body);
      if (w.size() == 4 && w[0] == "ds") {
        inRings = true;
        continue;
      }
      if (!w.empty() && w[0] == "xr") {
        cols = w;
        g.peaks = Table(cols);
        inRings = false;
      }
      continue;
    }
    const auto w = words(t);
    if (cols.empty()) {
      if (inRings && w.size() == 4) {
        g.rings.push_back({numberAt(w[0], path, i + 1, "ds"), numberAt(w[1], path, i + 1, "h"),
                           numberAt(w[2], path, i + 1, "k"), numberAt(w[3], path, i + 1, "l")});
        continue;
      }
      throwFormat(path, "line " + std::to_string(i + 1), t, "data before the '# xr yr zr ...' column header");
    }
    if (g.peaks.rows() == 0 && w.size() > cols.size()) {
      // ImageD11 writes an unnamed trailing peak-id column in some versions: name the extras
      for (std::size_t c = cols.size(); c < w.size(); ++c) cols.push_back(c == 8 ? "spot3d_id" : "col" + std::to_string(c + 1));
      g.peaks = Table(cols);
    }
    if (w.size() != cols.size())
      throwFormat(path, "line " + std::to_string(i + 1), std::to_string(w.size()) + " values",
                  "wrong number of columns", std::to_string(cols.size()) + " columns");
    std::vector<double> row(w.size());
    for (std::size_t c = 0; c < w.size(); ++c) row[c] = numberAt(w[c], path, i + 1, cols[c]);
    g.peaks.addRow(row);
  }
  if (cols.empty()) throwFormat(path, "header", "", "no '# xr yr zr ...' column header", "ImageD11 .gve layout");
  return g;
}

void writeGve(const std::string& path, const GveFile& g) {
  std::ostringstream os;
  os << fmt(g.cell.a, 6) << ' ' << fmt(g.cell.b, 6) << ' ' << fmt(g.cell.c, 6) << ' ' << fmt(g.cell.alpha, 6) << ' '
     << fmt(g.cell.beta, 6) << ' ' << fmt(g.cell.gamma, 6) << ' ' << g.latticeType << "\n";
  os << "# wavelength = " << fmt(g.wavelength, 6) << "\n# wedge = " << fmt(g.wedge, 6) << "\n# ds h k l\n";
  for (const auto& r : g.rings)
    os << fmt(r[0], 6) << ' ' << std::lround(r[1]) << ' ' << std::lround(r[2]) << ' ' << std::lround(r[3]) << "\n";
  os << "#";
  for (const auto& c : g.peaks.columns()) os << ' ' << c;
  os << "\n";
  for (std::size_t r = 0; r < g.peaks.rows(); ++r) {
    for (std::size_t c = 0; c < g.peaks.cols(); ++c) os << (c ? " " : "") << fmt(g.peaks.col(c)[r], 6);
    os << "\n";
  }
  writeTextFileAtomic(path, os.str());
}

std::vector<Mat3> readUbi(const std::string& path) {
  const auto L = lines(readTextFile(path));
  std::vector<Mat3> out;
  std::vector<Vec3> rows;
  for (std::size_t i = 0; i < L.size(); ++i) {
    const std::string t = trim(L[i]);
    if (t.empty() || t[0] == '#') {
      if (!rows.empty() && !t.empty() && t.rfind("#UBI", 0) == 0)
        throwFormat(path, "line " + std::to_string(i + 1), t, "incomplete UBI before this line", "3 rows of 3 numbers");
      continue;
    }
    const auto w = words(t);
    if (w.size() != 3) throwFormat(path, "line " + std::to_string(i + 1), t, "a UBI row needs 3 numbers");
    rows.emplace_back(numberAt(w[0], path, i + 1, "ubi"), numberAt(w[1], path, i + 1, "ubi"),
                      numberAt(w[2], path, i + 1, "ubi"));
    if (rows.size() == 3) {
      Mat3 m;
      for (int r = 0; r < 3; ++r) m.row(r) = rows[r].transpose();
      if (std::abs(m.determinant()) < 1e-12)
        throwValue(path, "ubi " + std::to_string(out.size()), "det = 0", "singular UBI matrix");
      out.push_back(m);
      rows.clear();
    }
  }
  if (!rows.empty()) throwFormat(path, "ubi", std::to_string(rows.size()) + " rows", "truncated UBI at end of file");
  return out;
}

void writeUbi(const std::string& path, const std::vector<Mat3>& ubis) {
  std::ostringstream os;
  for (const Mat3& m : ubis) {
    for (int r = 0; r < 3; ++r) os << fmt(m(r, 0), 6) << ' ' << fmt(m(r, 1), 6) << ' ' << fmt(m(r, 2), 6) << "\n";
    os << "\n";
  }
  writeTextFileAtomic(path, os.str());
}

Table readFlt(const std::string& path) {
  const auto L = lines(readTextFile(path));
  std::vector<std::string> cols;
  Table t;
  for (std::size_t i = 0; i < L.size(); ++i) {
    const std::string s = trim(L[i]);
    if (s.empty()) continue;
    if (s[0] == '#') {
      if (cols.empty()) {
        const auto w = words(s.substr(1));
        if (!w.empty() && s.find('=') == std::string::npos) {
          cols = w;
          t = Table(cols);
        }
      }
      continue;
    }
    if (cols.empty()) throwFormat(path, "header", s, "no '# column names' header before the data");
    const auto w = words(s);
    if (w.size() != cols.size())
      throwFormat(path, "line " + std::to_string(i + 1), std::to_string(w.size()) + " values", "wrong number of columns",
                  std::to_string(cols.size()));
    std::vector<double> row(w.size());
    for (std::size_t c = 0; c < w.size(); ++c) row[c] = numberAt(w[c], path, i + 1, cols[c]);
    t.addRow(row);
  }
  if (cols.empty()) throwFormat(path, "header", "", "empty .flt file");
  return t;
}

void writeFlt(const std::string& path, const Table& t) {
  std::ostringstream os;
  os << "#";
  for (const auto& c : t.columns()) os << "  " << c;
  os << "\n";
  for (std::size_t r = 0; r < t.rows(); ++r) {
    for (std::size_t c = 0; c < t.cols(); ++c) os << (c ? " " : "") << fmt(t.col(c)[r], 6);
    os << "\n";
  }
  writeTextFileAtomic(path, os.str());
}

double ParFile::number(const std::string& key) const {
  auto it = values.find(key);
  if (it == values.end()) throwFormat(source, key, "", "missing parameter");
  double v;
  if (!toNumber(it->second, v)) throwFormat(source, key, it->second, "not a number");
  return v;
}
double ParFile::numberOr(const std::string& key, double fallback) const { return has(key) ? number(key) : fallback; }

ParFile readPar(const std::string& path) {
  ParFile p;
  p.source = path;
  const auto L = lines(readTextFile(path));
  for (std::size_t i = 0; i < L.size(); ++i) {
    const std::string s = trim(L[i]);
    if (s.empty() || s[0] == '#') continue;
    const auto sp = s.find_first_of(" \t");
    if (sp == std::string::npos) throwFormat(path, "line " + std::to_string(i + 1), s, "a parameter line needs 'key value'");
    p.values[s.substr(0, sp)] = trim(s.substr(sp));
  }
  return p;
}

void writePar(const std::string& path, const ParFile& p) {
  std::ostringstream os;
  for (const auto& [k, v] : p.values) os << k << ' ' << v << "\n";
  writeTextFileAtomic(path, os.str());
}

Detector detectorFromImageD11Par(const ParFile& par, int nY, int nZ) {
  if (nY <= 0 || nZ <= 0) throwValue(par.source, "detector size", std::to_string(nY) + "x" + std::to_string(nZ), "must be > 0");
  for (const char* k : {"tilt_x", "tilt_y", "tilt_z", "wedge", "chi"})
    if (std::abs(par.numberOr(k, 0)) > 1e-12)
      throwValue(par.source, k, par.values.at(k),
                 "tilted ImageD11 geometry is not converted (ImageD11's tilt convention differs from PolyXSim's)", "0");
  const double o11 = par.numberOr("o11", 1), o12 = par.numberOr("o12", 0), o21 = par.numberOr("o21", 0),
               o22 = par.numberOr("o22", 1);
  if (o12 != 0 || o21 != 0 || std::abs(o11) != 1 || std::abs(o22) != 1)
    throwValue(par.source, "o11,o12,o21,o22", g17(o11) + "," + g17(o12) + "," + g17(o21) + "," + g17(o22),
               "only axis flips are supported", "o12 = o21 = 0, o11 and o22 = +-1");
  Detector d;
  d.distance = par.number("distance") * 1e-6;
  d.ySize = par.number("y_size") * 1e-6;
  d.zSize = par.number("z_size") * 1e-6;
  d.yCenter = o11 < 0 ? (nY - 1) - par.number("y_center") : par.number("y_center");
  d.zCenter = o22 < 0 ? (nZ - 1) - par.number("z_center") : par.number("z_center");
  d.nY = nY;
  d.nZ = nZ;
  d.validate();
  return d;
}

std::vector<IndexedPeak> readPeaksCsv(const std::string& path) {
  const Table t = readCsv(path);
  t.requireColumns({"h", "k", "l", "tth", "eta", "omega"}, path);
  std::vector<IndexedPeak> out;
  const double d = M_PI / 180;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    IndexedPeak p;
    p.hkl = Vec3(t.at(r, "h"), t.at(r, "k"), t.at(r, "l"));
    for (int c = 0; c < 3; ++c)
      if (std::abs(p.hkl[c] - std::round(p.hkl[c])) > 1e-6)
        throwValue(path, std::string(1, "hkl"[c]) + " (row " + std::to_string(r + 1) + ")", g17(p.hkl[c]),
                   "Miller index is not an integer");
    if (p.hkl.isZero()) throwValue(path, "hkl (row " + std::to_string(r + 1) + ")", "0 0 0", "(000) is not a reflection");
    p.tth = t.at(r, "tth") * d;
    p.eta = t.at(r, "eta") * d;
    p.omega = t.at(r, "omega") * d;
    if (!(p.tth > 0 && p.tth < M_PI))
      throwValue(path, "tth (row " + std::to_string(r + 1) + ")", g17(t.at(r, "tth")), "2theta out of range",
                 "0 < tth < 180 degrees");
    out.push_back(p);
  }
  if (out.empty()) throwFormat(path, "rows", "0", "no peaks in the file");
  return out;
}

void writePeaksCsv(const std::string& path, const std::vector<IndexedPeak>& peaks) {
  Table t({"h", "k", "l", "tth", "eta", "omega"});
  const double d = 180 / M_PI;
  for (const auto& p : peaks) t.addRow({p.hkl.x(), p.hkl.y(), p.hkl.z(), p.tth * d, p.eta * d, p.omega * d});
  writeCsv(path, t);
}

}  // namespace grainlab::xrd
