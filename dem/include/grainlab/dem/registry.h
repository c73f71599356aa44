/// @file registry.h
/// @brief The explicit plug-in table (rows in dem/src/register.cpp, LAMMPS style): contact laws,
/// bond laws and effects, each with its declared parameters and a factory.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grainlab/core/params.h"
#include "grainlab/dem/bond_law.h"
#include "grainlab/dem/contact_law.h"
#include "grainlab/dem/effect.h"

namespace grainlab::dem {

enum class PluginKind { ContactLaw, BondLaw, Effect };
const char* pluginKindName(PluginKind k);

struct PluginEntry {
  std::string name;   ///< e.g. "linear", "hertz", "parallel_bond", "rolling_resistance"
  PluginKind kind;
  std::string doc;    ///< one line
  std::function<ParamSet()> declare;  ///< the parameter declarations with defaults
  std::function<std::unique_ptr<ContactLaw>(const ParamSet&)> makeContactLaw;  ///< kind ContactLaw
  std::function<std::unique_ptr<BondLaw>(const ParamSet&)> makeBondLaw;        ///< kind BondLaw
  std::function<std::unique_ptr<Effect>(const ParamSet&)> makeEffect;          ///< kind Effect
};

/// Read-only view of the registry table (built on first use from register.cpp's table).
class Registry {
 public:
  static const Registry& instance();
  const std::vector<PluginEntry>& entries() const { return mEntries; }
  std::vector<const PluginEntry*> entries(PluginKind kind) const;
  /// Throws Value error listing the known names when `name` is not registered for `kind`.
  const PluginEntry& find(PluginKind kind, const std::string& name) const;
  bool has(PluginKind kind, const std::string& name) const;
  /// Default parameters of a plug-in (modify with ParamSet::set, then create).
  ParamSet defaults(PluginKind kind, const std::string& name) const { return find(kind, name).declare(); }
  std::unique_ptr<ContactLaw> makeContactLaw(const std::string& name, const ParamSet& p) const;
  std::unique_ptr<BondLaw> makeBondLaw(const std::string& name, const ParamSet& p) const;
  /// Creates an effect; `enabled` sets its switch.
  std::unique_ptr<Effect> makeEffect(const std::string& name, const ParamSet& p, bool enabled = true) const;

  explicit Registry(std::vector<PluginEntry> entries) : mEntries(std::move(entries)) {}

 private:
  std::vector<PluginEntry> mEntries;
};

/// The table itself (defined in register.cpp).
std::vector<PluginEntry> builtinPlugins();

}  // namespace grainlab::dem
