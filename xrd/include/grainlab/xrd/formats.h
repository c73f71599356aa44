/// @file formats.h
/// @brief ImageD11 text formats (.gve g-vectors, .ubi / .map grain UBIs, .flt peak tables, .par parameter
/// files) read and written, plus the CSV peak table of `grainlab xrd fit` (h,k,l,tth,eta,omega in degrees).
/// Every reader throws grainlab::Error naming the file, line and field on malformed content; writers are atomic.
/// ImageD11 conventions: g in 1/angstrom WITHOUT 2pi, UBI = (UB)^-1 with rows = real-space lattice vectors,
/// distances in micrometres in .par files.
#pragma once
#include <grainlab/core/csv.h>
#include <grainlab/core/types.h>
#include <grainlab/xrd/crystal.h>
#include <grainlab/xrd/geometry.h>

#include <map>
#include <string>
#include <vector>

namespace grainlab::xrd {

struct GveFile {
  Lattice cell;
  std::string latticeType = "P";  ///< P, A, B, C, I, F, R
  double wavelength = 0;          ///< angstrom (0 if absent)
  double wedge = 0;
  std::vector<std::array<double, 4>> rings;  ///< ds h k l lines of the header
  Table peaks;                    ///< columns from the "# xr yr zr ..." header line
};
GveFile readGve(const std::string& path);
void writeGve(const std::string& path, const GveFile& gve);

/// .ubi (ImageD11 indexing output) and .map (with #UBI: blocks): all UBI matrices in file order.
std::vector<Mat3> readUbi(const std::string& path);
void writeUbi(const std::string& path, const std::vector<Mat3>& ubis);

/// .flt peak table: header "#  name name ..." then whitespace-separated numbers.
Table readFlt(const std::string& path);
void writeFlt(const std::string& path, const Table& table);

/// .par parameter file: "key value" lines (value may contain spaces).
struct ParFile {
  std::map<std::string, std::string> values;
  bool has(const std::string& key) const { return values.count(key) != 0; }
  /// Numeric value; throws Format error naming file and key if absent / not a number.
  double number(const std::string& key) const;
  double numberOr(const std::string& key, double fallback) const;
  std::string source;
};
ParFile readPar(const std::string& path);
void writePar(const std::string& path, const ParFile& par);

/// Detector of an ImageD11 .par file (distance, y/z_center, y/z_size in micrometres) in the PolyXSim pixel
/// convention of geometry.h: o11/o22 = -1 flip the pixel axes (yCenter = nY - 1 - y_center). Supported: o12 =
/// o21 = 0, o11, o22 = +-1 and zero tilts/wedge/chi (ImageD11's tilt convention differs; a Value error says so).
Detector detectorFromImageD11Par(const ParFile& par, int nY, int nZ);

/// A peak of the `xrd fit` CSV: Miller indices and angles (radians inside; degrees in the file).
struct IndexedPeak {
  Vec3 hkl = Vec3::Zero();
  double tth = 0, eta = 0, omega = 0;
};
/// Reads a CSV with columns h,k,l,tth,eta,omega (degrees; extra columns ignored). Errors name the file, row
/// and column; NaN/Inf and tth outside (0, 180) are refused.
std::vector<IndexedPeak> readPeaksCsv(const std::string& path);
void writePeaksCsv(const std::string& path, const std::vector<IndexedPeak>& peaks);

}  // namespace grainlab::xrd
