#include "grainlab/core/params.h"

#include <cmath>
#include <fmt/format.h>

#include "grainlab/core/error.h"

namespace grainlab {

ParamSet::ParamSet(std::vector<ParamSpec> specs, std::string owner) : mOwner(std::move(owner)) {
  for (auto& s : specs) {
    if (has(s.name)) throw Error(ErrorKind::Internal, fmt::format("parameter '{}' declared twice in {}", s.name, mOwner));
    if (!(s.defaultValue >= s.min && s.defaultValue <= s.max))
      throw Error(ErrorKind::Internal, fmt::format("default of '{}' outside its bounds in {}", s.name, mOwner));
    mValues[s.name] = s.defaultValue;
    mSpecs.push_back(std::move(s));
  }
}

bool ParamSet::has(const std::string& name) const { return mValues.count(name) != 0; }

const ParamSpec& ParamSet::spec(const std::string& name) const {
  for (const auto& s : mSpecs)
    if (s.name == name) return s;
  std::string known;
  for (const auto& s : mSpecs) known += (known.empty() ? "" : ", ") + s.name;
  throwValue({}, mOwner.empty() ? name : mOwner + "." + name, {}, "unknown parameter", "one of: " + known);
}

double ParamSet::get(const std::string& name) const {
  auto it = mValues.find(name);
  if (it == mValues.end()) spec(name);  // throws with the list of known names
  return it->second;
}

void ParamSet::set(const std::string& name, double value, const std::string& file) {
  const ParamSpec& s = spec(name);
  std::string field = mOwner.empty() ? name : mOwner + "." + name;
  if (!std::isfinite(value)) throwValue(file, field, fmt::format("{}", value), "not a finite number", "a finite number");
  if (value < s.min || value > s.max)
    throwValue(file, field, fmt::format("{}", value), "out of bounds",
               fmt::format("{} in [{}, {}]{}", s.name, s.min, s.max, s.unit.empty() ? "" : " " + s.unit));
  mValues[name] = value;
}

void ParamSet::append(const ParamSet& other) {
  for (const auto& s : other.mSpecs) {
    if (has(s.name)) throw Error(ErrorKind::Internal, fmt::format("parameter '{}' appended twice", s.name));
    mSpecs.push_back(s);
    mValues[s.name] = other.get(s.name);
  }
}

std::vector<std::pair<std::string, double>> ParamSet::items() const {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& s : mSpecs) out.emplace_back(s.name, mValues.at(s.name));
  return out;
}

std::string ParamSet::markdown() const {
  std::string out = "| name | unit | default | bounds | meaning |\n|---|---|---|---|---|\n";
  for (const auto& s : mSpecs)
    out += fmt::format("| {} | {} | {} | [{}, {}] | {} |\n", s.name, s.unit.empty() ? "-" : s.unit, s.defaultValue,
                       s.min, s.max, s.doc);
  return out;
}

}  // namespace grainlab
