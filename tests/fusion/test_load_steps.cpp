// Several load steps jointly (load_steps.h): the contact transfer between steps, the prior-mean
// template fit (κ, τ by type-II maximum likelihood) and the joint estimate on DEM oedometer truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "grainlab/core/error.h"
#include "grainlab/fusion/contact_forces.h"
#include "grainlab/fusion/load_steps.h"
#include "grainlab/fusion/synthetic_case.h"

using namespace grainlab;
using namespace grainlab::fusion;

namespace {

const OedometerCase& steps60() {
  static const OedometerCase c = [] {
    OedometerCaseOptions o;
    o.grains = 60;
    o.axialStrains = {1e-2, 2e-2};
    return makeOedometerCase(o);
  }();
  return c;
}

double medianRelError(const SyntheticForceCase& dc, const std::vector<Vec3>& f, double* worst = nullptr) {
  std::vector<double> rel;
  double w = 0;
  for (std::size_t c = 0; c < dc.contacts.size(); ++c) {
    const double t = dc.trueForce[c].norm();
    if (!(t > 0)) continue;
    rel.push_back(std::abs(f[c].norm() - t) / t);
    w = std::max(w, (f[c] - dc.trueForce[c]).norm() / t);
  }
  std::sort(rel.begin(), rel.end());
  if (worst) *worst = w;
  return rel[rel.size() / 2];
}

std::vector<LoadStep> noisySteps(double sigma, std::uint64_t seed) {
  std::vector<LoadStep> s;
  const OedometerCase& oc = steps60();
  for (std::size_t k = 0; k < oc.states.size(); ++k) {
    const SyntheticForceCase& dc = oc.states[k].truth;
    s.push_back({withStressNoise(dc.grains, sigma, seed + 97 * k), dc.contacts, dc.loads});
  }
  return s;
}

}  // namespace

TEST(LoadSteps, TransferKeysPairsAndBoundaries) {
  ForceContact ab{0, 1, -1, Vec3::Zero(), Vec3::UnitZ()};
  ForceContact ba{1, 0, -1, Vec3::Zero(), -Vec3::UnitZ()};
  ForceContact w0{2, -1, 4, Vec3::Zero(), Vec3::UnitZ()};
  ForceContact w1{2, -1, 5, Vec3::Zero(), -Vec3::UnitZ()};
  ForceContact cd{2, 3, -1, Vec3::Zero(), Vec3::UnitX()};
  const std::vector<ForceContact> from = {ab, w0};
  const std::vector<Vec3> f = {Vec3(1, 2, 3), Vec3(0, 0, 5)};
  const std::vector<Vec3> t = transferForces(from, f, {ba, ab, w1, w0, cd});
  ASSERT_EQ(t.size(), 5u);
  EXPECT_EQ(t[0], Vec3(-1, -2, -3));  // swapped pair: the reaction
  EXPECT_EQ(t[1], Vec3(1, 2, 3));
  EXPECT_EQ(t[2], Vec3::Zero());      // same grain, other boundary
  EXPECT_EQ(t[3], Vec3(0, 0, 5));
  EXPECT_EQ(t[4], Vec3::Zero());      // absent from the source step
  EXPECT_THROW(transferForces(from, {Vec3::Zero()}, from), Error);
  EXPECT_THROW(solveLoadSteps({}), Error);
  LoadStepOptions lo;
  lo.neighbours = 0;
  EXPECT_THROW(solveLoadSteps(noisySteps(0, 1), lo), Error);
  ForceOptions fo;
  fo.priorTemplates = {std::vector<Vec3>(3, Vec3::Zero())};  // wrong size
  const SyntheticForceCase& dc = steps60().states[0].truth;
  EXPECT_THROW(solveContactForces(dc.grains, dc.contacts, dc.loads, fo), Error);
}

TEST(LoadSteps, ZeroNoiseExact) {
  const LoadStepSolution s = solveLoadSteps(noisySteps(0, 1));
  ASSERT_EQ(s.joint.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    double worst = 0;
    const double med = medianRelError(steps60().states[k].truth, s.joint[k].force, &worst);
    EXPECT_LT(med, 1e-4) << "step " << k;
    EXPECT_LT(worst, 1e-2) << "step " << k;
    ASSERT_EQ(s.joint[k].templateCoefficients.size(), 1u);
  }
}

