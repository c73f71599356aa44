/// @file load_steps.h
/// @brief Contact forces of several load steps of one specimen, solved jointly: each step's forces
/// are inferred with a prior whose mean is built from the other steps' independent estimates.
///
/// Physics: between nearby load steps of a quasi-static test the contact network persists and the
/// strong force chains keep their paths (DEM oedometer, 1 % → 2 % axial strain: the true |f| of the
/// shared contacts correlate at 0.93, while the loads triple), so the estimate of one step is
/// informative about its neighbours. Statistics: for step s the prior is
/// f_s ~ N(Σ_k κ_k m_k, τ² I) on the balanced subspace, m_k = the independent estimate of a
/// neighbouring step k (transferred contact by contact, zero for contacts that step lacks). κ_k (the
/// load ratio, not assumed) and τ (how far the network moves between steps) are fitted by type-II
/// maximum likelihood on step s's own data (ForceOptions::priorTemplates). Only the independent
/// estimates of the other steps enter, so no step's data are counted twice; no truth is used.
#pragma once
#include <vector>

#include "grainlab/fusion/contact_forces.h"

namespace grainlab::fusion {

/// One load step: grains indexed by the same identities in every step (e.g. fusion::trackGrains ids),
/// its contacts and boundary loads.
struct LoadStep {
  std::vector<ForceGrain> grains;
  std::vector<ForceContact> contacts;
  std::vector<BoundaryLoad> loads;
};

struct LoadStepOptions {
  ForceOptions forces;  ///< solver options for every step (priorTemplates is set per step here)
  int neighbours = 1;   ///< steps on each side whose independent estimates are templates (≥ 1)
  std::vector<int> jointSteps;  ///< steps that get the joint solve (empty: all); the others copy `independent`
};

struct LoadStepSolution {
  std::vector<ForceSolution> independent;  ///< per step, its own data only
  std::vector<ForceSolution> joint;        ///< per step, with the neighbours' estimates as prior-mean templates
};

/// The force of the same contact in another step: grain–grain contacts are keyed by their unordered
/// pair (the sign flips when a and b are swapped), boundary contacts by (grain, boundary); a contact
/// absent from `from` gets zero. Value error when sizes differ.
std::vector<Vec3> transferForces(const std::vector<ForceContact>& from, const std::vector<Vec3>& forces,
                                 const std::vector<ForceContact>& to);

/// Solves every step independently, then each step again with the independent estimates of up to
/// `neighbours` steps on each side as prior-mean templates. Value error for fewer than 1 step or
/// neighbours < 1; errors of solveContactForces propagate. A single step gets joint = independent.
LoadStepSolution solveLoadSteps(const std::vector<LoadStep>& steps, const LoadStepOptions& options = {});

}  // namespace grainlab::fusion
