/// @file bench_common.h
/// @brief Helpers shared by the fusion benchmark programs (bench/fusion/bench_*.cpp): upper median,
/// comma-separated number lists from argv, and one exported oedometer state directory
/// (grains.csv, contacts.csv, loads.csv, truth.csv with fx,fy,fz per contact).
#pragma once

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "grainlab/core/csv.h"
#include "grainlab/fusion/fusion_io.h"
#include "grainlab/fusion/synthetic_case.h"

namespace benchfusion {

/// Upper median (v[n/2] of the sorted values); 0 for an empty list.
inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

/// "1,2.5,3" -> {1, 2.5, 3}.
inline std::vector<double> parseList(const char* s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ',')) out.push_back(std::atof(t.c_str()));
  return out;
}

/// One state written by bench_oedometer (grains, contacts, loads and the DEM's true contact forces).
inline grainlab::fusion::SyntheticForceCase loadState(const std::filesystem::path& dir) {
  using namespace grainlab;
  using namespace grainlab::fusion;
  SyntheticForceCase c;
  c.grains = readForceGrainsCsv((dir / "grains.csv").string());
  c.contacts = readContactsCsv((dir / "contacts.csv").string(), c.grains.size());
  c.loads = readLoadsCsv((dir / "loads.csv").string());
  const Table t = readCsv((dir / "truth.csv").string());
  for (std::size_t r = 0; r < t.rows(); ++r) c.trueForce.emplace_back(t.at(r, "fx"), t.at(r, "fy"), t.at(r, "fz"));
  return c;
}

}  // namespace benchfusion
