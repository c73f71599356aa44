#include "grainlab/dem/experiment.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <set>
#include <unordered_set>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/dem/stability.h"

namespace fs = std::filesystem;

namespace grainlab::dem {

namespace {
constexpr const char* kFormat = "grainlab-experiment/1";

std::string num(double v) { return fmt::format("{:.9g}", v); }

double positive(const Json& j, const std::string& key, const std::string& file, const std::string& prefix) {
  double v = jsonNumber(j, key, file, prefix);
  if (!(v > 0)) throwValue(file, prefix + "." + key, num(v), "must be positive", "a number > 0");
  return v;
}

Vec3 vec3(const Json& j, const std::string& key, const std::string& file, const std::string& prefix) {
  std::string f = prefix + "." + key;
  if (!j.contains(key)) throwFormat(file, f, {}, "missing key", "[x, y, z]");
  const Json& a = j.at(key);
  if (!a.is_array() || a.size() != 3) throwFormat(file, f, a.dump(), "not a 3-vector", "[x, y, z]");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!a[i].is_number()) throwFormat(file, f, a.dump(), "not a number", "[x, y, z] numbers");
    v[i] = a[i].get<double>();
    if (!std::isfinite(v[i])) throwValue(file, f, a.dump(), "not finite", "finite numbers");
  }
  return v;
}
}  // namespace

const char* testKindName(TestKind k) {
  switch (k) {
    case TestKind::Oedometer: return "oedometer";
    case TestKind::Triaxial: return "triaxial";
    case TestKind::SingleParticle: return "single_particle";
  }
  return "?";
}

double SpecimenGeometry::area() const {
  if (shape == SpecimenShape::Cylinder) return M_PI * radius * radius;
  return (boxMax.x() - boxMin.x()) * (boxMax.y() - boxMin.y());
}
double SpecimenGeometry::initialHeight() const {
  return shape == SpecimenShape::Cylinder ? height : boxMax.z() - boxMin.z();
}
double SpecimenGeometry::volume() const { return area() * initialHeight(); }

std::int64_t Scan::find(std::int64_t id) const {
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == id) return static_cast<std::int64_t>(i);
  return -1;
}

const Scan& Experiment::initialScan() const {
  if (scans.empty()) throw Error(Error::Info{ErrorKind::Format, folder, "scans", {}, "no scans", "scan_000 first"});
  return scans.front();
}

const std::vector<std::string>& knownCurveColumns() {
  static const std::vector<std::string> k = {"axial_strain",   "axial_displacement", "top_force",
                                             "bottom_force",   "axial_stress",       "lateral_stress",
                                             "deviator_stress", "volumetric_strain", "fractured_fraction"};
  return k;
}

void requireBundlePath(const std::string& rel, const std::string& field, const std::string& file) {
  if (rel.empty()) throwFormat(file, field, rel, "empty path", "a file name inside the bundle folder");
  if (rel.find('\\') != std::string::npos)
    throwFormat(file, field, rel, "backslash in path", "a '/'-separated relative path inside the bundle folder");
  if (rel.find('\0') != std::string::npos) throwFormat(file, field, rel, "NUL in path", "a relative path");
  fs::path p(rel);
  if (p.is_absolute() || rel.front() == '/' || p.has_root_name())
    throwFormat(file, field, rel, "absolute path leaves the bundle folder", "a relative path inside the bundle folder");
  for (const auto& part : p) {
    std::string s = part.string();
    if (s == "..") throwFormat(file, field, rel, "path leaves the bundle folder ('..')", "a relative path inside the bundle folder");
    if (s.empty()) throwFormat(file, field, rel, "empty path component", "a relative path inside the bundle folder");
  }
}

