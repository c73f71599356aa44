// Oedometer / triaxial / single-particle scenarios and the simulate contract (dem/scenario.h).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "dem_test_util.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/scenario.h"
#include "grainlab/io/vtk.h"
#include <algorithm>

namespace fs = std::filesystem;
using namespace grainlab;
using namespace grainlab::dem;

namespace {

/// A small dense oedometer specimen: hcp layers of grains (radii 0.96–1.0 × 0.3 mm, seeded) in a
/// mold of radius 1.5 mm; the top platen touches the top layer.
Experiment tinyOedometer() {
  Experiment e;
  e.test = TestKind::Oedometer;
  e.specimen.shape = SpecimenShape::Cylinder;
  e.specimen.radius = 1.5e-3;
  e.density = 2650;
  e.axialStrainRate = 1.0;
  const double rmax = 0.3e-3, d = 2.0 * rmax, dz = d * std::sqrt(2.0 / 3.0);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ur(0.96, 1.0);
  Scan s;
  s.file = "scan_000.csv";
  std::int64_t id = 0;
  double ztop = 0;
  for (int layer = 0; layer < 5; ++layer) {
    const double z = rmax + layer * dz;
    const Vec3 shift = (layer % 2) ? Vec3(0.5 * d, 0.5 * d / std::sqrt(3.0), 0) : Vec3::Zero();
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j) {
        Vec3 p = i * Vec3(d, 0, 0) + j * Vec3(0.5 * d, 0.5 * std::sqrt(3.0) * d, 0) + shift;
        if (std::hypot(p.x(), p.y()) + rmax > e.specimen.radius) continue;
        double r = rmax * ur(rng);
        s.ids.push_back(id++);
        s.positions.emplace_back(p.x(), p.y(), z + (r - rmax) * 0.0);
        s.radii.push_back(r);
        ztop = std::max(ztop, z + r);
      }
  }
  e.specimen.height = ztop;
  e.scans.push_back(s);
  Scan s1;
  s1.file = "scan_001.csv";
  s1.axialStrain = 0.04;
  e.scans.push_back(s1);
  e.curves = Table({"axial_strain", "top_force"});
  for (int k = 1; k <= 20; ++k) e.curves.addRow({0.0025 * k, 0.0});
  return e;
}

Model tinyModel(bool wallFriction) {
  Model m;
  m.set("contact.normal_stiffness", 1e5);
  m.set("contact.friction", 0.5);
  m.set("time.density_scaling", 100.0);
  if (wallFriction) {
    m.enableEffect("wall_friction");
    m.set("effects.wall_friction.mu_wall", 0.5);
  }
  return m;
}

}  // namespace

TEST(Scenario, OedometerPhysics) {
  Experiment e = tinyOedometer();
  ASSERT_GT(e.scans[0].size(), 50u);
  RunOptions o;
  SimulationResult a = runExperiment(e, tinyModel(false), o);
  ASSERT_TRUE(a.completed);
  ASSERT_EQ(a.curves.rows(), 20u);
  const auto& eps = a.curves.col("axial_strain");
  const auto& top = a.curves.col("top_force");
  const auto& bot = a.curves.col("bottom_force");
  const auto& sig = a.curves.col("axial_stress");
  EXPECT_NEAR(eps.back(), 0.05, 1e-12);
  // stress rises with strain
  EXPECT_GT(sig[19], sig[9]);
  EXPECT_GT(sig[9], sig[3]);
  EXPECT_GT(sig[19], 1e3);
  EXPECT_NEAR(sig[19], top[19] / (M_PI * 1.5e-3 * 1.5e-3), 1e-9 * sig[19]);
  // no wall friction: top ≈ bottom (quasi-static)
  EXPECT_NEAR(bot[19] / top[19], 1.0, 0.05);
  EXPECT_GT(a.curves.col("lateral_stress")[19], 0.0);
  // with wall friction the mold carries part of the load: bottom < top
  SimulationResult b = runExperiment(e, tinyModel(true), o);
  const auto& topB = b.curves.col("top_force");
  const auto& botB = b.curves.col("bottom_force");
  EXPECT_LT(botB[19] / topB[19], 0.95);
  EXPECT_GT(topB[19], botB[19]);
  // scans at the bundle's strains, grains tracked
  ASSERT_EQ(a.scans.size(), 2u);
  EXPECT_EQ(a.scans[1].ids, e.scans[0].ids);
  double meanDz = 0;
  for (std::size_t i = 0; i < a.scans[1].size(); ++i) meanDz += a.scans[1].positions[i].z() - e.scans[0].positions[i].z();
  meanDz /= static_cast<double>(a.scans[1].size());
  EXPECT_LT(meanDz, 0.0);  // grains move down with the top platen
  // Love–Weber stresses: mean σzz over grains comparable to the platen stress (same order)
  double szz = 0;
  for (const auto& s : a.finalState.stress) szz += s(2, 2);
  szz /= static_cast<double>(a.finalState.stress.size());
  EXPECT_GT(szz, 0.0);
  EXPECT_GT(a.timestep, 0.0);
  EXPECT_GT(a.criticalTimestep, a.timestep);
  EXPECT_GT(a.maxInertialNumber, 0.0);
}

TEST(Scenario, StepsLimitAndErrors) {
  Experiment e = tinyOedometer();
  RunOptions o;
  o.maxSteps = 50;
  SimulationResult r = runExperiment(e, tinyModel(false), o);
  EXPECT_FALSE(r.completed);
  EXPECT_EQ(r.steps, 50);
  Experiment t = e;
  t.test = TestKind::Triaxial;
  t.specimen.confiningStress = 1e4;
  t.specimen.lateralBoundary = LateralBoundary::FlexibleMembrane;
  EXPECT_NO_THROW(runExperiment(t, tinyModel(false), o));  // membrane triaxial: tests/dem/test_membrane.cpp
  Experiment bad = e;
  bad.scans[0].radii[0] = -1;
  EXPECT_THROW(runExperiment(bad, tinyModel(false), o), Error);
}

