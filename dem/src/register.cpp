// The plug-in table: one row per contact law, bond law and effect (LAMMPS style, explicit, no static
// self-registration). Adding physics = one class in its own file + one row here.
#include "grainlab/dem/registry.h"

#include "grainlab/core/error.h"
#include "grainlab/dem/membrane.h"

namespace grainlab::dem {

namespace {
template <class T>
PluginEntry contactRow(const char* name, const char* doc) {
  PluginEntry e{name, PluginKind::ContactLaw, doc, &T::declare, {}, {}, {}};
  e.makeContactLaw = [](const ParamSet& p) -> std::unique_ptr<ContactLaw> { return std::make_unique<T>(p); };
  return e;
}
template <class T>
PluginEntry bondRow(const char* name, const char* doc) {
  PluginEntry e{name, PluginKind::BondLaw, doc, &T::declare, {}, {}, {}};
  e.makeBondLaw = [](const ParamSet& p) -> std::unique_ptr<BondLaw> { return std::make_unique<T>(p); };
  return e;
}
template <class T>
PluginEntry effectRow(const char* name, const char* doc) {
  PluginEntry e{name, PluginKind::Effect, doc, &T::declare, {}, {}, {}};
  e.makeEffect = [](const ParamSet& p) -> std::unique_ptr<Effect> { return std::make_unique<T>(p); };
  return e;
}
}  // namespace

std::vector<PluginEntry> builtinPlugins() {
  return {
      contactRow<LinearContact>("linear", "linear spring (kn, ks or contact modulus) with incremental Coulomb shear and optional dashpots"),
      contactRow<HertzMindlinContact>("hertz", "Hertz-Mindlin (no-slip) nonlinear contact with Coulomb shear"),
      bondRow<ParallelBondLaw>("parallel_bond", "Potyondy-Cundall parallel bond (and force-only contact bonds)"),
      effectRow<WallFrictionEffect>("wall_friction", "grain - side wall / mold Coulomb friction"),
      effectRow<PlatenFrictionEffect>("platen_friction", "grain - loading platen Coulomb friction"),
      effectRow<RollingResistanceEffect>("rolling_resistance", "elastic-plastic rolling moment |M| <= mu_roll Fn R_eff"),
      effectRow<ViscousDampingEffect>("viscous_damping", "contact dashpots, critical ratio beta (loading-rate dependence)"),
      effectRow<GravityEffect>("gravity", "gravity body force along -z"),
      effectRow<StrengthSizeEffect>("strength_size_effect", "Weibull size effect on agglomerate bond strength"),
      effectRow<MembranePressureEffect>("membrane_pressure", "confining pressure on a flexible membrane of bonded spheres (seed ch. 9)"),
  };
}

const char* pluginKindName(PluginKind k) {
  switch (k) {
    case PluginKind::ContactLaw: return "contact law";
    case PluginKind::BondLaw: return "bond law";
    case PluginKind::Effect: return "effect";
  }
  return "?";
}

const Registry& Registry::instance() {
  static const Registry reg(builtinPlugins());
  return reg;
}

std::vector<const PluginEntry*> Registry::entries(PluginKind kind) const {
  std::vector<const PluginEntry*> out;
  for (const auto& e : mEntries)
    if (e.kind == kind) out.push_back(&e);
  return out;
}

bool Registry::has(PluginKind kind, const std::string& name) const {
  for (const auto& e : mEntries)
    if (e.kind == kind && e.name == name) return true;
  return false;
}

const PluginEntry& Registry::find(PluginKind kind, const std::string& name) const {
  std::string known;
  for (const auto& e : mEntries) {
    if (e.kind != kind) continue;
    if (e.name == name) return e;
    known += (known.empty() ? "" : ", ") + e.name;
  }
  throwValue("", pluginKindName(kind), name, std::string("unknown ") + pluginKindName(kind), "one of: " + known);
}

std::unique_ptr<ContactLaw> Registry::makeContactLaw(const std::string& name, const ParamSet& p) const {
  return find(PluginKind::ContactLaw, name).makeContactLaw(p);
}
std::unique_ptr<BondLaw> Registry::makeBondLaw(const std::string& name, const ParamSet& p) const {
  return find(PluginKind::BondLaw, name).makeBondLaw(p);
}
std::unique_ptr<Effect> Registry::makeEffect(const std::string& name, const ParamSet& p, bool enabled) const {
  auto e = find(PluginKind::Effect, name).makeEffect(p);
  e->setEnabled(enabled);
  return e;
}

}  // namespace grainlab::dem
