#include "grainlab/fusion/load_steps.h"

#include <algorithm>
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

LoadStepSolution solveLoadSteps(const std::vector<LoadStep>& steps, const LoadStepOptions& options) {
  if (steps.empty()) throwValue("load steps", "steps", "0", "no load step given", ">= 1 step");
  if (options.neighbours < 1)
    throwValue("load steps", "neighbours", std::to_string(options.neighbours), "no neighbouring step to use", ">= 1");
  const int S = static_cast<int>(steps.size());
  LoadStepSolution out;
  ForceOptions single = options.forces;
  single.priorTemplates.clear();
  for (const LoadStep& s : steps) out.independent.push_back(solveContactForces(s.grains, s.contacts, s.loads, single));
  for (int s = 0; s < S; ++s) {
    ForceOptions fo = single;
    const bool wanted = options.jointSteps.empty() ||
                        std::find(options.jointSteps.begin(), options.jointSteps.end(), s) != options.jointSteps.end();
    for (int k = std::max(0, s - options.neighbours); k <= std::min(S - 1, s + options.neighbours) && wanted; ++k) {
      if (k == s) continue;
      fo.priorTemplates.push_back(transferForces(steps[k].contacts, out.independent[k].force, steps[s].contacts));
      fo.priorTemplateSigma.push_back(out.independent[k].priorRelativeSigma * out.independent[k].forceScale);
    }
    out.joint.push_back(fo.priorTemplates.empty() ? out.independent[s]
                                                  : solveContactForces(steps[s].grains, steps[s].contacts, steps[s].loads, fo));
  }
  return out;
}

}  // namespace grainlab::fusion