// The template coefficient is the ML scale of the template: a template equal to twice the true
// forces gets κ ≈ 1/2, and such a (good) template lowers the error well below the zero-mean prior's.
TEST(LoadSteps, TemplateCoefficientFitted) {
  const SyntheticForceCase& dc = steps60().states[0].truth;
  const std::vector<ForceGrain> g = withStressNoise(dc.grains, 10e6, 5);
  ForceOptions fo;
  const ForceSolution plain = solveContactForces(g, dc.contacts, dc.loads, fo);
  std::vector<Vec3> twice = dc.trueForce;
  for (Vec3& v : twice) v *= 2;
  fo.priorTemplates = {twice};
  const ForceSolution withT = solveContactForces(g, dc.contacts, dc.loads, fo);
  ASSERT_EQ(withT.templateCoefficients.size(), 1u);
  EXPECT_NEAR(withT.templateCoefficients[0], 0.5, 0.05);
  EXPECT_LT(withT.priorRelativeSigma, plain.priorRelativeSigma);  // the template explains the data
  EXPECT_LT(medianRelError(dc, withT.force), 0.5 * medianRelError(dc, plain.force));
  double imb = 0, mf = 0;
  for (const Vec3& v : withT.forceImbalance) imb = std::max(imb, v.norm());
  for (const Vec3& v : withT.force) mf += v.norm() / withT.force.size();
  EXPECT_LT(imb, 1e-5 * mf);
  // Sparse path: κ from the whitened data misfit, fixed τ.
  fo.solver = ForceSolver::Sparse;
  fo.maxIterations = 2000;  // κ is fitted before the ADMM; a short run keeps the test fast
  const ForceSolution sp = solveContactForces(g, dc.contacts, dc.loads, fo);
  ASSERT_EQ(sp.templateCoefficients.size(), 1u);
  EXPECT_NEAR(sp.templateCoefficients[0], 0.5, 0.05);
  fo.priorTemplates.clear();
  const ForceSolution sp0 = solveContactForces(g, dc.contacts, dc.loads, fo);
  EXPECT_LT(medianRelError(dc, sp.force), medianRelError(dc, sp0.force));
}

// At the realistic noise (10 MPa): the joint estimate stays exactly balanced and inside the
// cones, and the fitted template coefficient (the ratio of the weak step's forces to its neighbour's,
// found from the stresses alone) agrees with the measured platen-stress ratio of the two steps.
// (On this 60-grain specimen the network rearranges a lot between 1 % and 2 %: the next step's true
// forces share only 70 % of the top 10 %, and the joint estimate is not better here: median error
// 0.25 -> 0.30, overlap 0.90 -> 0.90; on the 250-grain specimens it is, see bench/RESULTS.md.)
TEST(LoadSteps, JointBalancedFeasibleAndScaledByTheLoadRatio) {
  const OedometerCase& oc = steps60();
  const SyntheticForceCase& weak = oc.states[0].truth;
  const double loadRatio = oc.states[0].axialStress / oc.states[1].axialStress;
  double es = 0, ej = 0, os = 0, oj = 0;
  for (int k = 0; k < 2; ++k) {
    const LoadStepSolution s = solveLoadSteps(noisySteps(10e6, 11 + 1000 * k));
    const ForceSolution& j = s.joint[0];
    ASSERT_EQ(j.templateCoefficients.size(), 1u);
    EXPECT_NEAR(j.templateCoefficients[0], loadRatio, 0.2 * loadRatio);
    ASSERT_EQ(s.joint[1].templateCoefficients.size(), 1u);
    EXPECT_NEAR(s.joint[1].templateCoefficients[0], 1 / loadRatio, 0.2 / loadRatio);
    EXPECT_LT(j.priorRelativeSigma, s.independent[0].priorRelativeSigma);
    double imb = 0, mf = 0;
    for (const Vec3& v : j.forceImbalance) imb = std::max(imb, v.norm());
    for (const Vec3& v : j.force) mf += v.norm() / j.force.size();
    EXPECT_LT(imb, 1e-5 * mf);
    for (std::size_t c = 0; c < weak.contacts.size(); ++c)
      EXPECT_LT((projectCone(j.force[c], weak.contacts[c].normal, 0.5) - j.force[c]).norm(), 1e-6 * mf);
    std::printf("  realisation %d: kappa weak<-strong %.3f, strong<-weak %.3f\n", k, j.templateCoefficients[0],
                s.joint[1].templateCoefficients[0]);
    es += medianRelError(weak, s.independent[0].force) / 2;
    ej += medianRelError(weak, j.force) / 2;
    os += strongChainOverlap(weak.trueForce, s.independent[0].force) / 2;
    oj += strongChainOverlap(weak.trueForce, j.force) / 2;
  }
  std::printf("weak 60-grain step at 10 MPa: single median err %.3f overlap %.3f, joint %.3f / %.3f (load ratio %.3f)\n",
              es, os, ej, oj, loadRatio);
}
