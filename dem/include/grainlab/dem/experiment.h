/// @file experiment.h
/// @brief Reader and writer of grainlab-experiment/1 bundles (shared/EXPERIMENT_FORMAT.md): a folder with
/// experiment.json (manifest), load.csv (macroscopic curves) and scan_NNN.csv (tracked grains).
///
/// The reader validates everything it reads and throws one grainlab::Error naming the file, the field
/// and the value for the first problem found: missing keys or columns, wrong types, NaN/Inf, negative
/// or zero sizes, unknown test kinds, duplicate grain ids, non-unit quaternions, paths that leave the
/// bundle folder (absolute paths, `..` components) and missing scan files. Unknown manifest keys and
/// unknown load.csv columns are kept/ignored (other tools may add them).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "grainlab/core/csv.h"
#include "grainlab/core/types.h"

namespace grainlab::dem {

enum class TestKind { Oedometer, Triaxial, SingleParticle };
const char* testKindName(TestKind k);  ///< "oedometer", "triaxial", "single_particle"

enum class SpecimenShape { Cylinder, Box };
enum class LateralBoundary { RigidServo, FlexibleMembrane };
enum class MovingPlaten { Top, Both };

/// The specimen's container. Cylinder: axis z, radius, height, bottomZ. Box: boxMin/boxMax.
struct SpecimenGeometry {
  SpecimenShape shape = SpecimenShape::Cylinder;
  double radius = 0;    ///< m (cylinder)
  double height = 0;    ///< m (cylinder; box: boxMax.z - boxMin.z)
  double bottomZ = 0;   ///< m (cylinder; box: boxMin.z)
  Vec3 boxMin = Vec3::Zero();
  Vec3 boxMax = Vec3::Zero();
  double confiningStress = 0;  ///< Pa, triaxial only (> 0 there)
  LateralBoundary lateralBoundary = LateralBoundary::RigidServo;  ///< triaxial only

  /// Cross-section area normal to z (m^2): pi r^2 or box x-y area.
  double area() const;
  /// Initial height along z (m).
  double initialHeight() const;
  /// Specimen volume (m^3).
  double volume() const;
};

/// One scan: tracked grains with their equivalent-sphere radius and (optional) orientation relative to
/// scan 000 and fracture flag.
struct Scan {
  std::string file;          ///< relative to the bundle folder, e.g. "scan_001.csv"
  double axialStrain = 0;    ///< axial strain at which the scan was taken (compression positive)
  std::vector<std::int64_t> ids;
  std::vector<Vec3> positions;   ///< m
  std::vector<double> radii;     ///< m, > 0
  bool hasOrientation = false;
  std::vector<Quat> orientations;  ///< unit quaternions (empty if !hasOrientation)
  bool hasFractured = false;
  std::vector<std::uint8_t> fractured;  ///< 0/1 (empty if !hasFractured)

  std::size_t size() const { return ids.size(); }
  /// Index of grain `id` in this scan, or -1.
  std::int64_t find(std::int64_t id) const;
};

/// An in-memory bundle.
struct Experiment {
  std::string folder;        ///< where it was read from (empty for an in-memory bundle)
  TestKind test = TestKind::Oedometer;
  std::string description;
  SpecimenGeometry specimen;
  double density = 2650.0;        ///< grain_material.density, kg/m^3
  MovingPlaten movingPlaten = MovingPlaten::Top;
  double axialStrainRate = 0;     ///< 1/s, > 0
  std::string curvesFile = "load.csv";
  Table curves;                   ///< load.csv; always has "axial_strain"
  std::vector<Scan> scans;        ///< scans[0] is the initial specimen (axial strain 0)

  const Scan& initialScan() const;
};

/// Column names known by the format (load.csv). "axial_strain" is required.
const std::vector<std::string>& knownCurveColumns();

struct ExperimentReadOptions {
  bool loadLaterScans = true;   ///< false: read only scan_000 (later scans listed, not loaded)
  bool requireLaterScans = true;  ///< with loadLaterScans = false: false accepts listed later scans that
                                  ///< do not exist (a simulation only needs their strains)
  double quaternionTolerance = 1e-3;  ///< | |q| - 1 | allowed
};

/// Reads and validates a bundle folder (throws grainlab::Error).
Experiment readExperiment(const std::string& folder, const ExperimentReadOptions& options = {});
/// Reads and validates one scan file (header id,x,y,z,radius[,qw,qx,qy,qz][,fractured]).
Scan readScan(const std::string& path, const ExperimentReadOptions& options = {});

/// Validates an in-memory bundle (the same checks as the reader); `source` names it in errors.
void validateExperiment(const Experiment& e, const std::string& source = "experiment");
/// Part of validateExperiment: the initial scan is a physical packing inside the specimen (no two
/// grains overlapping by more than half the smaller radius, no grain crossing a wall by more than half
/// its radius; a single_particle test has exactly one grain). Value errors name the file and grain ids.
void validateInitialPacking(const Experiment& e, const std::string& source = "experiment");

/// Checks that `relative` is a plain relative path inside a bundle (no absolute path, no "..", no empty
/// component, no backslash); throws a Format error naming `field` otherwise.
void requireBundlePath(const std::string& relative, const std::string& field, const std::string& file);

/// Writes a bundle atomically file by file (creates the folder): experiment.json, curves, scans.
/// Validates first; nothing is written when validation fails.
void writeExperiment(const std::string& folder, const Experiment& e);
/// Writes one scan CSV (orientations / fractured columns when present).
void writeScan(const std::string& path, const Scan& s);

}  // namespace grainlab::dem
