#include "grainlab/core/units.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <map>

#include "grainlab/core/error.h"

namespace grainlab::units {

double parseQuantity(std::string_view text, double defaultUnit, const std::string& field) {
  std::string t(text);
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  std::size_t p = 0;
  while (p < t.size() && std::isspace(static_cast<unsigned char>(t[p]))) ++p;
  double v = 0;
  const char* first = t.data() + p;
  const char* last = t.data() + t.size();
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr == first) throwValue({}, field, t, "not a number", "a number with optional unit");
  std::string unit(ptr, last);
  while (!unit.empty() && std::isspace(static_cast<unsigned char>(unit.front()))) unit.erase(unit.begin());
  if (!std::isfinite(v)) throwValue({}, field, t, "not a finite number", "a finite number");
  if (unit.empty()) return v * defaultUnit;
  static const std::map<std::string, double> kUnits = {
      {"m", m},     {"mm", mm},   {"um", um},   {"\xC2\xB5m", um}, {"nm", nm},   {"A", angstrom},
      {"Pa", Pa},   {"kPa", kPa}, {"MPa", MPa}, {"GPa", GPa},      {"N", N},     {"kN", 1e3},
      {"s", s},     {"ms", 1e-3}, {"us", 1e-6}, {"deg", deg},      {"rad", 1.0}, {"1/s", 1.0}};
  auto it = kUnits.find(unit);
  if (it == kUnits.end())
    throwValue({}, field, t, fmt::format("unknown unit '{}'", unit), "one of m, mm, um, nm, A, Pa, kPa, MPa, GPa, N, kN, s, ms, us, deg, rad");
  return v * it->second;
}

std::string formatLength(double metres) {
  double a = std::fabs(metres);
  if (a >= 1e-1 || a == 0.0) return fmt::format("{:.4g} m", metres);
  if (a >= 1e-4) return fmt::format("{:.4g} mm", metres / mm);
  return fmt::format("{:.4g} um", metres / um);
}

}  // namespace grainlab::units
