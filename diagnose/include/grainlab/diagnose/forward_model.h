/// @file forward_model.h
/// @brief Choosing the forward model for a diagnosis: the reduced-order column model or grainlab's
/// DEM (dem::runExperiment) behind the same Simulator interface.
#pragma once
#include <memory>
#include <string>

#include "grainlab/diagnose/model_file.h"
#include "grainlab/diagnose/simulator.h"

namespace grainlab::diagnose {

/// True when this build links grainlab's DEM scenario runner (dem::runExperiment).
bool demForwardModelAvailable();

/// The forward models of a diagnosis: `screening` explores (hundreds of runs), `refine` (optional)
/// re-fits the selected model with grainlab's DEM.
struct ForwardModels {
  std::unique_ptr<Simulator> screening;
  std::unique_ptr<Simulator> refine;
};

struct DemForwardOptions {
  /// The DEM runs at this multiple of the recorded strain rate when no rate effect is switched on
  /// (quasi-static runs with local damping do not depend on the rate while the inertial number
  /// stays small). 1 = the recorded rate. Measured on P1 (200 grains, the DEM-fitted kn = 3.9e5 N/m,
  /// μ_w = 0.19, 2026-12-12, docs/diagnose.md), against the recorded rate (max I = 1.5e-4, 51 s):
  /// 2.5× (max I = 2.7e-4, 22 s) raises the axial stress at 2 % strain by 5 % and changes the force
  /// ratio by 0.017 on average (packing noise: the recorded-rate run differs from the recording by
  /// 0.021); 5× (max I = 4.9e-4, 10 s) raises the stress at 2 % by 14 % (24 % mean over 1–3 %) —
  /// a rate effect the inertial-number limit (1e-3) does not flag — so 2.5× is the cheapest
  /// faithful factor.
  double rateFactor = 2.5;
};

/// kind "column": the column model alone (oedometer in a cylinder). kind "dem": column screening +
/// DEM refinement for a cylindrical oedometer, the DEM alone otherwise. kind "auto": "dem" when this
/// build has the DEM, else "column". Throws Value error naming --forward when the kind cannot run `rec`.
ForwardModels makeForwardModels(const std::string& kind, const Recording& rec, const UserModel& model,
                                const DemForwardOptions& dem = {});

}  // namespace grainlab::diagnose
