// Private helpers shared by the agglomerate readers/writers (agglomerate_io.cpp, agglomerate_csv.cpp).
#pragma once
#include <cmath>
#include <filesystem>
#include <string>

#include "grainlab/core/error.h"
#include "grainlab/packing/agglomerate.h"

namespace grainlab::packing::detail {

inline std::string joinPath(const std::string& dir, const char* name) { return (std::filesystem::path(dir) / name).string(); }

inline PackingKind kindFromName(const std::string& s, const std::string& file) {
  if (s == "cubic") return PackingKind::Cubic;
  if (s == "hcp") return PackingKind::Hcp;
  if (s == "random") return PackingKind::Random;
  throwFormat(file, "kind", s, "unknown packing kind", "cubic, hcp or random");
}

/// Value error naming the file and row for a non-finite centre, a radius <= 0 or a bond index out of range.
inline void checkAgglomerate(const Agglomerate& a, const std::string& file) {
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

}  // namespace grainlab::packing::detail
