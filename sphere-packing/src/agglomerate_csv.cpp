// Agglomerate CSV files (spheres.csv, bonds.csv) and random templates; core only.
#include <cmath>
#include <filesystem>

#include "grainlab/core/csv.h"
#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/packing/agglomerate_io.h"
#include "grainlab/packing/random_packing.h"

#include "agglomerate_detail.h"

namespace grainlab::packing {
using detail::checkAgglomerate;
using detail::joinPath;
void writeAgglomerateCsv(const std::string& dir, const Agglomerate& agg) {
  ensureDirectory(dir);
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
