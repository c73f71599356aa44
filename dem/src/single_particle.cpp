#include "grainlab/dem/single_particle.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <random>

#include "grainlab/core/error.h"
#include "grainlab/dem/bond_law.h"
#include "grainlab/dem/scenario.h"
#include "grainlab/dem/simulation.h"
#include "grainlab/dem/tracking.h"
#include "grainlab/packing/hcp.h"
#include "grainlab/packing/shape.h"

namespace grainlab::dem {

CrushResult crushAgglomerate(const packing::Agglomerate& a, const Model& m, const CrushOptions& o) {
  if (a.size() == 0) throwValue({}, "agglomerate", "0 spheres", "empty agglomerate", "at least one sphere");
  if (!(o.platenVelocity > 0)) throwValue({}, "platen_velocity", fmt::format("{}", o.platenVelocity), "must be positive", "> 0 m/s");
  CrushResult r;
  Scene scene;
  const double density = 2650.0;
  Vec3 c = Vec3::Zero();
  for (const auto& p : a.centers) c += p;
  c /= static_cast<double>(a.size());
  double zlo = 1e300, zhi = -1e300, rb = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    zlo = std::min(zlo, a.centers[k].z() - a.radii[k]);
    zhi = std::max(zhi, a.centers[k].z() + a.radii[k]);
    rb = std::max(rb, (a.centers[k] - c).norm() + a.radii[k]);
    SphereSpec s;
    s.position = a.centers[k];
    s.radius = a.radii[k];
    s.density = density;
    s.agglomerate = 0;
    s.id = static_cast<std::int64_t>(k);
    scene.particles.add(s);
  }
  const double E = m.get("bond.modulus");
  for (const auto& b : a.bonds) {
    BondSpec s;
    s.i = b.i;
    s.j = b.j;
    s.kind = BondKind::Parallel;
    s.radiusMultiplier = b.radiusMultiplier * m.get("bond.radius_multiplier");
    if (E > 0) {
      s.kn = bondStiffnessFromModulus(E, a.radii[b.i], a.radii[b.j]);
      s.ks = s.kn / m.get("bond.stiffness_ratio");
    } else {
      s.kn = m.get("bond.normal_stiffness");
      s.ks = m.get("bond.shear_stiffness");
    }
    s.agglomerate = 0;
    scene.bonds.add(s, scene.particles);
  }
  assignAgglomerateStrengths(scene.bonds, m.get("bond.tensile_strength_mean"), m.get("bond.tensile_strength_sd"),
                             m.get("bond.shear_strength_mean"), m.get("bond.shear_strength_sd"), o.seed);
  auto wall = [&](Wall w) {
    w.friction = 0.0;
    const double kw = m.get("contact.wall_stiffness");
    if (kw > 0) {
      w.kn = kw;
      w.ks = kw / m.get("contact.stiffness_ratio");
    }
    return w;
  };
  const Index bottom = scene.addWall(wall(Wall::plane("bottom_platen", Vec3(c.x(), c.y(), zlo), Vec3::UnitZ(), WallRole::Platen)));
  const Index top = scene.addWall(wall(Wall::plane("top_platen", Vec3(c.x(), c.y(), zhi), -Vec3::UnitZ(), WallRole::Platen)));
  r.diameter = o.diameter > 0 ? o.diameter : 2 * rb;
  r.spheres = a.size();
  r.bonds = a.bonds.size();
  RunOptions ro;
  ro.threads = o.threads;
  Simulation sim(std::move(scene), makeContactLaw(m), makeSimulationOptions(m, ro));
  addModelEffects(sim, m);
  sim.scene().walls[top].velocity = Vec3(0, 0, -o.platenVelocity);
  sim.initialize();
  r.timestep = sim.timestep();
  r.curve = Table({"axial_displacement", "top_force", "bottom_force", "broken_bonds"});
  const double h0 = zhi - zlo;
  double peak = 0, peakDisp = 0;
  std::int64_t steps = 0;
  while (steps < o.maxSteps) {
    sim.step();
    ++steps;
    const double disp = h0 - (sim.scene().walls[top].point.z() - sim.scene().walls[bottom].point.z());
    const double f = sim.wallForces()[top].normalForce;
    if (f > peak) {
      peak = f;
      peakDisp = disp;
    }
    if (steps % std::max(1, o.recordEvery) == 0)
      r.curve.addRow({disp, f, sim.wallForces()[bottom].normalForce, static_cast<double>(sim.bondBreaks().size())});
    const bool broke = !sim.bondBreaks().empty();
    if (broke && peak > 0 && f < o.dropFraction * peak) break;
    if (disp > o.maxStrain * r.diameter) break;
  }
  r.steps = steps;
  r.failureForce = peak;
  r.failureDisplacement = peakDisp;
  r.tensileStrength = peak / (r.diameter * r.diameter);
  for (const auto& ev : sim.bondBreaks()) (ev.mode == BreakMode::Tension ? r.tensionBreaks : r.shearBreaks)++;
  r.brokenBonds = sim.bondBreaks().size();
  std::vector<Index> all(sim.scene().particles.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = static_cast<Index>(k);
  std::vector<int> lab;
  r.fragments = bondComponents(sim.scene().bonds, all, lab);
  return r;
}

std::vector<CrushResult> crushStudy(const Model& m, const CrushStudyOptions& o) {
  if (o.count < 1) throwValue({}, "count", std::to_string(o.count), "must be positive", ">= 1");
  if (!(o.diameterMin > 0) || !(o.diameterMax >= o.diameterMin))
    throwValue({}, "diameter range", fmt::format("[{}, {}]", o.diameterMin, o.diameterMax), "invalid", "0 < d_min <= d_max");
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> ud(o.diameterMin, o.diameterMax);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<CrushResult> out;
  for (int k = 0; k < o.count; ++k) {
    const double d = ud(rng);
    packing::HcpOptions h;
    h.radius = o.subRadius > 0 ? o.subRadius : (m.get("specimen.sub_radius") > 0 ? m.get("specimen.sub_radius") : d / 10.0);
    h.orientation = packing::Orientation::Fixed;
    Quat q(nd(rng), nd(rng), nd(rng), nd(rng));
    q.normalize();
    h.rotation = q;
    h.computeFidelity = false;
    packing::Agglomerate a = packing::packHcp(packing::sphereShape(0.5 * d), h);
    CrushOptions co;
    co.platenVelocity = o.platenVelocity;
    co.threads = o.threads;
    co.diameter = d;
    co.seed = o.seed * 1000003ULL + static_cast<std::uint64_t>(k);
    out.push_back(crushAgglomerate(a, m, co));
    if (o.progress) o.progress(k + 1, o.count);
  }
  return out;
}

}  // namespace grainlab::dem
