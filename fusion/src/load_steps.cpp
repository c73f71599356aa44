#include "grainlab/fusion/load_steps.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <random>
#include <map>
#include <string>
#include <tuple>

#include "grainlab/core/error.h"

namespace grainlab::fusion {
namespace {

using Key = std::tuple<int, int, int>;  // (lower grain, higher grain, -1) or (grain, -1, boundary)

Key contactKey(const ForceContact& c) {
  if (c.b >= 0) return {std::min(c.a, c.b), std::max(c.a, c.b), -1};
  return {c.a, -1, c.boundary};
}

}  // namespace

std::vector<Vec3> transferForces(const std::vector<ForceContact>& from, const std::vector<Vec3>& forces,
                                 const std::vector<ForceContact>& to) {
  if (from.size() != forces.size())
    throwValue("load steps", "forces", std::to_string(forces.size()), "one force per contact of the source step",
               std::to_string(from.size()));
  std::map<Key, std::size_t> index;
  for (std::size_t c = 0; c < from.size(); ++c) index.emplace(contactKey(from[c]), c);
  std::vector<Vec3> out(to.size(), Vec3::Zero());
  for (std::size_t c = 0; c < to.size(); ++c) {
    const auto it = index.find(contactKey(to[c]));
    if (it == index.end()) continue;
    const ForceContact& src = from[it->second];
    // Force on grain `a` of each contact: same a -> same vector; swapped pair -> the reaction.
    out[c] = (src.a == to[c].a) ? forces[it->second] : Vec3(-forces[it->second]);
  }
  return out;
}

double sharedContactFraction(const std::vector<ForceContact>& from, const std::vector<ForceContact>& to) {
  std::map<Key, int> a, b;
  for (const ForceContact& c : from) a.emplace(contactKey(c), 1);
  for (const ForceContact& c : to) b.emplace(contactKey(c), 1);
  if (a.empty() && b.empty()) return 1.0;
  if (a.empty() || b.empty()) return 0.0;
  std::size_t n = 0;
  for (const auto& kv : b) n += a.count(kv.first);
  return static_cast<double>(n) / static_cast<double>(std::min(a.size(), b.size()));
}

LoadStepSolution solveLoadSteps(const std::vector<LoadStep>& steps, const LoadStepOptions& options) {
  if (steps.empty()) throwValue("load steps", "steps", "0", "no load step given", ">= 1 step");
  if (options.neighbours < 1)
    throwValue("load steps", "neighbours", std::to_string(options.neighbours), "no neighbouring step to use", ">= 1");
  if (!(options.evidencePenalty >= 0) || !std::isfinite(options.evidencePenalty))
    throwValue("load steps", "evidencePenalty", std::to_string(options.evidencePenalty), "must be finite and >= 0", ">= 0");
  if (!(options.minSharedContacts >= 0 && options.minSharedContacts <= 1))
    throwValue("load steps", "minSharedContacts", std::to_string(options.minSharedContacts), "must be a fraction", "[0, 1]");
  const int S = static_cast<int>(steps.size());
  LoadStepSolution out;
  ForceOptions single = options.forces;
  single.priorTemplates.clear();
  single.priorTemplateSigma.clear();
  single.priorTemplateCoefficients.clear();
  for (const LoadStep& s : steps) out.independent.push_back(solveContactForces(s.grains, s.contacts, s.loads, single));
  auto wanted = [&](int s) {
    return options.jointSteps.empty() ||
           std::find(options.jointSteps.begin(), options.jointSteps.end(), s) != options.jointSteps.end();
  };
  // Prior σ (N) of a solution in its weakly determined directions: τ alone, plus κ_k² σ_k² of its templates.
  auto ownSigma = [](const ForceSolution& f, const std::vector<double>& templSigma) {
    double v = std::pow(f.priorRelativeSigma * f.forceScale, 2);
    for (std::size_t k = 0; k < f.templateCoefficients.size() && k < templSigma.size(); ++k)
      v += std::pow(f.templateCoefficients[k] * templSigma[k], 2);
    return std::sqrt(v);
  };
  auto solveWith = [&](int s, const std::vector<std::pair<int, const ForceSolution*>>& templ,
                       const std::vector<double>& sig) {
    ForceOptions fo = single;
    auto loadSum = [&](int k) {
      double a = 0;
      for (const BoundaryLoad& l : steps[k].loads) a += l.force.norm();
      return a;
    };
    bool fixedOk = options.kappaFromLoads && loadSum(s) > 0;
    for (std::size_t q = 0; q < templ.size(); ++q) {
      fo.priorTemplates.push_back(transferForces(steps[templ[q].first].contacts, templ[q].second->force, steps[s].contacts));
      fo.priorTemplateSigma.push_back(sig[q]);
      const double lk = loadSum(templ[q].first);
      fixedOk = fixedOk && lk > 0;
      fo.priorTemplateCoefficients.push_back(lk > 0 ? loadSum(s) / lk : 0.0);
    }
    if (!fixedOk) fo.priorTemplateCoefficients.clear();
    return solveContactForces(steps[s].grains, steps[s].contacts, steps[s].loads, fo);
  };
  // Chain: forward / backward filtered estimates, computed on demand (memoised) with their prior σ.
  std::vector<std::unique_ptr<ForceSolution>> fwd(S), bwd(S);
  std::vector<double> fwdSig(S, 0), bwdSig(S, 0);
  std::function<const ForceSolution&(int)> forward = [&](int s) -> const ForceSolution& {
    if (!fwd[s]) {
      if (s == 0) {
        fwd[s] = std::make_unique<ForceSolution>(out.independent[0]);
        fwdSig[s] = ownSigma(*fwd[s], {});
      } else {
        const ForceSolution& prev = forward(s - 1);
        fwd[s] = std::make_unique<ForceSolution>(solveWith(s, {{s - 1, &prev}}, {fwdSig[s - 1]}));
        fwdSig[s] = options.chainFilteredSigma ? ownSigma(*fwd[s], {fwdSig[s - 1]})
                                               : ownSigma(out.independent[s], {});
      }
    }
    return *fwd[s];
  };
  std::function<const ForceSolution&(int)> backward = [&](int s) -> const ForceSolution& {
    if (!bwd[s]) {
      if (s == S - 1) {
        bwd[s] = std::make_unique<ForceSolution>(out.independent[s]);
        bwdSig[s] = ownSigma(*bwd[s], {});
      } else {
        const ForceSolution& next = backward(s + 1);
        bwd[s] = std::make_unique<ForceSolution>(solveWith(s, {{s + 1, &next}}, {bwdSig[s + 1]}));
        bwdSig[s] = options.chainFilteredSigma ? ownSigma(*bwd[s], {bwdSig[s + 1]})
                                               : ownSigma(out.independent[s], {});
      }
    }
    return *bwd[s];
  };
  for (int s = 0; s < S; ++s) {
    if (S == 1 || !wanted(s)) {
      out.joint.push_back(out.independent[s]);
      continue;
    }
    if (options.chain) {
      if (s == 0) out.joint.push_back(backward(0));
      else if (s == S - 1) out.joint.push_back(forward(S - 1));
      else {
        const ForceSolution& l = forward(s - 1);
        const ForceSolution& r = backward(s + 1);
        out.joint.push_back(solveWith(s, {{s - 1, &l}, {s + 1, &r}}, {fwdSig[s - 1], bwdSig[s + 1]}));
      }
    } else {
      std::vector<std::pair<int, const ForceSolution*>> templ;
      std::vector<double> sig;
      for (int k = std::max(0, s - options.neighbours); k <= std::min(S - 1, s + options.neighbours); ++k) {
        if (k == s) continue;
        templ.push_back({k, &out.independent[k]});
        sig.push_back(out.independent[k].priorRelativeSigma * out.independent[k].forceScale);
      }
      out.joint.push_back(solveWith(s, templ, sig));
    }
  }
  out.evidenceGain.assign(S, std::numeric_limits<double>::quiet_NaN());
  out.jointAccepted.assign(S, 0);
  out.sharedContacts.assign(S, 1.0);
  for (int s = 0; s < S; ++s) {
    const std::size_t K = out.joint[s].templateCoefficients.size();
    if (K == 0) continue;
    // Template steps: the direct neighbours (chain) or the neighbourhood (single pass).
    const int reach = options.chain ? 1 : options.neighbours;
    for (int k = std::max(0, s - reach); k <= std::min(S - 1, s + reach); ++k)
      if (k != s) out.sharedContacts[s] = std::min(out.sharedContacts[s], sharedContactFraction(steps[k].contacts, steps[s].contacts));
    out.jointAccepted[s] = 1;
    out.evidenceGain[s] = out.joint[s].logEvidence - out.independent[s].logEvidence;
    if (!options.guard) continue;
    const bool persistent = out.sharedContacts[s] >= options.minSharedContacts;
    const bool evidence = !std::isfinite(out.evidenceGain[s]) ||
                          out.evidenceGain[s] > options.evidencePenalty * static_cast<double>(K);
    if (!persistent || !evidence) {
      out.joint[s] = out.independent[s];
      out.jointAccepted[s] = 0;
    }
  }
  return out;
}

std::vector<std::size_t> topContacts(const std::vector<double>& score, double fraction) {
  if (!(fraction > 0 && fraction <= 1))
    throwValue("strong chains", "fraction", std::to_string(fraction), "must be in (0, 1]", "(0, 1]");
  const std::size_t n = score.size();
  if (n == 0) return {};
  const std::size_t k = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(fraction * n)));
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::partial_sort(idx.begin(), idx.begin() + k, idx.end(), [&](std::size_t a, std::size_t b) {
    return score[a] > score[b] || (score[a] == score[b] && a < b);
  });
  idx.resize(k);
  std::sort(idx.begin(), idx.end());
  return idx;
}

