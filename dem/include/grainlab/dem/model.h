/// @file model.h
/// @brief grainlab-model/1 files (TOML, shared/EXPERIMENT_FORMAT.md): what a user believes about the
/// physics. Every key has a baseline default; a value is a number or a range [lo, hi] to fit.
///
/// Keys are addressed by their dotted path: "contact.friction", "damping.local",
/// "effects.wall_friction.mu_wall". Effects have an `enabled` flag. Unknown sections or keys are an
/// error naming them (a typo must not silently fall back to a default).
///
/// Sections beyond the format document (grainlab extensions, all optional):
/// - [contact] `wall_stiffness` (N/m; 0 = same as grain-grain kn), `wall_stiffness_ratio`.
/// - [time] `strain_rate` (1/s applied in the simulation; 0 = automatic: the fastest rate whose inertial
///   number stays below `max_inertial_number`), `max_inertial_number` (default 1e-3).
/// - [bond] parallel bonds inside agglomerates: normal_stiffness (N/m^3), shear_stiffness (N/m^3),
///   radius_multiplier, tensile_strength_mean/sd, shear_strength_mean/sd (Pa), seed.
/// - [specimen] `grains` = "spheres" | "agglomerates", `template` = "hcp" | "cubic" | "random",
///   `sub_radius` (m; Rmin of the random template), `rmax_over_rmin` (random template, default 1.2),
///   `target_void_ratio` (0 = keep the scan radii), `seed`.
/// - [membrane] the flexible membrane of a triaxial test (lateral_boundary = flexible_membrane):
///   sphere_radius, sphere_density, spheres_per_row, row_spacing, platen_gap_ratio, bond_kn, bond_ks,
///   bond_strength, grain_kn, grain_ks, grain_friction, direction, inner_surface (membrane.h,
///   docs/dem-scenarios.md).
#pragma once
#include <map>
#include <string>
#include <vector>

namespace grainlab::dem {

/// A number, or a range [lo, hi] to fit (value = the start point: midpoint unless set explicitly).
struct ModelValue {
  double value = 0;
  bool isRange = false;
  double lo = 0;
  double hi = 0;
};

/// Declaration of one model key: dotted name, unit, default, bounds, doc.
struct ModelKeySpec {
  std::string key;    ///< "contact.friction"
  std::string unit;
  double defaultValue = 0;
  double min = -1e300;
  double max = 1e300;
  std::string doc;
};

/// All numeric keys known in grainlab-model/1 (with extensions), in file order.
const std::vector<ModelKeySpec>& modelKeySpecs();
/// Names of the effect sections ("wall_friction", ...), each with an `enabled` flag.
const std::vector<std::string>& modelEffectNames();

class Model {
 public:
  /// The baseline: every key at its default, every effect disabled, law "linear".
  Model();

  /// Value of a key (the start point for a range). Throws Value error for an unknown key.
  double get(const std::string& key) const;
  const ModelValue& value(const std::string& key) const;
  /// Sets a number (clears a range). Throws Value error for an unknown key or one out of bounds.
  void set(const std::string& key, double v);
  /// Sets a range [lo, hi] (start = midpoint).
  void setRange(const std::string& key, double lo, double hi);
  /// True if the key was given in the file (or set) rather than defaulted.
  bool given(const std::string& key) const;
  bool has(const std::string& key) const;

  bool effectEnabled(const std::string& effect) const;
  void enableEffect(const std::string& effect, bool on = true);

  const std::string& contactLaw() const { return mLaw; }  ///< "linear" or "hertz"
  void setContactLaw(const std::string& law);
  const std::string& grains() const { return mGrains; }   ///< "spheres" or "agglomerates"
  void setGrains(const std::string& g);
  const std::string& agglomerateTemplate() const { return mTemplate; }  ///< "hcp", "cubic", "random"
  void setAgglomerateTemplate(const std::string& t);

  /// True if the linear contact uses a contact modulus (kn = 2E RaRb/(Ra+Rb)) instead of a constant kn.
  bool usesContactModulus() const { return given("contact.contact_modulus"); }

  /// Keys given as ranges (the free parameters of a fit).
  std::vector<std::string> rangeKeys() const;
  /// All keys in declaration order with their values.
  const std::map<std::string, ModelValue>& values() const { return mValues; }

 private:
  std::map<std::string, ModelValue> mValues;
  std::map<std::string, bool> mGiven;
  std::map<std::string, bool> mEnabled;
  std::string mLaw = "linear";
  std::string mGrains = "spheres";
  std::string mTemplate = "hcp";
};

/// Parses a model file; Io/Format/Value errors name the file, the key and the value.
Model readModel(const std::string& path);
Model parseModel(const std::string& text, const std::string& sourceName);
/// Writes a complete model file (all keys, given or defaulted; ranges as [lo, hi]) atomically.
void writeModel(const std::string& path, const Model& m);
std::string formatModel(const Model& m);

}  // namespace grainlab::dem
