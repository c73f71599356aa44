#include "grainlab/dem/scenario.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <set>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/dem/registry.h"
#include "grainlab/dem/simulation.h"
#include "grainlab/dem/timestep.h"
#include "grainlab/io/hdf5.h"
#include "grainlab/io/vtk.h"

namespace fs = std::filesystem;

namespace grainlab::dem {

// ---------------------------------------------------------------------------------------------
// building blocks

std::unique_ptr<ContactLaw> makeContactLaw(const Model& m) {
  const Registry& reg = Registry::instance();
  if (m.contactLaw() == "hertz") {
    ParamSet p = reg.defaults(PluginKind::ContactLaw, "hertz");
    p.set("shear_modulus", m.get("contact.shear_modulus"), "model");
    p.set("poisson", m.get("contact.poisson"), "model");
    p.set("friction", m.get("contact.friction"), "model");
    return reg.makeContactLaw("hertz", p);
  }
  ParamSet p = reg.defaults(PluginKind::ContactLaw, "linear");
  if (m.usesContactModulus()) {
    p.set("contact_modulus", m.get("contact.contact_modulus"), "model");
  } else {
    p.set("normal_stiffness", m.get("contact.normal_stiffness"), "model");
    p.set("contact_modulus", 0.0, "model");
  }
  p.set("stiffness_ratio", m.get("contact.stiffness_ratio"), "model");
  p.set("friction", m.get("contact.friction"), "model");
  return reg.makeContactLaw("linear", p);
}

SimulationOptions makeSimulationOptions(const Model& m, const RunOptions& o) {
  SimulationOptions s;
  s.timestep = o.timestep;
  s.safety = m.get("time.safety");
  s.localDamping = m.get("damping.local");
  s.densityScaling = m.get("time.density_scaling");
  s.threads = std::max(1, o.threads);
  return s;
}

void addModelEffects(Simulation& sim, const Model& m) {
  const Registry& reg = Registry::instance();
  static const std::vector<std::pair<std::string, std::vector<std::string>>> table = {
      {"wall_friction", {"mu_wall"}},
      {"platen_friction", {"mu_platen"}},
      {"rolling_resistance", {"mu_roll", "k_roll"}},
      {"viscous_damping", {"beta"}},
      {"gravity", {"g"}},
      {"strength_size_effect", {"weibull_m", "d_ref"}},
  };
  for (const auto& [name, params] : table) {
    if (!m.effectEnabled(name)) continue;
    ParamSet p = reg.defaults(PluginKind::Effect, name);
    for (const auto& k : params) p.set(k, m.get("effects." + name + "." + k), "model");
    sim.addEffect(reg.makeEffect(name, p, true));
  }
}

SpecimenOptions makeSpecimenOptions(const Model& m, double density) {
  SpecimenOptions s;
  s.agglomerates = m.grains() == "agglomerates";
  if (s.agglomerates && m.agglomerateTemplate() != "hcp")
    throwValue("model", "specimen.template", m.agglomerateTemplate(),
               "only the hcp template is available for agglomerates built from a grain table", "hcp");
  s.subRadius = m.get("specimen.sub_radius");
  s.targetVoidRatio = m.get("specimen.target_void_ratio");
  s.density = density;
  s.bondTemplate.kind = BondKind::Parallel;
  s.bondTemplate.kn = m.get("bond.normal_stiffness");
  s.bondTemplate.ks = m.get("bond.shear_stiffness");
  s.bondTemplate.radiusMultiplier = m.get("bond.radius_multiplier");
  s.bondModulus = m.get("bond.modulus");
  s.bondStiffnessRatio = m.get("bond.stiffness_ratio");
  s.tensileMean = m.get("bond.tensile_strength_mean");
  s.tensileSd = m.get("bond.tensile_strength_sd");
  s.shearMean = m.get("bond.shear_strength_mean");
  s.shearSd = m.get("bond.shear_strength_sd");
  s.seed = static_cast<std::uint64_t>(m.get("bond.seed"));
  return s;
}

namespace {

// ---------------------------------------------------------------------------------------------
// walls of a test

struct Rig {
  Index bottom = -1, top = -1;
  std::vector<Index> sides;  // cylinder: one; box: x-, x+, y-, y+
  bool cylinder = true;
  double H0 = 0, V0 = 0, A0 = 0;
  double bottomZ0 = 0, topZ0 = 0;
  double R0 = 0;
};

double height(const Scene& s, const Rig& r) { return s.walls[r.top].point.z() - s.walls[r.bottom].point.z(); }
double area(const Scene& s, const Rig& r) {
  if (r.sides.empty()) return r.A0;
  if (r.cylinder) return M_PI * s.walls[r.sides[0]].radius * s.walls[r.sides[0]].radius;
  double wx = s.walls[r.sides[1]].point.x() - s.walls[r.sides[0]].point.x();
  double wy = s.walls[r.sides[3]].point.y() - s.walls[r.sides[2]].point.y();
  return wx * wy;
}
double sideArea(const Scene& s, const Rig& r, std::size_t k) {
  const double H = height(s, r);
  if (r.cylinder) return 2 * M_PI * s.walls[r.sides[0]].radius * H;
  if (k < 2) return H * (s.walls[r.sides[3]].point.y() - s.walls[r.sides[2]].point.y());
  return H * (s.walls[r.sides[1]].point.x() - s.walls[r.sides[0]].point.x());
}
double lateralStress(const Simulation& sim, const Rig& r) {
  if (r.sides.empty()) return 0;
  double sum = 0;
  for (std::size_t k = 0; k < r.sides.size(); ++k)
    sum += sim.wallForces()[r.sides[k]].normalForce / sideArea(sim.scene(), r, k);
  return sum / static_cast<double>(r.sides.size());
}

Wall withMaterial(Wall w, const Model& m) {
  w.friction = 0.0;  // frictionless unless wall_friction / platen_friction enable it (effects set it at setup)
  const double kw = m.get("contact.wall_stiffness");
  if (kw > 0) {
    w.kn = kw;
    w.ks = kw / m.get("contact.stiffness_ratio");
  }
  return w;
}

Rig buildRig(Scene& scene, const Experiment& e, const Model& m, bool lateral) {
  Rig r;
  const SpecimenGeometry& g = e.specimen;
  r.cylinder = g.shape == SpecimenShape::Cylinder;
  r.bottomZ0 = g.bottomZ;
  r.topZ0 = g.bottomZ + g.initialHeight();
  r.H0 = g.initialHeight();
  r.A0 = g.area();
  r.V0 = r.A0 * r.H0;
  r.bottom = scene.addWall(withMaterial(Wall::plane("bottom_platen", Vec3(0, 0, r.bottomZ0), Vec3::UnitZ(), WallRole::Platen), m));
  r.top = scene.addWall(withMaterial(Wall::plane("top_platen", Vec3(0, 0, r.topZ0), -Vec3::UnitZ(), WallRole::Platen), m));
  if (!lateral) return r;
  if (r.cylinder) {
    r.R0 = g.radius;
    r.sides.push_back(scene.addWall(withMaterial(Wall::cylinder("mold", Vec3::Zero(), Vec3::UnitZ(), g.radius), m)));
  } else {
    r.sides.push_back(scene.addWall(withMaterial(Wall::plane("wall_x_min", Vec3(g.boxMin.x(), 0, 0), Vec3::UnitX(), WallRole::Side), m)));
    r.sides.push_back(scene.addWall(withMaterial(Wall::plane("wall_x_max", Vec3(g.boxMax.x(), 0, 0), -Vec3::UnitX(), WallRole::Side), m)));
    r.sides.push_back(scene.addWall(withMaterial(Wall::plane("wall_y_min", Vec3(0, g.boxMin.y(), 0), Vec3::UnitY(), WallRole::Side), m)));
    r.sides.push_back(scene.addWall(withMaterial(Wall::plane("wall_y_max", Vec3(0, g.boxMax.y(), 0), -Vec3::UnitY(), WallRole::Side), m)));
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// VTK / HDF5 output

class FrameWriter {
 public:
  FrameWriter(std::string dir, const Specimen& spec)
      : mDir(std::move(dir)),
        mSpec(spec),
        mParticles(mDir + "/particles.pvd"),
        mContacts(mDir + "/contacts.pvd"),
        mBroken(mDir + "/broken_bonds.pvd"),
        mWalls(mDir + "/walls.pvd") {
    ensureDirectory(mDir + "/vtk");
    const Particles& p = spec.scene.particles;
    mInitial.resize(p.size());
    for (std::size_t k = 0; k < p.size(); ++k) mInitial[static_cast<std::size_t>(p.id[k])] = p.position(k);
  }

  void write(const Simulation& sim, const GrainState& gs, const Rig& rig, double strain) {
    const Scene& sc = sim.scene();
    const Particles& p = sc.particles;
    const std::string tag = fmt::format("{:04d}", mFrame++);
    io::FieldData fd;
    fd.numbers = {{"time", sim.time()}, {"axial_strain", strain}};
    // particles
    std::vector<Vec3> pos(p.size()), vel(p.size()), disp(p.size()), rot(p.size());
    std::vector<int> grain(p.size()), fractured(p.size());
    for (std::size_t k = 0; k < p.size(); ++k) {
      pos[k] = p.position(k);
      vel[k] = p.velocity(k);
      disp[k] = pos[k] - mInitial[static_cast<std::size_t>(p.id[k])];
      Eigen::AngleAxisd aa(p.orientation(k).normalized());
      rot[k] = aa.angle() * aa.axis();
      const std::int32_t g = mSpec.grainOfParticleId[static_cast<std::size_t>(p.id[k])];
      grain[k] = static_cast<int>(mSpec.grainIds[g]);
      fractured[k] = gs.fractured.empty() ? 0 : gs.fractured[g];
    }
    const std::string pf = "vtk/particles_" + tag + ".vtu";
    io::writeParticlesVtu(mDir + "/" + pf, pos, p.radius,
                          {io::DataArray::vectors("velocity", vel, "m/s"), io::DataArray::vectors("displacement", disp, "m"),
                           io::DataArray::vectors("rotation", rot, "rad"), io::DataArray::ints("agglomerate_id", grain),
                           io::DataArray::ints("fractured", fractured)},
                          fd);
    mParticles.add(sim.time(), mDir + "/" + pf);
    // contact network
    auto net = contactNetwork(sim);
    std::vector<Vec3> cp;
    std::vector<std::pair<int, int>> cl;
    std::vector<double> fn;
    std::vector<Vec3> fv;
    std::vector<int> wall;
    for (const auto& c : net) {
      cl.emplace_back(static_cast<int>(cp.size()), static_cast<int>(cp.size() + 1));
      cp.push_back(c.a);
      cp.push_back(c.b);
      fn.push_back(c.normalForce);
      fv.push_back(c.force);
      wall.push_back(c.wall);
    }
    const std::string cf = "vtk/contacts_" + tag + ".vtp";
    io::writeLinesVtp(mDir + "/" + cf, cp, cl,
                      {io::DataArray::scalars("normal_force", fn, "N"), io::DataArray::vectors("force", fv, "N"),
                       io::DataArray::ints("wall", wall)},
                      {}, fd);
    mContacts.add(sim.time(), mDir + "/" + cf);
    // broken bonds by mode
    std::vector<Vec3> bp;
    std::vector<std::pair<int, int>> bl;
    std::vector<int> mode, agg;
    std::vector<int> modeOfBond(sc.bonds.size(), -1);
    for (const auto& ev : sim.bondBreaks())
      if (ev.bond >= 0 && static_cast<std::size_t>(ev.bond) < modeOfBond.size()) modeOfBond[ev.bond] = static_cast<int>(ev.mode);
    for (std::size_t b = 0; b < sc.bonds.size(); ++b) {
      if (!sc.bonds.broken[b]) continue;
      bl.emplace_back(static_cast<int>(bp.size()), static_cast<int>(bp.size() + 1));
      bp.push_back(p.position(sc.bonds.i[b]));
      bp.push_back(p.position(sc.bonds.j[b]));
      mode.push_back(modeOfBond[b]);
      const std::int32_t a = sc.bonds.agglomerate[b];
      agg.push_back(a >= 0 ? static_cast<int>(mSpec.grainIds[a]) : -1);
    }
    const std::string bf = "vtk/broken_bonds_" + tag + ".vtp";
    io::writeLinesVtp(mDir + "/" + bf, bp, bl, {io::DataArray::ints("mode", mode), io::DataArray::ints("agglomerate_id", agg)},
                      {}, fd);
    mBroken.add(sim.time(), mDir + "/" + bf);
    // walls
    std::vector<Vec3> wp;
    std::vector<std::array<int, 3>> tri;
    std::vector<int> wid;
    const Aabb box = sc.bounds();
    const double half = 0.6 * std::max(box.extent().x(), box.extent().y()) + 1e-12;
    const double zlo = sc.walls[rig.bottom].point.z(), zhi = sc.walls[rig.top].point.z();
    for (std::size_t w = 0; w < sc.walls.size(); ++w) {
      const Wall& W = sc.walls[w];
      auto quad = [&](const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
        int o = static_cast<int>(wp.size());
        wp.insert(wp.end(), {a, b, c, d});
        tri.push_back({o, o + 1, o + 2});
        tri.push_back({o, o + 2, o + 3});
        wid.push_back(static_cast<int>(w));
        wid.push_back(static_cast<int>(w));
      };
      if (W.kind == WallKind::Cylinder) {
        const int seg = 48;
        for (int s = 0; s < seg; ++s) {
          double a0 = 2 * M_PI * s / seg, a1 = 2 * M_PI * (s + 1) / seg;
          Vec3 p0(W.point.x() + W.radius * std::cos(a0), W.point.y() + W.radius * std::sin(a0), 0);
          Vec3 p1(W.point.x() + W.radius * std::cos(a1), W.point.y() + W.radius * std::sin(a1), 0);
          quad(Vec3(p0.x(), p0.y(), zlo), Vec3(p1.x(), p1.y(), zlo), Vec3(p1.x(), p1.y(), zhi), Vec3(p0.x(), p0.y(), zhi));
        }
      } else {
        Vec3 n = W.normal.normalized();
        Vec3 u = (std::abs(n.z()) < 0.9 ? n.cross(Vec3::UnitZ()) : n.cross(Vec3::UnitX())).normalized();
        Vec3 v = n.cross(u);
        Vec3 c = W.point;
        if (std::abs(n.z()) < 0.9) c.z() = 0.5 * (zlo + zhi);
        else { c.x() = box.center().x(); c.y() = box.center().y(); }
        double hu = half, hv = std::abs(n.z()) < 0.9 ? 0.5 * (zhi - zlo) : half;
        quad(c - hu * u - hv * v, c + hu * u - hv * v, c + hu * u + hv * v, c - hu * u + hv * v);
      }
    }
    const std::string wf = "vtk/walls_" + tag + ".vtp";
    io::writeTrianglesVtp(mDir + "/" + wf, wp, tri, {io::DataArray::ints("wall", wid)}, fd);
    mWalls.add(sim.time(), mDir + "/" + wf);
    mParticles.write();
    mContacts.write();
    mBroken.write();
    mWalls.write();
  }

 private:
  std::string mDir;
  const Specimen& mSpec;
  io::PvdWriter mParticles, mContacts, mBroken, mWalls;
  std::vector<Vec3> mInitial;
  int mFrame = 0;
};

Scan scanFromState(const Specimen& spec, const GrainState& gs, const std::string& file, double strain) {
  Scan s;
  s.file = file;
  s.axialStrain = strain;
  s.ids = spec.grainIds;
  s.positions = gs.position;
  s.radii = spec.grainRadius;
  s.hasOrientation = true;
  s.orientations = gs.rotation;
  if (spec.agglomerates) {
    s.hasFractured = true;
    s.fractured = gs.fractured;
  }
  return s;
}

void writeHistory(const std::string& path, const SimulationResult& r, const Specimen& spec) {
  io::H5File f(path, io::H5File::Mode::Create);
  f.writeProvenance();
  f.setAttribute("/", "test", testKindName(r.test));
  f.setAttribute("/", "timestep", r.timestep);
  f.setAttribute("/", "critical_timestep", r.criticalTimestep);
  f.setAttribute("/", "applied_strain_rate", r.appliedStrainRate);
  f.setAttribute("/", "max_inertial_number", r.maxInertialNumber);
  f.setAttribute("/", "steps", static_cast<double>(r.steps));
  f.writeTable("/curves", r.curves);
  f.createGroup("/scans");
  for (const auto& s : r.scans) {
    Table t({"id", "x", "y", "z", "radius", "qw", "qx", "qy", "qz"});
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Quat& q = s.orientations[i];
      t.addRow({static_cast<double>(s.ids[i]), s.positions[i].x(), s.positions[i].y(), s.positions[i].z(), s.radii[i],
                q.w(), q.x(), q.y(), q.z()});
    }
    if (s.hasFractured) {
      std::vector<double> fr(s.fractured.begin(), s.fractured.end());
      t.addColumn("fractured", fr);
    }
    std::string name = fs::path(s.file).stem().string();
    f.writeTable("/scans/" + name, t);
    f.setAttribute("/scans/" + name, "axial_strain", s.axialStrain);
  }
  Table br({"time", "axial_strain", "grain_id", "mode", "x", "y", "z"});
  for (const auto& b : r.breaks)
    br.addRow({b.time, b.axialStrain, static_cast<double>(b.grainId), static_cast<double>(b.mode), b.position.x(),
               b.position.y(), b.position.z()});
  f.writeTable("/bond_breaks", br);
  const GrainState& g = r.finalState;
  Table fin({"id", "dx", "dy", "dz", "rotation_angle", "fragments", "broken_fraction", "fractured", "sxx", "syy", "szz",
             "sxy", "sxz", "syz"});
  for (std::size_t i = 0; i < spec.grainCount() && i < g.position.size(); ++i) {
    Mat3 s = g.stress.empty() ? Mat3::Zero() : g.stress[i];
    fin.addRow({static_cast<double>(spec.grainIds[i]), g.displacement[i].x(), g.displacement[i].y(), g.displacement[i].z(),
                Eigen::AngleAxisd(g.rotation[i]).angle(), static_cast<double>(g.fragments[i]), g.brokenFraction[i],
                static_cast<double>(g.fractured[i]), s(0, 0), s(1, 1), s(2, 2), s(0, 1), s(0, 2), s(1, 2)});
  }
  f.writeTable("/final_grains", fin);
  f.commit();
}

// sampling points of a curve: centred averaging windows
struct Sampler {
  std::vector<double> targets;
  std::size_t next = 0;
  double halfWidth = 0;  // strain
  double sum[6] = {0, 0, 0, 0, 0, 0};
  int count = 0;
};

}  // namespace

// ---------------------------------------------------------------------------------------------

SimulationResult runExperiment(const Experiment& e, const Model& m, const RunOptions& o) {
  validateExperiment(e, e.folder.empty() ? "experiment" : e.folder);
  Specimen spec = buildSpecimen(e.initialScan(), e.specimen, makeSpecimenOptions(m, e.density));
  return runExperiment(e, m, std::move(spec), o);
}

SimulationResult runExperiment(const Experiment& e, const Model& m, Specimen spec, const RunOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  validateExperiment(e, e.folder.empty() ? "experiment" : e.folder);
  if (e.test == TestKind::Triaxial && e.specimen.lateralBoundary == LateralBoundary::FlexibleMembrane)
    throwValue(e.folder, "specimen.lateral_boundary", "flexible_membrane",
               "the flexible membrane boundary is not implemented yet in grainlab simulate", "rigid_servo");
  if (spec.grainCount() == 0 || spec.members.size() != spec.grainCount() || spec.grainRadius.size() != spec.grainCount() ||
      spec.initialBonds.size() != spec.grainCount() || spec.grainOfParticleId.size() != spec.scene.particles.size())
    throwValue("specimen", "grains", std::to_string(spec.grainCount()), "inconsistent specimen bookkeeping",
               "grainIds, members, grainRadius, initialBonds per grain and grainOfParticleId per particle");
  for (std::size_t k = 0; k < spec.scene.particles.size(); ++k)
    if (spec.scene.particles.id[k] != static_cast<std::int64_t>(k))
      throwValue("specimen", "particles.id", std::to_string(spec.scene.particles.id[k]),
                 "particle user ids must be 0..n-1 in insertion order", std::to_string(k));
  SimulationResult res;
  res.test = e.test;
  Scene scene = spec.scene;
  const bool lateral = e.test != TestKind::SingleParticle;
  Rig rig = buildRig(scene, e, m, lateral);
  if (e.test == TestKind::SingleParticle) {
    // platens touch the lowest and highest sphere (an agglomerate's envelope lies inside its grain
    // sphere); strains are relative to that gap
    double zlo = 1e300, zhi = -1e300;
    const Particles& P = scene.particles;
    for (std::size_t k = 0; k < P.size(); ++k) {
      zlo = std::min(zlo, P.z[k] - P.radius[k]);
      zhi = std::max(zhi, P.z[k] + P.radius[k]);
    }
    scene.walls[rig.bottom].point.z() = zlo;
    scene.walls[rig.top].point.z() = zhi;
    rig.bottomZ0 = zlo;
    rig.topZ0 = zhi;
    rig.H0 = zhi - zlo;
    rig.V0 = rig.A0 * rig.H0;
  }
  res.particles = scene.particles.size();
  res.bonds = scene.bonds.size();

  Simulation sim(std::move(scene), makeContactLaw(m), makeSimulationOptions(m, o));
  addModelEffects(sim, m);
  // servo walls for the triaxial test
  const double conf = e.specimen.confiningStress;
  if (e.test == TestKind::Triaxial) {
    for (Index w : rig.sides) {
      Wall& W = sim.scene().walls[w];
      W.servo.enabled = true;
      W.servo.targetStress = conf;
      W.servo.maxVelocity = 0.05 * rig.H0 / 1e-3;  // generous; the automatic gain limits it
    }
    for (Index w : {rig.top, rig.bottom}) {
      Wall& W = sim.scene().walls[w];
      W.servo.enabled = true;
      W.servo.targetStress = conf;
      W.servo.maxVelocity = 0.05 * rig.H0 / 1e-3;
    }
    auto updateAreas = [&rig, lateral](Simulation& s) {
      Scene& sc = s.scene();
      if (!lateral) return;
      for (std::size_t k = 0; k < rig.sides.size(); ++k) sc.walls[rig.sides[k]].servo.area = sideArea(sc, rig, k);
      sc.walls[rig.top].servo.area = area(sc, rig);
      sc.walls[rig.bottom].servo.area = area(sc, rig);
    };
    updateAreas(sim);
    sim.addStepHook("servo_areas", updateAreas);
  }
  sim.initialize();
  res.timestep = sim.timestep();
  res.criticalTimestep = sim.estimateTimestep().critical;
  GrainTracker tracker(spec);

  // mean grain diameter for the inertial number
  double dmean = 0;
  for (double r : spec.grainRadius) dmean += 2 * r;
  dmean /= static_cast<double>(spec.grainCount());
  const double rhoScaled = e.density * m.get("time.density_scaling");

  auto stepOnce = [&]() {
    if (o.maxSteps >= 0 && sim.stepCount() >= o.maxSteps) return false;
    sim.step();
    return true;
  };
  bool stopped = false;

  // --- triaxial: isotropic consolidation to the confining stress
  if (e.test == TestKind::Triaxial) {
    const Index maxConsolidation = 2'000'000;
    Index n = 0;
    for (; n < maxConsolidation; ++n) {
      if (!stepOnce()) { stopped = true; break; }
      if (n % 200 == 199) {
        const auto& wf = sim.wallForces();
        bool ok = true;
        const double A = area(sim.scene(), rig);
        for (Index w : {rig.top, rig.bottom}) ok = ok && std::abs(wf[w].normalForce / A - conf) < 0.02 * conf;
        for (std::size_t k = 0; k < rig.sides.size(); ++k)
          ok = ok && std::abs(wf[rig.sides[k]].normalForce / sideArea(sim.scene(), rig, k) - conf) < 0.02 * conf;
        if (ok) break;
      }
    }
    if (n >= maxConsolidation)
      throw Error(Error::Info{ErrorKind::Numerical, e.folder, "specimen.confining_stress", fmt::format("{}", conf),
                              "isotropic consolidation did not reach the confining stress within 2 % in 2e6 steps",
                              "a stiffer contact law, a smaller confining stress or more damping"});
    for (Index w : {rig.top, rig.bottom}) {
      Wall& W = sim.scene().walls[w];
      W.servo.enabled = false;
      W.velocity = Vec3::Zero();
    }
    rig.H0 = height(sim.scene(), rig);
    rig.A0 = area(sim.scene(), rig);
    rig.V0 = rig.A0 * rig.H0;
  }

  // --- axial loading
  const double rate = m.get("time.strain_rate") > 0 ? m.get("time.strain_rate") : e.axialStrainRate;
  res.appliedStrainRate = rate;
  const double vel = rate * rig.H0;
  if (e.movingPlaten == MovingPlaten::Top) {
    sim.scene().walls[rig.top].velocity = Vec3(0, 0, -vel);
  } else {
    sim.scene().walls[rig.top].velocity = Vec3(0, 0, -0.5 * vel);
    sim.scene().walls[rig.bottom].velocity = Vec3(0, 0, 0.5 * vel);
  }
  const double topZ0 = sim.scene().walls[rig.top].point.z();
  const double botZ0 = sim.scene().walls[rig.bottom].point.z();

  // sampling targets
  Sampler smp;
  {
    std::set<double> t(e.curves.col("axial_strain").begin(), e.curves.col("axial_strain").end());
    smp.targets.assign(t.begin(), t.end());
  }
  std::vector<std::pair<double, std::string>> scanTargets;
  for (const auto& s : e.scans) scanTargets.emplace_back(s.axialStrain, s.file);
  double maxStrain = smp.targets.empty() ? 0 : smp.targets.back();
  for (const auto& s : scanTargets) maxStrain = std::max(maxStrain, s.first);
  const double dStrain = rate * sim.timestep();
  smp.halfWidth = 100 * dStrain;
  for (std::size_t k = 1; k < smp.targets.size(); ++k)
    smp.halfWidth = std::min(smp.halfWidth, 0.5 * (smp.targets[k] - smp.targets[k - 1]));

  std::vector<std::string> cols = {"axial_strain", "axial_displacement", "top_force", "bottom_force", "axial_stress"};
  if (e.test != TestKind::SingleParticle) cols.push_back("lateral_stress");
  if (e.test == TestKind::Triaxial) {
    cols.push_back("deviator_stress");
    cols.push_back("volumetric_strain");
  }
  if (spec.agglomerates) {
    cols.push_back("fractured_fraction");
    cols.push_back("broken_bond_fraction");
  }
  res.curves = Table(cols);
  const double singleD = 2.0 * spec.grainRadius.front();

  std::unique_ptr<FrameWriter> frames;
  if (!o.outDir.empty()) {
    ensureDirectory(o.outDir);
    if (o.writeVtk) frames = std::make_unique<FrameWriter>(o.outDir, spec);
  }
  std::size_t nextScan = 0, nextFrame = 0;
  const int nFrames = std::max(0, o.vtkFrames);

  auto strainNow = [&]() { return (rig.H0 - height(sim.scene(), rig)) / rig.H0; };
  double peak = 0, peakDisp = 0;
  bool failed = false;
  std::size_t breaksSeen = 0;
  int progressed = -1;

  auto handleScans = [&](double eps, bool force) {
    while (nextScan < scanTargets.size() && (eps >= scanTargets[nextScan].first || force)) {
      GrainState gs = tracker.state(sim, false);
      res.scans.push_back(scanFromState(spec, gs, scanTargets[nextScan].second, scanTargets[nextScan].first));
      if (frames) frames->write(sim, gs, rig, eps);
      ++nextScan;
      if (force) break;
    }
    if (frames && nFrames > 0 && maxStrain > 0) {
      while (nextFrame < static_cast<std::size_t>(nFrames) &&
             eps >= maxStrain * static_cast<double>(nextFrame + 1) / static_cast<double>(nFrames + 1)) {
        frames->write(sim, tracker.state(sim, false), rig, eps);
        ++nextFrame;
      }
    }
  };
  auto emitRow = [&](double target) {
    const double n = std::max(1, smp.count);
    const double eps = smp.sum[0] / n, top = smp.sum[1] / n, bot = smp.sum[2] / n, lat = smp.sum[3] / n,
                 A = smp.sum[4] / n, V = smp.sum[5] / n;
    (void)eps;
    std::vector<double> row = {target, target * rig.H0, top, bot,
                               e.test == TestKind::SingleParticle ? top / (singleD * singleD) : top / rig.A0};
    if (e.test != TestKind::SingleParticle) row.push_back(lat);
    if (e.test == TestKind::Triaxial) {
      row.push_back(top / A - lat);
      row.push_back((rig.V0 - V) / rig.V0);
    }
    if (spec.agglomerates) {
      GrainState gs = tracker.state(sim, false);
      row.push_back(gs.fracturedFraction);
      row.push_back(gs.brokenBondFraction);
    }
    res.curves.addRow(row);
    const double p = e.test == TestKind::SingleParticle ? top / (singleD * singleD) : 0.5 * (top / rig.A0 + lat);
    static_cast<void>(p);
    if (e.test != TestKind::SingleParticle) {
      const double pm = 0.5 * (top / rig.A0 + lat);
      if (pm > 0) {
        const double I = inertialNumber(rate, dmean, rhoScaled, pm);
        res.maxInertialNumber = std::max(res.maxInertialNumber, I);
      }
    }
    smp.count = 0;
    std::fill(std::begin(smp.sum), std::end(smp.sum), 0.0);
  };

  // initial state (strain 0)
  double eps = 0;
  while (smp.next < smp.targets.size() && smp.targets[smp.next] <= 0) {
    smp.sum[1] = sim.wallForces()[rig.top].normalForce;
    smp.sum[2] = sim.wallForces()[rig.bottom].normalForce;
    smp.sum[3] = lateralStress(sim, rig);
    smp.sum[4] = area(sim.scene(), rig);
    smp.sum[5] = smp.sum[4] * height(sim.scene(), rig);
    smp.count = 1;
    emitRow(smp.targets[smp.next]);
    ++smp.next;
  }
  handleScans(0.0, false);
  while (!stopped) {
    const bool samplesDone = smp.next >= smp.targets.size();
    const bool scansDone = nextScan >= scanTargets.size();
    if (samplesDone && scansDone) break;
    if (!stepOnce()) { stopped = true; break; }
    eps = strainNow();
    const auto& wf = sim.wallForces();
    const double top = wf[rig.top].normalForce, bot = wf[rig.bottom].normalForce;
    if (e.test == TestKind::SingleParticle) {
      // failure: the peak force before the force falls below half of it with bonds broken (the
      // curve is still recorded to the last target; later re-loading of fragments does not count)
      if (!failed && top > peak) { peak = top; peakDisp = eps * rig.H0; }
      if (!failed && peak > 0 && top < 0.5 * peak && !sim.bondBreaks().empty()) failed = true;
    }
    if (smp.next < smp.targets.size()) {
      const double target = smp.targets[smp.next];
      if (eps >= target - smp.halfWidth) {
        smp.sum[0] += eps;
        smp.sum[1] += top;
        smp.sum[2] += bot;
        smp.sum[3] += lateralStress(sim, rig);
        const double A = area(sim.scene(), rig);
        smp.sum[4] += A;
        smp.sum[5] += A * height(sim.scene(), rig);
        ++smp.count;
      }
      if (eps >= target + smp.halfWidth) {
        emitRow(target);
        ++smp.next;
      }
    }
    handleScans(eps, false);
    const auto& br = sim.bondBreaks();
    for (; breaksSeen < br.size(); ++breaksSeen) {
      BreakRecord b;
      b.time = br[breaksSeen].time;
      b.axialStrain = eps;
      b.mode = br[breaksSeen].mode;
      b.position = br[breaksSeen].position;
      const std::int32_t a = br[breaksSeen].agglomerate;
      b.grainId = a >= 0 && static_cast<std::size_t>(a) < spec.grainCount() ? spec.grainIds[a] : -1;
      res.breaks.push_back(b);
    }
    if (o.progress && maxStrain > 0) {
      int pc = static_cast<int>(100 * eps / maxStrain);
      if (pc != progressed) {
        progressed = pc;
        o.progress(eps, maxStrain);
      }
    }
  }
  (void)topZ0;
  (void)botZ0;
  res.completed = !stopped;
  res.steps = sim.stepCount();
  res.simulatedTime = sim.time();
  res.finalStrain = strainNow();
  res.finalState = tracker.state(sim, o.stress);
  if (e.test == TestKind::SingleParticle) {
    res.failureForce = peak;
    res.failureDisplacement = peakDisp;
    res.tensileStrength = peak / (singleD * singleD);
  }
  if (o.enforceQuasiStatic && res.maxInertialNumber > m.get("time.max_inertial_number"))
    throw Error(Error::Info{ErrorKind::Unstable, e.folder, "time.strain_rate", fmt::format("{}", rate),
                            fmt::format("inertial number {:.3g} exceeds time.max_inertial_number {:.3g}", res.maxInertialNumber,
                                        m.get("time.max_inertial_number")),
                            "a smaller strain rate or density scaling"});
  res.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!o.outDir.empty()) {
    writeSimulationResult(o.outDir, res, e);
    if (o.writeHdf5) writeHistory(o.outDir + "/history.h5", res, spec);
    if (frames && res.scans.empty()) frames->write(sim, res.finalState, rig, res.finalStrain);
  }
  res.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

void writeSimulationResult(const std::string& outDir, const SimulationResult& r, const Experiment& e) {
  ensureDirectory(outDir);
  const fs::path d(outDir);
  (void)e;
  writeCsv((d / "load.csv").string(), r.curves);  // the contract name, whatever the bundle calls its curves
  for (const auto& s : r.scans) {
    fs::path p = d / s.file;
    if (p.has_parent_path()) ensureDirectory(p.parent_path().string());
    writeScan(p.string(), s);
  }
  if (fs::exists(d / "particles.pvd")) {
    io::ParaviewView view;
    view.title = fmt::format("{} simulated by grainlab: spheres coloured by fracture, force chains as tubes",
                             testKindName(r.test));
    view.particles = "particles.pvd";
    view.colourBy = "fractured";
    if (fs::exists(d / "contacts.pvd")) view.contacts = "contacts.pvd";
    if (fs::exists(d / "walls.pvd")) view.walls = "walls.pvd";
    io::writeParaviewScript((d / "view.py").string(), view);
  }
  Json j;
  j["test"] = testKindName(r.test);
  j["completed"] = r.completed;
  j["steps"] = r.steps;
  j["timestep"] = r.timestep;
  j["critical_timestep"] = r.criticalTimestep;
  j["simulated_time"] = r.simulatedTime;
  j["applied_strain_rate"] = r.appliedStrainRate;
  j["max_inertial_number"] = r.maxInertialNumber;
  j["final_axial_strain"] = r.finalStrain;
  j["particles"] = r.particles;
  j["bonds"] = r.bonds;
  j["bond_breaks"] = r.breaks.size();
  j["fractured_fraction"] = r.finalState.fracturedFraction;
  j["broken_bond_fraction"] = r.finalState.brokenBondFraction;
  j["wall_seconds"] = r.wallSeconds;
  if (r.test == TestKind::SingleParticle) {
    j["failure_force"] = r.failureForce;
    j["tensile_strength"] = r.tensileStrength;
    j["failure_displacement"] = r.failureDisplacement;
  }
  writeJsonAtomic((d / "summary.json").string(), j);
}

}  // namespace grainlab::dem