Scan readScan(const std::string& path, const ExperimentReadOptions& options) {
  Table t = readCsv(path);
  t.requireColumns({"id", "x", "y", "z", "radius"}, path);
  t.requireFinite(path);
  Scan s;
  s.file = fs::path(path).filename().string();
  const std::size_t n = t.rows();
  if (n == 0) throwFormat(path, "rows", "0", "scan has no grains", "at least one grain row");
  bool anyQ = t.has("qw") || t.has("qx") || t.has("qy") || t.has("qz");
  if (anyQ) t.requireColumns({"qw", "qx", "qy", "qz"}, path);
  s.hasOrientation = anyQ;
  s.hasFractured = t.has("fractured");
  std::unordered_set<std::int64_t> seen;
  s.ids.reserve(n);
  for (std::size_t r = 0; r < n; ++r) {
    double idv = t.at(r, "id");
    if (idv != std::floor(idv) || idv < 0 || idv > 9.0e15)
      throwValue(path, fmt::format("id (row {})", r + 1), num(idv), "grain id is not a non-negative integer",
                 "an integer >= 0");
    auto id = static_cast<std::int64_t>(idv);
    if (!seen.insert(id).second)
      throwValue(path, fmt::format("id (row {})", r + 1), std::to_string(id), "duplicate grain id", "unique ids");
    s.ids.push_back(id);
    s.positions.emplace_back(t.at(r, "x"), t.at(r, "y"), t.at(r, "z"));
    double rad = t.at(r, "radius");
    if (!(rad > 0))
      throwValue(path, fmt::format("radius (row {}, id {})", r + 1, id), num(rad), "radius must be positive",
                 "a radius > 0 m");
    s.radii.push_back(rad);
    if (anyQ) {
      Quat q(t.at(r, "qw"), t.at(r, "qx"), t.at(r, "qy"), t.at(r, "qz"));
      double norm = std::sqrt(q.w() * q.w() + q.vec().squaredNorm());
      if (std::abs(norm - 1.0) > options.quaternionTolerance)
        throwValue(path, fmt::format("qw,qx,qy,qz (row {}, id {})", r + 1, id), num(norm),
                   "orientation quaternion is not unit", "|q| = 1");
      q.normalize();
      s.orientations.push_back(q);
    }
    if (s.hasFractured) {
      double f = t.at(r, "fractured");
      if (f != 0.0 && f != 1.0)
        throwValue(path, fmt::format("fractured (row {}, id {})", r + 1, id), num(f), "not a flag", "0 or 1");
      s.fractured.push_back(static_cast<std::uint8_t>(f));
    }
  }
  return s;
}

namespace {

void validateScan(const Scan& s, const std::string& src) {
  const std::size_t n = s.ids.size();
  if (n == 0) throwFormat(src, "ids", "0", "scan has no grains", "at least one grain");
  if (s.positions.size() != n || s.radii.size() != n || (s.hasOrientation && s.orientations.size() != n) ||
      (s.hasFractured && s.fractured.size() != n))
    throwFormat(src, "columns", {}, "columns of different lengths", "one entry per grain in every column");
  std::unordered_set<std::int64_t> seen;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.ids[i] < 0) throwValue(src, "id", std::to_string(s.ids[i]), "negative grain id", "id >= 0");
    if (!seen.insert(s.ids[i]).second) throwValue(src, "id", std::to_string(s.ids[i]), "duplicate grain id", "unique ids");
    if (!s.positions[i].allFinite()) throwValue(src, fmt::format("x,y,z (id {})", s.ids[i]), "nan", "not finite", "finite");
    if (!(s.radii[i] > 0) || !std::isfinite(s.radii[i]))
      throwValue(src, fmt::format("radius (id {})", s.ids[i]), num(s.radii[i]), "radius must be positive", "> 0");
    if (s.hasOrientation && std::abs(s.orientations[i].norm() - 1.0) > 1e-3)
      throwValue(src, fmt::format("q (id {})", s.ids[i]), num(s.orientations[i].norm()), "quaternion not unit", "|q| = 1");
    if (s.hasFractured && s.fractured[i] > 1)
      throwValue(src, fmt::format("fractured (id {})", s.ids[i]), std::to_string(s.fractured[i]), "not a flag", "0 or 1");
  }
}

void validateCurves(const Table& t, const std::string& src) {
  t.requireColumns({"axial_strain"}, src);
  t.requireFinite(src);
  if (t.rows() == 0) throwFormat(src, "rows", "0", "no samples", "at least one row");
}

