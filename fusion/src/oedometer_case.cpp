// DEM-made truth for the contact-force inversion: a random polydisperse packing loaded oedometrically.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "grainlab/core/error.h"
#include "grainlab/dem/registry.h"
#include "grainlab/dem/simulation.h"
#include "grainlab/dem/specimen.h"
#include "grainlab/fusion/synthetic_case.h"
#include "dem_force_case.h"
#include "grainlab/packing/random_packing.h"
#include "grainlab/packing/shape.h"

namespace grainlab::fusion {
namespace {

// Runs until the imbalance is below tol; returns the steps made (Numerical error past maxSteps).
long relax(dem::Simulation& sim, std::size_t np, double tol, long maxSteps, double strain) {
  long steps = 0;
  const long chunk = 500;
  double ratio = 1e300;
  while (steps < maxSteps) {
    sim.run(chunk);
    steps += chunk;
    ratio = detail::contactImbalance(sim.contacts(), np);
    if (ratio < tol) return steps;
  }
  throw Error(Error::Info{ErrorKind::Numerical, "oedometer case", "imbalance", std::to_string(ratio),
                          "the packing did not relax at axial strain " + std::to_string(strain) + " within " +
                              std::to_string(maxSteps) + " steps",
                          "imbalance < " + std::to_string(tol) + " (raise maxRelaxSteps)"});
}

SyntheticForceCase snapshot(const dem::Simulation& sim) {
  SyntheticForceCase out = detail::forceCaseFromSimulation(sim);
  out.steps = sim.stepCount();
  return out;
}

}  // namespace

OedometerCase makeOedometerCase(const OedometerCaseOptions& o) {
  if (o.grains < 2 || o.grains > 5000)
    throwValue("oedometer case", "grains", std::to_string(o.grains), "grain count out of range", "2..5000");
  requireInRange(o.rmin, 1e-9, 1.0, "rmin");
  requireInRange(o.rmax, o.rmin, 1.0, "rmax");
  requireInRange(o.porosity, 0.2, 0.9, "porosity");
  requireInRange(o.preStrain, 0.0, 0.02, "preStrain");
  requireInRange(o.confiningStress, 1.0, 1e9, "confiningStress");
  if (o.axialStrains.empty()) throwValue("oedometer case", "axialStrains", "[]", "no axial strain given", ">= 1 strain");
  for (std::size_t k = 0; k < o.axialStrains.size(); ++k) {
    requireInRange(o.axialStrains[k], 0.0, 0.05, "axialStrains");
    if (k > 0 && !(o.axialStrains[k] >= o.axialStrains[k - 1]))
      throwValue("oedometer case", "axialStrains", std::to_string(o.axialStrains[k]), "axial strains must ascend",
                 ">= " + std::to_string(o.axialStrains[k - 1]));
  }
  // 1. Random packing in the box, made overlap-free.
  const double r3 = (std::pow(o.rmax, 4) - std::pow(o.rmin, 4)) / (4 * std::max(o.rmax - o.rmin, 1e-300 * o.rmax));
  const double meanR3 = o.rmax > o.rmin ? r3 : o.rmin * o.rmin * o.rmin;
  const double L = std::cbrt(o.grains * 4.0 / 3.0 * std::numbers::pi * meanR3 / (1.0 - o.porosity));
  packing::RandomPackingOptions po;
  po.rmin = o.rmin;
  po.rmax = o.rmax;
  po.count = static_cast<std::size_t>(o.grains);
  po.porosity = o.porosity;
  po.seed = o.seed;
  const Vec3 half = Vec3::Constant(0.5 * L);
  packing::Agglomerate agg = packing::packRandom(packing::boxShape(half, half), po);
  dem::removeInitialOverlaps(agg);
  // 2. Isotropic confinement: radii grow by (1 + preStrain).
  dem::Scene scene;
  for (std::size_t i = 0; i < agg.size(); ++i) {
    dem::SphereSpec s;
    s.position = agg.centers[i];
    s.radius = agg.radii[i] * (1.0 + o.preStrain);
    s.density = o.density;
    scene.addSphere(s);
  }
  scene.addWall(dem::Wall::plane("x_min", Vec3(0, 0, 0), Vec3::UnitX(), dem::WallRole::Side));
  scene.addWall(dem::Wall::plane("x_max", Vec3(L, 0, 0), -Vec3::UnitX(), dem::WallRole::Side));
  scene.addWall(dem::Wall::plane("y_min", Vec3(0, 0, 0), Vec3::UnitY(), dem::WallRole::Side));
  scene.addWall(dem::Wall::plane("y_max", Vec3(0, L, 0), -Vec3::UnitY(), dem::WallRole::Side));
  scene.addWall(dem::Wall::plane("bottom_platen", Vec3(0, 0, 0), Vec3::UnitZ(), dem::WallRole::Platen));
  scene.addWall(dem::Wall::plane("top_platen", Vec3(0, 0, L), -Vec3::UnitZ(), dem::WallRole::Platen));
  ParamSet p = dem::Registry::instance().defaults(dem::PluginKind::ContactLaw, "hertz");
  p.set("shear_modulus", o.shearModulus);
  p.set("poisson", o.poisson);
  p.set("friction", o.friction);
  dem::SimulationOptions so;
  so.localDamping = o.localDamping;
  so.threads = 1;
  const std::size_t np = scene.particles.size();
  dem::Simulation sim(std::move(scene), dem::Registry::instance().makeContactLaw("hertz", p), so);
  sim.initialize();
  // 2b. Isotropic consolidation: x_max, y_max and the top platen servo-controlled to the confining
  // stress (the others fixed) until the stresses are within 1 % and the packing is nearly static.
  for (int w : {1, 3, 5}) {
    dem::Wall& wall = sim.scene().walls[w];
    wall.servo.enabled = true;
    wall.servo.targetStress = o.confiningStress;
    wall.servo.area = L * L;
    wall.servo.maxVelocity = 0.05;
  }
  {
    long steps = 0;
    bool ok = false;
    while (steps < o.maxRelaxSteps) {
      sim.run(500);
      steps += 500;
      // servo areas follow the walls
      const double lx = sim.scene().walls[1].point.x(), ly = sim.scene().walls[3].point.y(), lz = sim.scene().walls[5].point.z();
      sim.scene().walls[1].servo.area = ly * lz;
      sim.scene().walls[3].servo.area = lx * lz;
      sim.scene().walls[5].servo.area = lx * ly;
      double worst = 0;
      for (int w : {1, 3, 5})
        worst = std::max(worst, std::abs(sim.wallForces()[w].normalForce / sim.scene().walls[w].servo.area - o.confiningStress));
      if (worst < 0.01 * o.confiningStress && detail::contactImbalance(sim.contacts(), np) < 1e-3) { ok = true; break; }
    }
    if (!ok)
      throw Error(Error::Info{ErrorKind::Numerical, "oedometer case", "confiningStress", std::to_string(o.confiningStress),
                              "the isotropic consolidation did not converge within " + std::to_string(o.maxRelaxSteps) + " steps",
                              "a reachable confining stress (or raise maxRelaxSteps)"});
    for (int w : {1, 3, 5}) {
      sim.scene().walls[w].servo.enabled = false;
      sim.scene().walls[w].velocity = Vec3::Zero();
    }
  }
  relax(sim, np, o.imbalanceTolerance, o.maxRelaxSteps, 0.0);
  // 3. Axial loading by the top platen, relaxed at every strain.
  OedometerCase out;
  out.boxMin = Vec3::Zero();
  out.boxMax = Vec3(sim.scene().walls[1].point.x(), sim.scene().walls[3].point.y(), sim.scene().walls[5].point.z());
  const double H0 = out.boxMax.z(), area = out.boxMax.x() * out.boxMax.y();
  double strain = 0;
  for (double target : o.axialStrains) {
    if (target > strain) {
      const double dz = (target - strain) * H0;
      const long n = std::max(1L, o.loadingSteps);
      dem::Wall& top = sim.scene().walls[5];
      top.velocity = Vec3(0, 0, -dz / (n * sim.timestep()));
      sim.run(n);
      top.velocity = Vec3::Zero();
      // the wall moved by velocity * dt per step; put it exactly at the target
      top.point.z() = H0 * (1.0 - target);
      strain = target;
    }
    relax(sim, np, o.imbalanceTolerance, o.maxRelaxSteps, target);
    OedometerState st;
    st.axialStrain = target;
    st.truth = snapshot(sim);
    st.axialStress = st.truth.loads[5].force.z() / area;
    out.states.push_back(std::move(st));
  }
  std::vector<int> deg(np, 0);
  for (const ForceContact& c : out.states.back().truth.contacts) {
    ++deg[c.a];
    if (c.b >= 0) ++deg[c.b];
  }
  out.rattlers = static_cast<int>(std::count(deg.begin(), deg.end(), 0));
  return out;
}

}  // namespace grainlab::fusion
