#include "grainlab/diagnose/forward_model.h"

#include <cmath>
#include <fmt/format.h>

#include "grainlab/core/error.h"
#include "grainlab/diagnose/column_model.h"
#include "grainlab/diagnose/effects.h"

#ifdef GRAINLAB_DIAGNOSE_WITH_DEM
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/registry.h"
#include "grainlab/dem/scenario.h"
#endif

namespace grainlab::diagnose {

#ifdef GRAINLAB_DIAGNOSE_WITH_DEM
namespace {

/// diagnose parameter name -> grainlab-model/1 dotted key
std::string modelKey(const std::string& p) {
  if (p == "local_damping") return "damping.local";
  for (const auto& e : effectCandidates()) {
    if (e.name == "hertz_contact") continue;
    for (const auto& ep : e.parameters)
      if (ep.name == p) return "effects." + e.name + "." + p;
  }
  return "contact." + p;
}

/// grainlab's DEM (dem::runExperiment) as a diagnose Simulator.
class DemSimulator final : public Simulator {
 public:
  DemSimulator(const Recording& rec, const UserModel& user, DemForwardOptions o) : mOpt(o) {
    if (rec.dir.empty()) throwValue("recording", "dir", "", "the DEM forward model reads the bundle from its folder");
    mExp = dem::readExperiment(rec.dir);
    mUsesModulus = user.state.params.count("contact_modulus") > 0;
    if (!user.text.empty()) mBase = dem::parseModel(user.text, user.source);
  }
  std::string name() const override { return "grainlab DEM (runExperiment)"; }
  std::set<std::string> predicts() const override {
    // the "_loop" observables: unload–reload rows of a non-monotonic strain path, which runExperiment
    // replays in row order (the column model follows the virgin curve only and does not predict them)
    return {"axial_stress", "bottom_stress", "force_ratio", "lateral_stress", "deviator_stress", "volumetric_strain",
            "fractured_fraction", "uz_by_height", "uz_by_radius", "rotation_mean", "rotation_by_height", "fractured_by_height",
            "axial_stress_loop", "bottom_stress_loop", "lateral_stress_loop", "deviator_stress_loop", "volumetric_strain_loop",
            "fractured_fraction_loop", "loop_modulus"};
  }
  std::set<std::string> supportsEffects() const override {
    std::set<std::string> s = {"hertz_contact"};
    for (const auto* e : dem::Registry::instance().entries(dem::PluginKind::Effect)) s.insert(e->name);
    return s;
  }
  bool expensive() const override { return true; }
  std::map<std::string, ParamRange> baselineParameters() const override {
    std::map<std::string, ParamRange> p;
    if (mUsesModulus) p["contact_modulus"] = {1e6, 1e11, 1e8, true, "Pa", "contact modulus E, kn = 2E RaRb/(Ra+Rb)"};
    else p["normal_stiffness"] = {1e2, 1e8, 1e5, true, "N/m", "linear contact normal stiffness kn"};
    p["friction"] = {0.05, 1.2, 0.5, false, "", "grain-grain Coulomb friction"};
    return p;
  }
  Recording run(const ModelState& st) const override {
    dem::Model m = mBase;  // the user's file: specimen, bond, membrane and time keys as given
    for (const auto& e : dem::modelEffectNames()) m.enableEffect(e, st.effects.count(e) > 0);
    m.setContactLaw(st.effects.count("hertz_contact") ? "hertz" : "linear");
    for (const auto& [n, v] : st.params) {
      std::string key = modelKey(n);
      if (m.has(key)) m.set(key, v);
    }
    if (!st.effects.count("viscous_damping") && !st.params.count("strain_rate") && !mBase.given("time.strain_rate") &&
        mOpt.rateFactor > 0)
      m.set("time.strain_rate", mOpt.rateFactor * mExp.axialStrainRate);
    dem::RunOptions ro;
    ro.threads = 1;
    ro.stress = false;
    dem::SimulationResult r = dem::runExperiment(mExp, m, ro);
    Recording out;
    out.dir = "";
    out.description = name();
    out.load = r.curves;
    const auto& s = mExp.specimen;
    out.setup.test = dem::testKindName(mExp.test);
    out.setup.shape = s.shape == dem::SpecimenShape::Cylinder ? "cylinder" : "box";
    out.setup.radius = s.radius, out.setup.height = s.height, out.setup.bottomZ = s.bottomZ;
    for (int a = 0; a < 3; ++a) out.setup.boxMin[a] = s.boxMin[a], out.setup.boxMax[a] = s.boxMax[a];
    out.setup.density = mExp.density;
    for (const auto& sc : r.scans) {
      Scan o = fromDemScan(sc);
      o.file.clear();  // simulated scans have no file in the bundle
      out.scans.push_back(std::move(o));
    }
    return out;
  }

 private:
  dem::Experiment mExp;
  dem::Model mBase;
  bool mUsesModulus = false;
  DemForwardOptions mOpt;
};

}  // namespace
#endif

bool demForwardModelAvailable() {
#ifdef GRAINLAB_DIAGNOSE_WITH_DEM
  return true;
#else
  return false;
#endif
}

ForwardModels makeForwardModels(const std::string& kind, const Recording& rec, const UserModel& model, const DemForwardOptions& dem) {
  const bool columnOk = rec.setup.test == "oedometer" && rec.setup.shape == "cylinder";
  std::string k = kind;
  if (k == "auto") k = demForwardModelAvailable() ? "dem" : "column";
  ForwardModels f;
  if (k == "column") {
    if (!columnOk)
      throwValue("--forward", "forward", kind, "the column model reproduces cylindrical oedometer tests only (this is a " + rec.setup.test + ")",
                 demForwardModelAvailable() ? "dem" : "a build with grainlab's DEM");
    f.screening = std::make_unique<ColumnModel>(rec);
    return f;
  }
  if (k == "dem") {
#ifdef GRAINLAB_DIAGNOSE_WITH_DEM
    if (columnOk) {
      f.screening = std::make_unique<ColumnModel>(rec);
      f.refine = std::make_unique<DemSimulator>(rec, model, dem);
    } else {
      f.screening = std::make_unique<DemSimulator>(rec, model, dem);
    }
    return f;
#else
    (void)model;
    (void)dem;
    throwValue("--forward", "forward", "dem", "this build of grainlab has no DEM scenario runner (dem::runExperiment)", "column");
#endif
  }
  throwValue("--forward", "forward", kind, "unknown forward model", "auto | column | dem");
}

}  // namespace grainlab::diagnose
