// Grain tracking (dem/tracking.h), specimen building (dem/specimen.h) and single-particle crushing
// (dem/single_particle.h).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grainlab/core/error.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/registry.h"
#include "grainlab/dem/simulation.h"
#include "grainlab/dem/single_particle.h"
#include "grainlab/dem/specimen.h"
#include "grainlab/dem/tracking.h"
#include "grainlab/packing/hcp.h"
#include "grainlab/packing/shape.h"

using namespace grainlab;
using namespace grainlab::dem;

TEST(Tracking, BestFitRotationRecoversKnownRotation) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> p, q;
  Quat r(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  for (int i = 0; i < 20; ++i) {
    Vec3 v(u(rng), u(rng), u(rng));
    p.push_back(v);
    q.push_back(r * v);
  }
  Quat f = bestFitRotation(p, q);
  EXPECT_LT(f.angularDistance(r), 1e-9);
}

TEST(Tracking, VoidRatioScaling) {
  std::vector<double> radii = {1e-3, 2e-3, 1.5e-3};
  const double V = 1e-6;
  double s = 0;
  auto r2 = radiiForVoidRatio(radii, V, 0.8, &s);
  EXPECT_NEAR(voidRatio(r2, V), 0.8, 1e-12);
  EXPECT_NEAR(r2[1] / radii[1], s, 1e-15);
  EXPECT_THROW(radiiForVoidRatio(radii, V, -0.1), Error);
  EXPECT_THROW(radiiForVoidRatio(radii, 0.0, 0.5), Error);
}

namespace {
Scan twoGrains() {
  Scan s;
  s.file = "scan_000.csv";
  s.ids = {10, 20};
  s.positions = {Vec3(0, 0, 0.5e-3), Vec3(0, 0, 1.6e-3)};
  s.radii = {0.5e-3, 0.5e-3};
  return s;
}
}  // namespace

TEST(Tracking, AgglomerateSpecimenFractureAndFragments) {
  SpecimenGeometry g;
  g.radius = 2e-3;
  g.height = 3e-3;
  SpecimenOptions o;
  o.agglomerates = true;
  o.subRadius = 0.12e-3;
  o.bondTemplate.kn = 1e14;
  o.bondTemplate.ks = 4e13;
  Specimen sp = buildSpecimen(twoGrains(), g, o);
  ASSERT_EQ(sp.grainCount(), 2u);
  ASSERT_GT(sp.members[0].size(), 10u);
  ASSERT_GT(sp.initialBonds[0], 10u);
  // agglomerate mass equals the grain mass
  double m0 = 0;
  for (auto id : sp.members[0]) m0 += sp.scene.particles.mass[sp.scene.particles.findId(id)];
  EXPECT_NEAR(m0, 2650 * 4.0 / 3.0 * M_PI * std::pow(0.5e-3, 3), 1e-9 * m0);

  GrainTracker tr(sp);
  // break 6 % of grain 0's bonds and every bond of one sphere -> fractured, >= 2 fragments
  Scene scene = sp.scene;
  const Index victim = scene.particles.findId(sp.members[0][0]);
  std::size_t brokeCount = 0;
  for (std::size_t b = 0; b < scene.bonds.size(); ++b)
    if (scene.bonds.i[b] == victim || scene.bonds.j[b] == victim) { scene.bonds.broken[b] = 1; ++brokeCount; }
  for (std::size_t b = 0; b < scene.bonds.size() && brokeCount < 0.06 * sp.initialBonds[0] + 1; ++b)
    if (scene.bonds.agglomerate[b] == 0 && !scene.bonds.broken[b]) { scene.bonds.broken[b] = 1; ++brokeCount; }
  // rigidly rotate and translate grain 1
  const Quat rot(Eigen::AngleAxisd(0.3, Vec3::UnitX()));
  const Vec3 c1(0, 0, 1.6e-3), shift(1e-4, 0, 0);
  for (auto id : sp.members[1]) {
    Index k = scene.particles.findId(id);
    scene.particles.setPosition(k, c1 + shift + rot * (scene.particles.position(k) - c1));
  }
  Model m;
  Simulation sim(std::move(scene), Registry::instance().makeContactLaw("linear", Registry::instance().defaults(PluginKind::ContactLaw, "linear")));
  GrainState st = tr.state(sim, true);
  EXPECT_EQ(st.fractured[0], 1);
  EXPECT_EQ(st.fractured[1], 0);
  EXPECT_GE(st.fragments[0], 2);
  EXPECT_EQ(st.fragments[1], 1);
  EXPECT_NEAR(st.fracturedFraction, 0.5, 1e-12);
  EXPECT_GE(st.brokenFraction[0], 0.05);
  EXPECT_NEAR((st.displacement[1] - shift).norm(), 0.0, 1e-9);
  EXPECT_LT(st.rotation[1].angularDistance(rot), 1e-6);
  EXPECT_LT(st.rotation[0].angularDistance(Quat::Identity()), 1e-9);
}