void validateSpecimen(const SpecimenGeometry& g, TestKind test, const std::string& src) {
  if (g.shape == SpecimenShape::Cylinder) {
    requireFinite(g.radius, "specimen.radius", src);
    requireFinite(g.height, "specimen.height", src);
    requireFinite(g.bottomZ, "specimen.bottom_z", src);
    if (!(g.radius > 0)) throwValue(src, "specimen.radius", num(g.radius), "must be positive", "> 0 m");
    if (!(g.height > 0)) throwValue(src, "specimen.height", num(g.height), "must be positive", "> 0 m");
  } else {
    if (!g.boxMin.allFinite() || !g.boxMax.allFinite())
      throwValue(src, "specimen.min/max", "nan", "not finite", "finite numbers");
    for (int i = 0; i < 3; ++i)
      if (!(g.boxMax[i] > g.boxMin[i]))
        throwValue(src, "specimen.max", fmt::format("[{}, {}, {}]", g.boxMax.x(), g.boxMax.y(), g.boxMax.z()),
                   "box max must exceed min on every axis", "max > min");
  }
  if (test == TestKind::Triaxial) {
    requireFinite(g.confiningStress, "specimen.confining_stress", src);
    if (!(g.confiningStress > 0))
      throwValue(src, "specimen.confining_stress", num(g.confiningStress), "must be positive for a triaxial test", "> 0 Pa");
  }
}

}  // namespace

void validateExperiment(const Experiment& e, const std::string& src) {
  validateSpecimen(e.specimen, e.test, src);
  requireFinite(e.density, "grain_material.density", src);
  if (!(e.density > 0)) throwValue(src, "grain_material.density", num(e.density), "must be positive", "> 0 kg/m^3");
  requireFinite(e.axialStrainRate, "loading.axial_strain_rate", src);
  if (!(e.axialStrainRate > 0))
    throwValue(src, "loading.axial_strain_rate", num(e.axialStrainRate), "must be positive", "> 0 1/s");
  requireBundlePath(e.curvesFile, "curves", src);
  validateCurves(e.curves, src + ":" + e.curvesFile);
  if (e.scans.empty()) throwFormat(src, "scans", "[]", "no scans listed", "at least scan_000 (the initial specimen)");
  std::set<std::string> files;
  for (std::size_t k = 0; k < e.scans.size(); ++k) {
    const Scan& s = e.scans[k];
    std::string f = fmt::format("scans[{}].file", k);
    requireBundlePath(s.file, f, src);
    if (s.file == e.curvesFile) throwValue(src, f, s.file, "scan file is the curves file", "distinct files");
    if (!files.insert(s.file).second) throwValue(src, f, s.file, "scan file listed twice", "distinct files");
    requireFinite(s.axialStrain, fmt::format("scans[{}].axial_strain", k), src);
    if (k == 0 && s.axialStrain != 0.0)
      throwValue(src, "scans[0].axial_strain", num(s.axialStrain), "the first scan is the initial specimen", "0");
    if (k > 0 && !(s.axialStrain >= e.scans[k - 1].axialStrain))
      throwValue(src, fmt::format("scans[{}].axial_strain", k), num(s.axialStrain), "scan strains must not decrease",
                 fmt::format(">= {}", e.scans[k - 1].axialStrain));
    if (!s.ids.empty() || k == 0) validateScan(s, src + ":" + s.file);
  }
  validateInitialPacking(e, src);
}

void validateInitialPacking(const Experiment& e, const std::string& src) {
  // the initial scan must be a physical packing inside the specimen (dem/stability.h): equivalent
  // spheres of touching CT grains overlap a little, a grain overlapping another by more than half its
  // radius or sticking half a radius out of the mould is a unit/origin/column mistake
  const Scan& s0 = e.initialScan();
  const std::string f = src + ":" + s0.file;
  constexpr double kMaxRatio = 0.5;
  checkGrainOverlaps(s0.positions, s0.radii, s0.ids, kMaxRatio, f);
  const SpecimenGeometry& g = e.specimen;
  if (g.shape == SpecimenShape::Cylinder)
    checkGrainsInsideCylinder(s0.positions, s0.radii, s0.ids, g.radius, g.bottomZ, g.bottomZ + g.height, kMaxRatio, f);
  else
    checkGrainsInsideBox(s0.positions, s0.radii, s0.ids, g.boxMin, g.boxMax, kMaxRatio, f);
  if (e.test == TestKind::SingleParticle && s0.size() != 1)
    throwValue(f, "grains", std::to_string(s0.size()), "a single_particle test crushes one grain between two platens",
               "exactly one grain in the initial scan");
}

