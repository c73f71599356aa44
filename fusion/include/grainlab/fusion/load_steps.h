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
#include <cstdint>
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
  int neighbours = 1;   ///< steps on each side whose independent estimates are templates (≥ 1; not with chain)
  std::vector<int> jointSteps;  ///< steps that get the joint solve (empty: all); the others copy `independent`
  /// true: Gaussian-chain smoother over all steps (two passes, like Rauch–Tung–Striebel): step s gets
  /// as templates the *forward-filtered* estimate of s − 1 (data of steps 0..s−1, each step solved with
  /// the filtered estimate of the previous one as template) and the *backward-filtered* estimate of
  /// s + 1 (data of steps s+1..S−1), so every step's data reach every other step exactly once, through
  /// the random-walk prior f_{s} ~ N(κ f_{s±1}, τ²) between neighbouring steps. A filtered template's
  /// error σ in weakly determined directions is its own prior σ: √(τ² + Σ κ_k² σ_k²) (recursively).
  /// false: one pass with the neighbours' independent estimates (session 5).
  bool chain = false;
  /// Chain only: false = model a filtered template's error with its step's *independent* prior σ
  /// (conservative: the filtered estimate is at least that good) instead of √(τ² + Σ κ_k² σ_k²).
  bool chainFilteredSigma = true;
  /// true: the coarse-step guard: a step keeps its joint estimate only when (a) its
  /// sharedContactFraction with every template step is ≥ minSharedContacts (the measured contact
  /// network persists) and (b) the joint prior raises the marginal likelihood of the step's own
  /// data by more than evidencePenalty per fitted template coefficient (ln p(b | joint) − ln p(b | independent);
  /// dense path only, the sparse path checks (a) alone); otherwise the independent estimate is kept.
  /// (b) alone does not catch coarse steps: on the 60-grain 1 % / 2 % case the evidence gain is +35
  /// nats while the joint median force error is worse (0.25 -> 0.30), and the leave-one-grain-out
  /// stress prediction also prefers the joint prior there (6.8 vs 8.0); (a) separates the cases
  /// measured so far (coarse 60 grains 0.933; 250 grains 1 / 2 / 3 %, where joint helps, 0.963–0.973;
  /// 60 grains 1.0 / 1.2 %, joint helps, 0.981) — a calibration on three specimens, not a law.
  /// true: κ of each template fixed to the measured boundary-load ratio Σ_w|F_w|(step) / Σ_w|F_w|(template
  /// step) instead of fitted (falls back to fitting when either step has no loads).
  bool kappaFromLoads = false;
  bool guard = false;
  double minSharedContacts = 0.95;  ///< (a) of the guard
  /// (b) of the guard: log-evidence gain demanded per template coefficient κ_k (the joint prior nests
  /// the independent one at κ = 0; 1 = AIC).
  double evidencePenalty = 1.0;
};

struct LoadStepSolution {
  std::vector<ForceSolution> independent;  ///< per step, its own data only
  std::vector<ForceSolution> joint;        ///< per step, with the neighbours' estimates as prior-mean templates
  /// Per step: ln p(b | joint prior) − ln p(b | independent prior) (NaN when not available / no joint solve).
  std::vector<double> evidenceGain;
  /// Per step: 1 when `joint` holds the joint estimate, 0 when it is the independent one (single step,
  /// not in jointSteps, or rejected by the guard).
  std::vector<std::uint8_t> jointAccepted;
  /// Per step: the smallest sharedContactFraction of its contacts in a template step (1 without templates).
  std::vector<double> sharedContacts;
};

/// The force of the same contact in another step: grain–grain contacts are keyed by their unordered
/// pair (the sign flips when a and b are swapped), boundary contacts by (grain, boundary); a contact
/// absent from `from` gets zero. Value error when sizes differ.
std::vector<Vec3> transferForces(const std::vector<ForceContact>& from, const std::vector<Vec3>& forces,
                                 const std::vector<ForceContact>& to);

/// How much of the contact network persists between two measured steps: the number of contacts present
/// in both (same keys as transferForces) over the size of the smaller contact set (symmetric, so the
/// contacts a loading step gains do not count against it); 1 when both are empty, 0 when one is.
double sharedContactFraction(const std::vector<ForceContact>& from, const std::vector<ForceContact>& to);

/// Solves every step independently, then each step again with the independent estimates of up to
/// `neighbours` steps on each side as prior-mean templates. Value error for fewer than 1 step or
/// neighbours < 1; errors of solveContactForces propagate. A single step gets joint = independent.
LoadStepSolution solveLoadSteps(const std::vector<LoadStep>& steps, const LoadStepOptions& options = {});

/// Identifiability-aware ranking: for each contact the probability that its |f| is among the top
/// `fraction` of all contacts' magnitudes, under f_c ~ N(f̂_c, diag(forceSigma_c²)) independently per
/// contact (the linear posterior σ of `solution`), by `samples` Monte Carlo draws (seeded, deterministic).
/// Value error for fraction outside (0, 1] or samples < 1.
std::vector<double> strongForceProbability(const ForceSolution& solution, double fraction = 0.1, int samples = 400,
                                           std::uint64_t seed = 1);

/// The `fraction` of contacts with the largest score (ties by index), sorted ascending; at least one.
std::vector<std::size_t> topContacts(const std::vector<double>& score, double fraction = 0.1);

}  // namespace grainlab::fusion
