#include "grainlab/diagnose/recording.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <numbers>
#include <set>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/dem/experiment.h"

namespace grainlab::diagnose {
namespace fs = std::filesystem;

double TestSetup::area() const {
  if (shape == "cylinder") return std::numbers::pi * radius * radius;
  return (boxMax[0] - boxMin[0]) * (boxMax[1] - boxMin[1]);
}
double TestSetup::specimenHeight() const { return shape == "cylinder" ? height : boxMax[2] - boxMin[2]; }
double TestSetup::diameter() const { return shape == "cylinder" ? 2 * radius : std::sqrt(4 * area() / std::numbers::pi); }

Recording readRecording(const std::string& dir) {
  // parsing and validation live once, in dem/experiment.h; this converts into diagnose's structs
  dem::Experiment e = dem::readExperiment(dir);
  Recording rec;
  rec.dir = dir;
  rec.description = e.description;
  TestSetup& s = rec.setup;
  s.test = dem::testKindName(e.test);
  const auto& sp = e.specimen;
  s.shape = sp.shape == dem::SpecimenShape::Cylinder ? "cylinder" : "box";
  s.radius = sp.radius, s.height = sp.height, s.bottomZ = sp.bottomZ;
  for (int a = 0; a < 3; ++a) s.boxMin[a] = sp.boxMin[a], s.boxMax[a] = sp.boxMax[a];
  s.confiningStress = sp.confiningStress;
  if (e.test == dem::TestKind::Triaxial)
    s.lateralBoundary = sp.lateralBoundary == dem::LateralBoundary::RigidServo ? "rigid_servo" : "flexible_membrane";
  s.density = e.density;
  s.movingPlaten = e.movingPlaten == dem::MovingPlaten::Top ? "top" : "both";
  s.axialStrainRate = e.axialStrainRate;
  rec.load = e.curves;
  const std::string lp = (fs::path(dir) / e.curvesFile).string();
  if (rec.load.rows() < 3) throwFormat(lp, "rows", fmt::format("{}", rec.load.rows()), "too few samples for a diagnosis", ">= 3");
  // increasing strains (a monotonic test), or a loading path with unload–reload loops (rows in order,
  // docs/dem-scenarios.md "Loading path"): no repeated strain in consecutive rows, none below 0
  const auto& eps = rec.load.col("axial_strain");
  const bool monotonic = std::is_sorted(eps.begin(), eps.end());
  for (std::size_t i = 0; i < eps.size(); ++i) {
    if (i > 0 && eps[i] == eps[i - 1])
      throwValue(lp, fmt::format("axial_strain (row {})", i + 2), fmt::format("{}", eps[i]),
                 "axial strain repeats the previous row", "increasing strains, or a loading path that moves between rows");
    if (!monotonic && eps[i] < 0)
      throwValue(lp, fmt::format("axial_strain (row {})", i + 2), fmt::format("{}", eps[i]),
                 "a loading path with unload–reload loops must stay at axial strain >= 0", ">= 0");
  }
  for (const dem::Scan& sc : e.scans) {
    rec.scans.push_back(fromDemScan(sc));
  }
  return rec;
}

Scan fromDemScan(const dem::Scan& sc) {
  Scan o;
  o.file = sc.file;
  o.axialStrain = sc.axialStrain;
  o.hasOrientation = sc.hasOrientation;
  o.hasFractured = sc.hasFractured;
  for (std::size_t i = 0; i < sc.size(); ++i) {
    ScanGrain g;
    g.id = sc.ids[i];
    g.x = sc.positions[i].x(), g.y = sc.positions[i].y(), g.z = sc.positions[i].z();
    g.radius = sc.radii[i];
    if (sc.hasOrientation) g.qw = sc.orientations[i].w(), g.qx = sc.orientations[i].x(), g.qy = sc.orientations[i].y(), g.qz = sc.orientations[i].z();
    if (sc.hasFractured) g.fractured = sc.fractured[i];
    o.grains.push_back(g);
  }
  return o;
}

void writeRecording(const Recording& rec, const std::string& dir) {
  ensureDirectory(dir);
  const TestSetup& s = rec.setup;
  Json j;
  j["format"] = "grainlab-experiment/1";
  j["test"] = s.test;
  j["description"] = rec.description;
  Json sp;
  sp["shape"] = s.shape;
  if (s.shape == "cylinder") {
    sp["radius"] = s.radius, sp["height"] = s.height, sp["bottom_z"] = s.bottomZ;
  } else {
    sp["min"] = {s.boxMin[0], s.boxMin[1], s.boxMin[2]};
    sp["max"] = {s.boxMax[0], s.boxMax[1], s.boxMax[2]};
  }
  if (s.test == "triaxial") {
    sp["confining_stress"] = s.confiningStress;
    if (!s.lateralBoundary.empty()) sp["lateral_boundary"] = s.lateralBoundary;
  }
  j["specimen"] = sp;
  j["grain_material"] = {{"density", s.density}};
  j["loading"] = {{"moving_platen", s.movingPlaten}, {"axial_strain_rate", s.axialStrainRate}};
  j["curves"] = "load.csv";
  j["scans"] = Json::array();
  for (std::size_t k = 0; k < rec.scans.size(); ++k) {
    std::string file = fmt::format("scan_{:03d}.csv", k);
    j["scans"].push_back({{"file", file}, {"axial_strain", rec.scans[k].axialStrain}});
    const Scan& sc = rec.scans[k];
    std::vector<std::string> cols = {"id", "x", "y", "z", "radius"};
    if (sc.hasOrientation) cols.insert(cols.end(), {"qw", "qx", "qy", "qz"});
    if (sc.hasFractured) cols.push_back("fractured");
    Table t(cols);
    for (const ScanGrain& g : sc.grains) {
      std::vector<double> row = {double(g.id), g.x, g.y, g.z, g.radius};
      if (sc.hasOrientation) row.insert(row.end(), {g.qw, g.qx, g.qy, g.qz});
      if (sc.hasFractured) row.push_back(g.fractured);
      t.addRow(row);
    }
    writeCsv((fs::path(dir) / file).string(), t);
  }
  writeCsv((fs::path(dir) / "load.csv").string(), rec.load);
  writeJsonAtomic((fs::path(dir) / "experiment.json").string(), j);
}

double solidFraction(const Recording& rec) {
  double v = 0;
  for (const ScanGrain& g : rec.scans.at(0).grains) v += 4.0 / 3.0 * std::numbers::pi * g.radius * g.radius * g.radius;
  return v / (rec.setup.area() * rec.setup.specimenHeight());
}

double meanDiameter(const Recording& rec) {
  double d = 0;
  for (const ScanGrain& g : rec.scans.at(0).grains) d += 2 * g.radius;
  return d / rec.scans.at(0).grains.size();
}

}  // namespace grainlab::diagnose
