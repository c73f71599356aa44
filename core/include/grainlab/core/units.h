/// @file units.h
/// @brief Units: SI inside; parsing of quantities with units on the command line and printing.
#pragma once
#include <string>
#include <string_view>

namespace grainlab::units {

inline constexpr double m = 1.0;
inline constexpr double mm = 1e-3;
inline constexpr double um = 1e-6;
inline constexpr double nm = 1e-9;
inline constexpr double angstrom = 1e-10;
inline constexpr double Pa = 1.0;
inline constexpr double kPa = 1e3;
inline constexpr double MPa = 1e6;
inline constexpr double GPa = 1e9;
inline constexpr double N = 1.0;
inline constexpr double s = 1.0;
inline constexpr double kg = 1.0;
inline constexpr double pi = 3.14159265358979323846;
inline constexpr double deg = pi / 180.0;

/// Parses "12.5um", "0.7 mm", "150MPa", "3e-4" (no unit -> defaultUnit). Known units:
/// m, mm, um, µm, nm, A (ångström), Pa, kPa, MPa, GPa, N, kN, s, ms, us, deg, rad.
/// Throws grainlab::Error (Value) naming `field` for malformed text or an unknown unit.
double parseQuantity(std::string_view text, double defaultUnit, const std::string& field);

/// Formats a length in the most readable of m/mm/µm.
std::string formatLength(double metres);

}  // namespace grainlab::units
