/// @file params.h
/// @brief Parameters declared once (name, unit, default, bounds, doc) and validated sets of values.
///
/// Every physics plug-in, scenario and algorithm declares its parameters as a ParamSpec list; the
/// CLI, the model file reader, the JSON writers and diagnose/ all work from these declarations.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace grainlab {

struct ParamSpec {
  std::string name;        ///< snake_case key, as in files and diagnosis.json
  std::string unit;        ///< SI unit ("" for dimensionless)
  double defaultValue = 0;
  double min = -1e300;     ///< inclusive lower bound
  double max = 1e300;      ///< inclusive upper bound
  std::string doc;         ///< one line of documentation
  bool fittable = true;    ///< may be fitted by calibration / diagnose
};

/// An ordered set of parameter declarations with current values. Values are always within bounds.
class ParamSet {
 public:
  ParamSet() = default;
  explicit ParamSet(std::vector<ParamSpec> specs, std::string owner = {});

  const std::vector<ParamSpec>& specs() const { return mSpecs; }
  const std::string& owner() const { return mOwner; }
  bool has(const std::string& name) const;
  const ParamSpec& spec(const std::string& name) const;
  double get(const std::string& name) const;
  double operator[](const std::string& name) const { return get(name); }
  /// Sets a value; throws Value error (naming owner.name, value and bounds) if unknown, NaN or out of bounds.
  void set(const std::string& name, double value, const std::string& file = {});
  /// Adds parameters from another set (names must not clash).
  void append(const ParamSet& other);
  /// name -> value, in declaration order.
  std::vector<std::pair<std::string, double>> items() const;
  /// Markdown table of the declarations (for docs and --help).
  std::string markdown() const;

 private:
  std::vector<ParamSpec> mSpecs;
  std::map<std::string, double> mValues;
  std::string mOwner;
};

}  // namespace grainlab