TEST(Tracking, LoveWeberStressOfASphereBetweenPlatens) {
  // one sphere squeezed between two platens: σzz = 2 F R / V (compression positive), σxx = 0
  Scene scene;
  SphereSpec s;
  s.radius = 1e-3;
  s.position = Vec3(0, 0, 1e-3);
  s.id = 0;
  scene.addSphere(s);
  const double delta = 1e-6;
  scene.addWall(Wall::plane("bottom", Vec3(0, 0, delta), Vec3::UnitZ(), WallRole::Platen));
  scene.addWall(Wall::plane("top", Vec3(0, 0, 2e-3 - delta), -Vec3::UnitZ(), WallRole::Platen));
  Specimen sp;
  sp.scene = scene;
  sp.grainIds = {0};
  sp.grainRadius = {1e-3};
  sp.members = {{0}};
  sp.grainOfParticleId = {0};
  sp.initialBonds = {0};
  GrainTracker tr(sp);
  ParamSet p = Registry::instance().defaults(PluginKind::ContactLaw, "linear");
  p.set("normal_stiffness", 1e5);
  Simulation sim(std::move(scene), Registry::instance().makeContactLaw("linear", p));
  sim.initialize();
  GrainState st = tr.state(sim, true);
  const double F = 1e5 * delta, R = 1e-3 - delta, V = 4.0 / 3.0 * M_PI * 1e-9;
  EXPECT_NEAR(st.stress[0](2, 2), 2 * F * R / V, 1e-6 * 2 * F * R / V);
  EXPECT_NEAR(st.stress[0](0, 0), 0.0, 1e-9);
}

TEST(SingleParticle, CrushingBreaksBondsAndGivesStrength) {
  Model m;
  m.set("contact.contact_modulus", 70e9);
  m.set("contact.wall_stiffness", 2e7);
  m.set("bond.modulus", 70e9);
  m.set("bond.tensile_strength_mean", 475e6);
  m.set("bond.tensile_strength_sd", 0.0);
  m.set("bond.shear_strength_mean", 475e6);
  m.set("bond.shear_strength_sd", 0.0);
  m.set("time.density_scaling", 1e4);
  packing::HcpOptions h;
  h.radius = 0.1e-3;
  h.computeFidelity = false;
  packing::Agglomerate a = packing::packHcp(packing::sphereShape(0.35e-3), h);
  ASSERT_GT(a.size(), 10u);
  CrushOptions o;
  o.platenVelocity = 0.05;
  o.diameter = 0.7e-3;
  CrushResult r = crushAgglomerate(a, m, o);
  EXPECT_GT(r.failureForce, 0.0);
  EXPECT_GT(r.brokenBonds, 0u);
  EXPECT_DOUBLE_EQ(r.tensileStrength, r.failureForce / (0.7e-3 * 0.7e-3));
  EXPECT_GE(r.fragments, 2);
  EXPECT_GT(r.curve.rows(), 5u);
  // weaker bonds -> weaker particle
  Model w = m;
  w.set("bond.tensile_strength_mean", 200e6);
  w.set("bond.shear_strength_mean", 200e6);
  CrushResult rw = crushAgglomerate(a, w, o);
  EXPECT_LT(rw.failureForce, r.failureForce);
}

TEST(Tracking, SpecimenFromPrebuiltAgglomerates) {
  packing::HcpOptions h;
  h.radius = 0.12e-3;
  std::vector<packing::Agglomerate> aggs = {packing::packHcp(packing::sphereShape(0.5e-3, Vec3(0, 0, 0.5e-3)), h),
                                            packing::packHcp(packing::sphereShape(0.5e-3, Vec3(0, 0, 1.6e-3)), h)};
  SpecimenOptions o;
  o.bondModulus = 70e9;
  Specimen sp = specimenFromAgglomerates(aggs, {5, 9}, o);
  ASSERT_EQ(sp.grainCount(), 2u);
  EXPECT_EQ(sp.grainIds[1], 9);
  EXPECT_EQ(sp.initialBonds[0], aggs[0].bonds.size());
  EXPECT_EQ(sp.scene.particles.size(), aggs[0].size() + aggs[1].size());
  EXPECT_EQ(sp.grainOfParticleId.back(), 1);
  // per-bond stiffness from the modulus (seed Eq. 7.1)
  EXPECT_NEAR(sp.scene.bonds.kn[0], 70e9 / (2 * 0.12e-3), 1e-6 * 70e9 / (2 * 0.12e-3));
  // mass from the grain volume when the fidelity carries it
  EXPECT_NEAR(sp.grainRadius[0], 0.5e-3, 0.02e-3);
  EXPECT_THROW(specimenFromAgglomerates(aggs, {1}, o), Error);
  EXPECT_THROW(specimenFromAgglomerates({}, {}, o), Error);
}
