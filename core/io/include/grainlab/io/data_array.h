/// @file data_array.h
/// @brief Named arrays attached to points/cells/rows of an output (scalars or 3-vectors), with units.
#pragma once
#include <string>
#include <variant>
#include <vector>

#include "grainlab/core/types.h"

namespace grainlab::io {

struct DataArray {
  std::string name;
  std::string unit;  ///< SI unit written as metadata ("" = dimensionless)
  std::variant<std::vector<double>, std::vector<Vec3>, std::vector<int>> values;

  std::size_t size() const {
    return std::visit([](const auto& v) { return v.size(); }, values);
  }
  static DataArray scalars(std::string n, std::vector<double> v, std::string u = {}) { return {std::move(n), std::move(u), std::move(v)}; }
  static DataArray vectors(std::string n, std::vector<Vec3> v, std::string u = {}) { return {std::move(n), std::move(u), std::move(v)}; }
  static DataArray ints(std::string n, std::vector<int> v) { return {std::move(n), {}, std::move(v)}; }
};

/// Key/value metadata written as VTK field data / HDF5 attributes (units, provenance, parameters).
struct FieldData {
  std::vector<std::pair<std::string, std::string>> strings;
  std::vector<std::pair<std::string, double>> numbers;
};

}  // namespace grainlab::io
