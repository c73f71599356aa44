// Flexible membrane installed after the rigid-wall consolidation (seed ch. 9): Simulation::setWallActive
// (an inactive wall carries no force, does not move, is checkpointed), installMembrane into a running
// simulation (stress-free bonds on the consolidated boundary, same layout as addMembrane), and a membrane
// triaxial stopped and resumed around the installation ends bitwise as the uninterrupted run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>
#include <unistd.h>

#include "dem_test_util.h"
#include "grainlab/dem/checkpoint.h"
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/membrane.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/scenario.h"

using namespace demtest;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;

fs::path tempDir(const std::string& tag) {
  fs::path d = fs::temp_directory_path() / ("grainlab_membrane_install_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// One sphere pressed into a floor, a lid moving down above it (servo on the floor).
std::unique_ptr<Simulation> floorAndLid() {
  Scene s;
  const double r = 1e-3;
  s.addSphere(sphere(Vec3(0, 0, r - 1e-5), r, 2650));
  Wall floor = Wall::plane("floor", Vec3::Zero(), Vec3::UnitZ(), WallRole::Platen);
  floor.servo.enabled = true;
  floor.servo.targetStress = 1e3;
  floor.servo.area = 1e-6;
  s.addWall(floor);
  Wall lid = Wall::plane("lid", Vec3(0, 0, 0.01), -Vec3::UnitZ(), WallRole::Platen);
  lid.velocity = Vec3(0, 0, -0.1);
  s.addWall(lid);
  return std::make_unique<Simulation>(std::move(s), linearLaw(1e5, 4e4, 0.5), opts(1e-6));
}

}  // namespace

TEST(SetWallActive, InactiveWallCarriesNoForceDoesNotMoveAndIsCheckpointed) {
  auto sim = floorAndLid();
  sim->initialize();
  sim->step();
  ASSERT_GT(sim->wallForces()[0].normalForce, 0.0);
  EXPECT_TRUE(sim->wallActive(0));
  sim->setWallActive(0, false);
  sim->setWallActive(1, false);
  EXPECT_FALSE(sim->wallActive(0));
  EXPECT_EQ(sim->wallForces()[0].normalForce, 0.0);
  const Vec3 floor0 = sim->scene().walls[0].point, lid0 = sim->scene().walls[1].point;
  sim->step();  // the sphere still overlaps the floor, but the floor is out of the force loop
  const double vz = sim->scene().particles.vz[0];
  ASSERT_GT(vz, 0.0);  // pushed off during the first step
  for (int k = 0; k < 20; ++k) {
    sim->step();
    EXPECT_EQ(sim->wallForces()[0].normalForce, 0.0);
    EXPECT_EQ(sim->wallForces()[0].contacts, 0);
    EXPECT_EQ(sim->scene().particles.fz[0], 0.0);
    EXPECT_EQ(sim->scene().particles.vz[0], vz);  // no force: constant velocity
  }
  EXPECT_EQ(sim->scene().walls[0].point, floor0) << "an inactive servo wall does not move";
  EXPECT_EQ(sim->scene().walls[1].point, lid0) << "an inactive moving wall does not move";
  for (const ContactInfo& c : sim->contacts()) EXPECT_LT(c.wall, 0);
  EXPECT_THROW(sim->setWallActive(2, false), Error);
  EXPECT_THROW(sim->setWallActive(-1, false), Error);

  // checkpoint: the flags come back and the restored run continues bitwise
  const fs::path d = tempDir("walls");
  const std::string path = (d / "c.h5").string();
  writeCheckpoint(path, *sim, {});
  auto other = floorAndLid();
  restoreCheckpoint(path, *other);
  EXPECT_FALSE(other->wallActive(0));
  EXPECT_FALSE(other->wallActive(1));
  EXPECT_EQ(compareState(*sim, *other), "");
  sim->run(30);
  other->run(30);
  EXPECT_EQ(compareState(*sim, *other), "");
  EXPECT_EQ(other->scene().walls[1].point, lid0);

  // switched back on: the contact and the wall motion return
  auto again = floorAndLid();
  again->initialize();
  again->setWallActive(0, false);
  again->setWallActive(0, true);
  again->setWallActive(1, true);
  again->step();
  EXPECT_GT(again->wallForces()[0].normalForce, 0.0);
  EXPECT_LT(again->scene().walls[1].point.z(), 0.01);
  fs::remove_all(d);
}

TEST(MembraneInstall, InstalledIntoARunningSimulationIsStressFreeAndMatchesAddMembrane) {
  // a core of grains (fixed) inside radius R; the membrane is installed between two steps around it
  const double R = 3e-3, rg = 0.5e-3, rm = 0.2e-3, H = 6e-3;
  Scene core;
  for (int layer = 0; layer < 6; ++layer)
    for (int k = 0; k < 12; ++k) {
      const double th = 2 * kPi * (k + 0.5 * (layer & 1)) / 12;
      SphereSpec s = sphere(Vec3((R - rg - 2e-5) * std::cos(th), (R - rg - 2e-5) * std::sin(th), rg + layer * 2 * rg), rg, 2650);
      s.fixed = FixAll;
      core.addSphere(s);
    }
  MembraneOptions mo;
  mo.specimenRadius = R;
  mo.sphereRadius = rm;
  mo.zBottom = 0;
  mo.zTop = H;
  mo.bondKn = mo.bondKs = 100;
  mo.firstId = static_cast<std::int64_t>(core.particles.size());
  Scene reference = core;
  const MembraneMesh ref = addMembrane(reference, mo);

  auto law = std::make_unique<MembraneContactLaw>(linearLaw(1e5, 4e4, 0.5), rm, 1e4, 4e3, 0.0);
  SimulationOptions so;
  so.localDamping = 0.7;
  Simulation sim(std::move(core), std::move(law), so);
  ParamSet p = Registry::instance().defaults(PluginKind::Effect, "membrane_pressure");
  p.set("pressure", 0.0);
  auto eff = Registry::instance().makeEffect("membrane_pressure", p, true);
  auto* mp = dynamic_cast<MembranePressureEffect*>(eff.get());
  sim.addEffect(std::move(eff));
  sim.initialize();
  sim.run(5);
  const std::size_t n0 = sim.scene().particles.size(), b0 = sim.scene().bonds.size();
  const MembraneMesh mesh = installMembrane(sim, mo);
  ASSERT_EQ(sim.scene().particles.size(), n0 + ref.size());
  ASSERT_EQ(mesh.bonds.size(), ref.bonds.size());
  EXPECT_EQ(mesh.ids, ref.ids);
  EXPECT_EQ(mesh.rows, ref.rows);
  EXPECT_EQ(mesh.perRow, ref.perRow);
  const Particles& P = sim.scene().particles;
  const Bonds& B = sim.scene().bonds;
  for (std::size_t k = n0; k < P.size(); ++k) {  // same spheres as addMembrane, at R + r_m
    EXPECT_EQ(P.position(k), reference.particles.position(k));
    EXPECT_EQ(P.fixed[k], reference.particles.fixed[k]);
    EXPECT_NEAR(std::hypot(P.x[k], P.y[k]), R + rm, 1e-12);
  }
  for (std::size_t b = 0; b < mesh.bonds.size(); ++b) {
    EXPECT_EQ(static_cast<std::size_t>(mesh.bonds[b]), b0 + b);
    EXPECT_EQ(B.i[mesh.bonds[b]], reference.bonds.i[ref.bonds[b]]);
    EXPECT_EQ(B.j[mesh.bonds[b]], reference.bonds.j[ref.bonds[b]]);
    EXPECT_EQ(B.kind[mesh.bonds[b]], BondKind::Contact);
  }
  mp->attach(mesh);
  mp->setup(sim);
  ASSERT_TRUE(mp->ready());
  // zero pressure, nothing touches: the installed membrane stays exactly where it was, with zero bond forces
  const std::vector<Vec3> x0 = membranePositions(sim.scene(), *mp);
  sim.run(50);
  EXPECT_EQ(membranePositions(sim.scene(), *mp), x0);
  for (Index b : mesh.bonds) {
    EXPECT_EQ(B.fn[b], 0.0);
    EXPECT_EQ(B.fsx[b] * B.fsx[b] + B.fsy[b] * B.fsy[b] + B.fsz[b] * B.fsz[b], 0.0);
  }
  const MembraneDiagnostics d = membraneDiagnostics(sim, *mp);
  EXPECT_EQ(d.hoopStrain, 0.0);
  EXPECT_EQ(d.diagonalStrain, 0.0);
  // bad options add nothing
  MembraneOptions bad = mo;
  bad.sphereRadius = 0;
  EXPECT_THROW(installMembrane(sim, bad), Error);
  EXPECT_EQ(sim.scene().particles.size(), n0 + ref.size());
}

namespace {

/// ~140 rigid spheres in a cylinder R = 1.8 mm (as test_membrane.cpp), curves to `maxStrain`.
Experiment membraneBundle(double maxStrain, int rowsOut) {
  Experiment e;
  e.test = TestKind::Triaxial;
  e.specimen.shape = SpecimenShape::Cylinder;
  e.specimen.radius = 1.8e-3;
  e.specimen.confiningStress = 2e4;
  e.specimen.lateralBoundary = LateralBoundary::FlexibleMembrane;
  e.density = 2650;
  e.axialStrainRate = 10.0;
  e.movingPlaten = MovingPlaten::Both;
  const double rmax = 0.3e-3, d = 2.0 * rmax, dz = d * std::sqrt(2.0 / 3.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ur(0.9, 1.0);
  Scan s;
  s.file = "scan_000.csv";
  std::int64_t id = 0;
  double ztop = 0;
  for (int layer = 0; layer < 7; ++layer) {
    const double z = rmax + layer * dz;
    const Vec3 shift = (layer % 2) ? Vec3(0.5 * d, 0.5 * d / std::sqrt(3.0), 0) : Vec3::Zero();
    for (int i = -6; i <= 6; ++i)
      for (int j = -6; j <= 6; ++j) {
        Vec3 p = i * Vec3(d, 0, 0) + j * Vec3(0.5 * d, 0.5 * std::sqrt(3.0) * d, 0) + shift;
        if (std::hypot(p.x(), p.y()) + rmax > e.specimen.radius) continue;
        s.ids.push_back(id++);
        s.positions.emplace_back(p.x(), p.y(), z);
        s.radii.push_back(rmax * ur(rng));
        ztop = std::max(ztop, z + rmax);
      }
  }
  e.specimen.height = ztop;
  e.scans.push_back(s);
  Scan last;
  last.file = "scan_001.csv";
  last.axialStrain = maxStrain;
  e.scans.push_back(last);
  e.curves = Table({"axial_strain", "deviator_stress"});
  for (int k = 1; k <= rowsOut; ++k) e.curves.addRow({maxStrain * k / rowsOut, 0.0});
  return e;
}

Model membraneModel() {
  Model m;
  m.set("contact.normal_stiffness", 1e5);
  m.set("contact.friction", 0.5);
  m.set("time.density_scaling", 100.0);
  m.set("membrane.sphere_radius", 0.12e-3);
  m.set("membrane.bond_kn", 100.0);
  m.set("membrane.bond_ks", 100.0);
  m.set("membrane.grain_kn", 1e4);
  m.set("membrane.grain_ks", 4e3);
  return m;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

}  // namespace

TEST(MembraneInstall, StoppedAndResumedAroundTheInstallationIsBitwiseUninterrupted) {
  const Experiment e = membraneBundle(0.01, 4);
  const Model m = membraneModel();
  const std::size_t grains = e.scans[0].size();
  RunOptions o;
  o.stress = false;
  o.maxSteps = 200000;
  const SimulationResult ref = runExperiment(e, m, o);
  ASSERT_TRUE(ref.completed);
  ASSERT_GT(ref.particles, grains) << "the membrane was installed";
  ASSERT_EQ(ref.curves.rows(), 4u);
  const Index loading = static_cast<Index>(0.01 / (ref.appliedStrainRate * ref.timestep));
  // stop several times: in the rigid consolidation, after the installation (membrane spheres in the
  // checkpoint: the resume replays the installation), and in the axial loading
  const fs::path d = tempDir("resume");
  RunOptions c = o;
  c.checkpointPath = (d / "checkpoint.h5").string();
  c.checkpointEvery = 0;
  std::vector<Index> stops = {ref.steps / 10, (ref.steps - loading) / 2, (ref.steps - loading) * 9 / 10,
                              ref.steps - loading / 2};
  bool sawInstalled = false, sawConsolidating = false, sawInstalledConsolidating = false;
  SimulationResult last;
  for (std::size_t k = 0; k <= stops.size(); ++k) {
    c.maxSteps = k < stops.size() ? stops[k] : -1;
    c.resume = k > 0;
    last = runExperiment(e, m, c);
    if (k < stops.size()) {
      ASSERT_FALSE(last.completed);
      const CheckpointInfo info = readCheckpointInfo(c.checkpointPath);
      ASSERT_EQ(info.step, stops[k]);
      const StateBlock b = readCheckpointBlocks(c.checkpointPath).at("scenario");
      const std::int64_t phase = b.integer("phase"), stage = b.integer("membrane_stage");
      std::printf("[membrane-install] stop at step %lld: phase %lld, membrane stage %lld, %zu particles\n",
                  static_cast<long long>(stops[k]), static_cast<long long>(phase), static_cast<long long>(stage), info.particles);
      EXPECT_EQ(info.particles > grains, stage > 0);
      EXPECT_EQ(b.has("membrane_install"), stage > 0);
      if (info.particles > grains) sawInstalled = true;
      else sawConsolidating = true;
      if (stage > 0 && phase == 0) sawInstalledConsolidating = true;
    }
    if (k > 0) {
      EXPECT_EQ(last.resumedFromStep, stops[k - 1]);
    }
  }
  EXPECT_TRUE(sawInstalled) << "no stop after the membrane installation";
  EXPECT_TRUE(sawConsolidating) << "no stop before the membrane installation";
  EXPECT_TRUE(sawInstalledConsolidating) << "no stop between the installation and the axial loading";
  ASSERT_TRUE(last.completed);
  EXPECT_EQ(last.steps, ref.steps);
  EXPECT_EQ(last.particles, ref.particles);
  ASSERT_EQ(last.curves.columns(), ref.curves.columns());
  for (std::size_t col = 0; col < ref.curves.cols(); ++col)
    EXPECT_TRUE(sameBits(ref.curves.col(col), last.curves.col(col))) << ref.curves.columns()[col];
  ASSERT_EQ(last.scans.size(), ref.scans.size());
  for (std::size_t g = 0; g < ref.scans.back().size(); ++g)
    EXPECT_EQ(std::memcmp(ref.scans.back().positions[g].data(), last.scans.back().positions[g].data(), 3 * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&ref.timestep, &last.timestep, sizeof(double)), 0);
  fs::remove_all(d);
}