std::vector<double> strongForceProbability(const ForceSolution& solution, double fraction, int samples,
                                           std::uint64_t seed) {
  if (!(fraction > 0 && fraction <= 1))
    throwValue("strong chains", "fraction", std::to_string(fraction), "must be in (0, 1]", "(0, 1]");
  if (samples < 1) throwValue("strong chains", "samples", std::to_string(samples), "need at least one draw", ">= 1");
  const std::size_t n = solution.force.size();
  if (solution.forceSigma.size() != n)
    throwValue("strong chains", "forceSigma", std::to_string(solution.forceSigma.size()), "one σ per contact",
               std::to_string(n));
  std::vector<double> p(n, 0.0);
  if (n == 0) return p;
  const std::size_t k = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(fraction * n)));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<double> mag(n), sorted(n);
  for (int r = 0; r < samples; ++r) {
    for (std::size_t c = 0; c < n; ++c) {
      const Vec3 d(nd(rng), nd(rng), nd(rng));
      mag[c] = (solution.force[c] + solution.forceSigma[c].cwiseProduct(d)).norm();
    }
    sorted = mag;
    std::nth_element(sorted.begin(), sorted.begin() + (k - 1), sorted.end(), std::greater<double>());
    const double thr = sorted[k - 1];
    for (std::size_t c = 0; c < n; ++c)
      if (mag[c] >= thr) p[c] += 1.0;
  }
  for (double& v : p) v /= samples;
  return p;
}

}  // namespace grainlab::fusion