Experiment readExperiment(const std::string& folder, const ExperimentReadOptions& options) {
  if (!fs::is_directory(folder)) throwIo(folder, "experiment bundle folder does not exist or is not a folder");
  const std::string manifest = (fs::path(folder) / "experiment.json").string();
  if (!fs::exists(manifest)) throwIo(manifest, "missing experiment.json (the bundle manifest)");
  Json j = readJsonFile(manifest);
  if (!j.is_object()) throwFormat(manifest, "(root)", {}, "manifest is not a JSON object", "an object");
  Experiment e;
  e.folder = folder;
  std::string fmtS = jsonString(j, "format", manifest);
  if (fmtS != kFormat) throwFormat(manifest, "format", fmtS, "unsupported bundle format", kFormat);
  std::string test = jsonString(j, "test", manifest);
  if (test == "oedometer") e.test = TestKind::Oedometer;
  else if (test == "triaxial") e.test = TestKind::Triaxial;
  else if (test == "single_particle") e.test = TestKind::SingleParticle;
  else throwValue(manifest, "test", test, "unknown test", "oedometer, triaxial or single_particle");
  if (j.contains("description")) {
    if (!j["description"].is_string()) throwFormat(manifest, "description", j["description"].dump(), "not a string", "a string");
    e.description = j["description"].get<std::string>();
  }
  const Json& sp = jsonObject(j, "specimen", manifest);
  std::string shape = jsonString(sp, "shape", manifest, "specimen");
  if (shape == "cylinder") {
    e.specimen.shape = SpecimenShape::Cylinder;
    e.specimen.radius = positive(sp, "radius", manifest, "specimen");
    e.specimen.height = positive(sp, "height", manifest, "specimen");
    e.specimen.bottomZ = jsonNumberOr(sp, "bottom_z", 0.0, manifest, "specimen");
  } else if (shape == "box") {
    e.specimen.shape = SpecimenShape::Box;
    e.specimen.boxMin = vec3(sp, "min", manifest, "specimen");
    e.specimen.boxMax = vec3(sp, "max", manifest, "specimen");
    e.specimen.height = e.specimen.boxMax.z() - e.specimen.boxMin.z();
    e.specimen.bottomZ = e.specimen.boxMin.z();
  } else {
    throwValue(manifest, "specimen.shape", shape, "unknown specimen shape", "cylinder or box");
  }
  if (e.test == TestKind::Triaxial) {
    e.specimen.confiningStress = positive(sp, "confining_stress", manifest, "specimen");
    std::string lb = sp.contains("lateral_boundary") ? jsonString(sp, "lateral_boundary", manifest, "specimen")
                                                     : std::string("rigid_servo");
    if (lb == "rigid_servo") e.specimen.lateralBoundary = LateralBoundary::RigidServo;
    else if (lb == "flexible_membrane") e.specimen.lateralBoundary = LateralBoundary::FlexibleMembrane;
    else throwValue(manifest, "specimen.lateral_boundary", lb, "unknown lateral boundary", "rigid_servo or flexible_membrane");
  }
  const Json& gm = jsonObject(j, "grain_material", manifest);
  e.density = positive(gm, "density", manifest, "grain_material");
  const Json& ld = jsonObject(j, "loading", manifest);
  std::string mp = ld.contains("moving_platen") ? jsonString(ld, "moving_platen", manifest, "loading") : "top";
  if (mp == "top") e.movingPlaten = MovingPlaten::Top;
  else if (mp == "both") e.movingPlaten = MovingPlaten::Both;
  else throwValue(manifest, "loading.moving_platen", mp, "unknown moving platen", "top or both");
  e.axialStrainRate = positive(ld, "axial_strain_rate", manifest, "loading");
  e.curvesFile = jsonString(j, "curves", manifest);
  requireBundlePath(e.curvesFile, "curves", manifest);
  const std::string curvesPath = (fs::path(folder) / e.curvesFile).string();
  if (!fs::is_regular_file(curvesPath)) throwIo(curvesPath, "curves file named in experiment.json is missing");
  e.curves = readCsv(curvesPath);
  validateCurves(e.curves, curvesPath);

  if (!j.contains("scans")) throwFormat(manifest, "scans", {}, "missing key", "a list of {file, axial_strain}");
  const Json& sc = j.at("scans");
  if (!sc.is_array() || sc.empty())
    throwFormat(manifest, "scans", sc.dump(), "no scans listed", "a non-empty list starting with scan_000");
  for (std::size_t k = 0; k < sc.size(); ++k) {
    std::string pre = fmt::format("scans[{}]", k);
    if (!sc[k].is_object()) throwFormat(manifest, pre, sc[k].dump(), "not an object", "{file, axial_strain}");
    std::string file = jsonString(sc[k], "file", manifest, pre);
    requireBundlePath(file, pre + ".file", manifest);
    double strain = jsonNumber(sc[k], "axial_strain", manifest, pre);
    const std::string p = (fs::path(folder) / file).string();
    const bool needed = k == 0 || options.loadLaterScans || options.requireLaterScans;
    if (needed && !fs::is_regular_file(p))
      throwIo(p, fmt::format("scan file named in experiment.json ({}.file) is missing", pre));
    Scan s;
    if (k == 0 || options.loadLaterScans) s = readScan(p, options);
    s.file = file;
    s.axialStrain = strain;
    e.scans.push_back(std::move(s));
  }
  validateExperiment(e, manifest);
  return e;
}

