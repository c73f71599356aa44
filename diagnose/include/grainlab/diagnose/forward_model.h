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
  /// stays small; P1: I = 3.4e-4 at the recorded rate). 1 = the recorded rate.
  double rateFactor = 2.5;
};

/// kind "column": the column model alone (oedometer in a cylinder). kind "dem": column screening +
/// DEM refinement for a cylindrical oedometer, the DEM alone otherwise. kind "auto": "dem" when this
/// build has the DEM, else "column". Throws Value error naming --forward when the kind cannot run `rec`.
ForwardModels makeForwardModels(const std::string& kind, const Recording& rec, const UserModel& model,
                                const DemForwardOptions& dem = {});

}  // namespace grainlab::diagnose
