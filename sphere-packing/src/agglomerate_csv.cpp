// Agglomerate CSV files (spheres.csv, bonds.csv) and random templates; core only.
#include <cmath>
#include <filesystem>

#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/packing/agglomerate_io.h"
#include "grainlab/packing/random_packing.h"

namespace grainlab::packing {
namespace {

std::string joinPath(const std::string& dir, const char* name) { return (std::filesystem::path(dir) / name).string(); }

void ensureDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) throwIo(dir, "cannot create output directory: " + ec.message());
}

[[maybe_unused]] PackingKind kindFromName(const std::string& s, const std::string& file) {
  if (s == "cubic") return PackingKind::Cubic;
  if (s == "hcp") return PackingKind::Hcp;
  if (s == "random") return PackingKind::Random;
  throwFormat(file, "kind", s, "unknown packing kind", "cubic, hcp or random");
}

void checkAgglomerate(Agglomerate& a, const std::string& file) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a.centers[i].allFinite()) throwValue(file, "x,y,z", "row " + std::to_string(i), "non-finite sphere centre", "finite numbers");
    if (!(a.radii[i] > 0) || !std::isfinite(a.radii[i])) {
      throwValue(file, "radius", std::to_string(a.radii[i]) + " (row " + std::to_string(i) + ")", "sphere radius must be positive", "> 0");
    }
  }
  for (std::size_t b = 0; b < a.bonds.size(); ++b) {
    const Bond& bd = a.bonds[b];
    if (bd.i < 0 || bd.j < 0 || bd.i >= std::int32_t(a.size()) || bd.j >= std::int32_t(a.size()) || bd.i == bd.j) {
      throwValue(file, "i,j", std::to_string(bd.i) + "," + std::to_string(bd.j) + " (row " + std::to_string(b) + ")",
                 "bond index out of range", "0 <= i != j < " + std::to_string(a.size()));
    }
  }
}

}  // namespace

void writeAgglomerateCsv(const std::string& dir, const Agglomerate& agg) {
  ensureDir(dir);
  Table s({"x", "y", "z", "radius"});
  for (std::size_t i = 0; i < agg.size(); ++i) s.addRow({agg.centers[i].x(), agg.centers[i].y(), agg.centers[i].z(), agg.radii[i]});
  Table b({"i", "j"});
  for (const Bond& bd : agg.bonds) b.addRow({double(bd.i), double(bd.j)});
  writeCsv(joinPath(dir, "spheres.csv"), s);
  writeCsv(joinPath(dir, "bonds.csv"), b);
}

Agglomerate readAgglomerateCsv(const std::string& spheresCsv, const std::string& bondsCsv) {
  Agglomerate a;
  Table s = readCsv(spheresCsv);
  s.requireColumns({"x", "y", "z", "radius"}, spheresCsv);
  s.requireFinite(spheresCsv);
  for (std::size_t r = 0; r < s.rows(); ++r) {
    a.centers.emplace_back(s.at(r, "x"), s.at(r, "y"), s.at(r, "z"));
    a.radii.push_back(s.at(r, "radius"));
  }
  if (!bondsCsv.empty()) {
    Table b = readCsv(bondsCsv);
    b.requireColumns({"i", "j"}, bondsCsv);
    b.requireFinite(bondsCsv);
    for (std::size_t r = 0; r < b.rows(); ++r) {
      const double i = b.at(r, "i"), j = b.at(r, "j");
      if (i != std::floor(i) || j != std::floor(j)) {
        throwFormat(bondsCsv, "i,j", std::to_string(i) + "," + std::to_string(j), "bond indices must be integers", "zero-based row numbers");
      }
      a.bonds.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(j), b.has("radius_multiplier") ? b.at(r, "radius_multiplier") : 1.0});
    }
    checkAgglomerate(a, bondsCsv);
  } else {
    checkAgglomerate(a, spheresCsv);
  }
  return a;
}

void writeTemplate(const std::string& dir, const RandomTemplate& t) { writeAgglomerateCsv(dir, t.agglomerate); }

RandomTemplate readTemplate(const std::string& dir) {
  RandomTemplate t;
  t.agglomerate = readAgglomerateCsv(joinPath(dir, "spheres.csv"), joinPath(dir, "bonds.csv"));
  t.agglomerate.kind = PackingKind::Random;
  for (std::size_t i = 0; i < t.agglomerate.size(); ++i) {
    if (t.agglomerate.centers[i].norm() > 1.0 + 1e-6) {
      throwValue(joinPath(dir, "spheres.csv"), "x,y,z", "row " + std::to_string(i),
                 "template sphere centre outside the unit container", "a template normalised to radius 1");
    }
  }
  return t;
}

}  // namespace grainlab::packing