void writeScan(const std::string& path, const Scan& s) {
  std::vector<std::string> cols = {"id", "x", "y", "z", "radius"};
  if (s.hasOrientation) for (const char* c : {"qw", "qx", "qy", "qz"}) cols.emplace_back(c);
  if (s.hasFractured) cols.emplace_back("fractured");
  Table t(cols);
  for (std::size_t i = 0; i < s.ids.size(); ++i) {
    std::vector<double> row = {static_cast<double>(s.ids[i]), s.positions[i].x(), s.positions[i].y(),
                               s.positions[i].z(), s.radii[i]};
    if (s.hasOrientation) {
      const Quat& q = s.orientations[i];
      row.insert(row.end(), {q.w(), q.x(), q.y(), q.z()});
    }
    if (s.hasFractured) row.push_back(s.fractured[i]);
    t.addRow(row);
  }
  writeCsv(path, t);
}

void writeExperiment(const std::string& folder, const Experiment& e) {
  validateExperiment(e, folder);
  for (const auto& s : e.scans)
    if (s.ids.empty()) throwValue(folder, "scans", s.file, "scan not loaded; cannot write it", "loaded scans");
  ensureDirectory(folder);
  Json j;
  j["format"] = kFormat;
  j["test"] = testKindName(e.test);
  j["description"] = e.description;
  Json sp;
  if (e.specimen.shape == SpecimenShape::Cylinder) {
    sp["shape"] = "cylinder";
    sp["radius"] = e.specimen.radius;
    sp["height"] = e.specimen.height;
    sp["bottom_z"] = e.specimen.bottomZ;
  } else {
    sp["shape"] = "box";
    sp["min"] = {e.specimen.boxMin.x(), e.specimen.boxMin.y(), e.specimen.boxMin.z()};
    sp["max"] = {e.specimen.boxMax.x(), e.specimen.boxMax.y(), e.specimen.boxMax.z()};
  }
  if (e.test == TestKind::Triaxial) {
    sp["confining_stress"] = e.specimen.confiningStress;
    sp["lateral_boundary"] =
        e.specimen.lateralBoundary == LateralBoundary::RigidServo ? "rigid_servo" : "flexible_membrane";
  }
  j["specimen"] = sp;
  j["grain_material"] = {{"density", e.density}};
  j["loading"] = {{"moving_platen", e.movingPlaten == MovingPlaten::Top ? "top" : "both"},
                  {"axial_strain_rate", e.axialStrainRate}};
  j["curves"] = e.curvesFile;
  Json scans = Json::array();
  for (const auto& s : e.scans) scans.push_back({{"file", s.file}, {"axial_strain", s.axialStrain}});
  j["scans"] = scans;
  const fs::path dir(folder);
  writeCsv((dir / e.curvesFile).string(), e.curves);
  for (const auto& s : e.scans) {
    fs::path p = dir / s.file;
    if (p.has_parent_path()) ensureDirectory(p.parent_path().string());
    writeScan(p.string(), s);
  }
  writeJsonAtomic((dir / "experiment.json").string(), j);  // manifest last: a bundle is complete when it exists
}

}  // namespace grainlab::dem