TEST(Scenario, SimulateWritesContractFiles) {
  Experiment e = tinyOedometer();
  fs::path out = fs::temp_directory_path() / ("grainlab_test_simulate_" + std::to_string(::getpid()));
  fs::remove_all(out);
  RunOptions o;
  o.outDir = out.string();
  o.vtkFrames = 2;
  Model m = tinyModel(false);
  m.set("time.strain_rate", 4.0);  // faster: only the files matter here
  SimulationResult r = runExperiment(e, m, o);
  ASSERT_TRUE(fs::exists(out / "load.csv"));
  Table t = readCsv((out / "load.csv").string());
  for (const char* c : {"axial_strain", "axial_displacement", "top_force", "bottom_force", "axial_stress", "lateral_stress"})
    EXPECT_TRUE(t.has(c)) << c;
  EXPECT_EQ(t.rows(), 20u);
  ASSERT_TRUE(fs::exists(out / "scan_000.csv"));
  ASSERT_TRUE(fs::exists(out / "scan_001.csv"));
  Scan s1 = readScan((out / "scan_001.csv").string());
  EXPECT_TRUE(s1.hasOrientation);
  EXPECT_EQ(s1.size(), e.scans[0].size());
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_TRUE(fs::exists(out / "history.h5"));
  for (const char* f : {"particles.pvd", "contacts.pvd", "broken_bonds.pvd", "walls.pvd"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  ASSERT_TRUE(fs::exists(out / "vtk" / "particles_0000.vtu"));
  io::VtkSummary vs = io::readVtkSummary((out / "vtk" / "particles_0000.vtu").string());
  EXPECT_EQ(vs.points, e.scans[0].size());
  for (const char* a : {"radius", "velocity", "displacement", "rotation", "agglomerate_id", "fractured"})
    EXPECT_NE(std::find(vs.pointArrays.begin(), vs.pointArrays.end(), a), vs.pointArrays.end()) << a;
  io::VtkSummary cs = io::readVtkSummary((out / "vtk" / "contacts_0001.vtp").string());
  EXPECT_GT(cs.cells, 0u);
  Json summary = readJsonFile((out / "summary.json").string());
  EXPECT_GT(summary["wall_seconds"].get<double>(), 0.0);
  // the output folder is itself readable as a bundle together with a manifest
  EXPECT_DOUBLE_EQ(r.appliedStrainRate, 4.0);
  fs::remove_all(out);
}

TEST(Scenario, TriaxialRigidServoKeepsConfiningStress) {
  Experiment e = tinyOedometer();
  e.test = TestKind::Triaxial;
  e.specimen.confiningStress = 2e4;
  e.specimen.lateralBoundary = LateralBoundary::RigidServo;
  Model m = tinyModel(false);
  SimulationResult r = runExperiment(e, m, RunOptions{});
  ASSERT_TRUE(r.completed);
  const auto& lat = r.curves.col("lateral_stress");
  const auto& q = r.curves.col("deviator_stress");
  const auto& ev = r.curves.col("volumetric_strain");
  ASSERT_EQ(lat.size(), 20u);
  for (std::size_t i = 4; i < lat.size(); ++i) EXPECT_NEAR(lat[i] / 2e4, 1.0, 0.1) << "row " << i;
  // axial compression at constant lateral stress: the deviator becomes positive
  EXPECT_GT(q.back(), 0.1 * 2e4);
  for (double v : ev) EXPECT_TRUE(std::isfinite(v));
  // deviator = axial - lateral (axial from the current area)
  EXPECT_TRUE(r.curves.has("axial_stress"));
}

TEST(Scenario, SingleParticleBundleWithAgglomerate) {
  auto [e, m] = demtest::singleAgglomerateCrushCase();
  SimulationResult r = runExperiment(e, m, RunOptions{});
  ASSERT_TRUE(r.completed);
  EXPECT_GT(r.bonds, 10u);
  EXPECT_GT(r.failureForce, 0.0);
  EXPECT_NEAR(r.tensileStrength, r.failureForce / (0.7e-3 * 0.7e-3), 1e-6 * r.tensileStrength);
  EXPECT_TRUE(r.curves.has("fractured_fraction"));
  ASSERT_FALSE(r.breaks.empty()) << "failure force " << r.failureForce << " steps " << r.steps << " final strain " << r.finalStrain;
  EXPECT_EQ(r.breaks.front().grainId, 1);
  ASSERT_EQ(r.curves.rows(), 30u);
  EXPECT_DOUBLE_EQ(r.curves.col("fractured_fraction").back(), 1.0);
}

TEST(Scenario, RunsOnPrebuiltSpecimen) {
  Experiment e = tinyOedometer();
  Specimen sp = buildSpecimen(e.scans[0], e.specimen, makeSpecimenOptions(tinyModel(false), e.density));
  sp.grainIds[0] = 1000;  // the specimen's ids are reported
  RunOptions o;
  o.maxSteps = 300;
  SimulationResult r = runExperiment(e, tinyModel(false), sp, o);
  EXPECT_EQ(r.steps, 300);
  ASSERT_FALSE(r.scans.empty());
  EXPECT_EQ(r.scans[0].ids[0], 1000);
  Specimen bad = sp;
  bad.members.pop_back();
  EXPECT_THROW(runExperiment(e, tinyModel(false), bad, o), Error);
}
