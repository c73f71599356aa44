// Tests of the grainlab-experiment/1 reader/writer (dem/experiment.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/dem/experiment.h"

namespace fs = std::filesystem;
using namespace grainlab;
using namespace grainlab::dem;

namespace {

fs::path tempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("grainlab_test_experiment_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void writeText(const fs::path& p, const std::string& s) {
  std::ofstream o(p);
  o << s;
}

Experiment smallBundle() {
  Experiment e;
  e.test = TestKind::Oedometer;
  e.description = "tiny";
  e.specimen.shape = SpecimenShape::Cylinder;
  e.specimen.radius = 1e-3;
  e.specimen.height = 2e-3;
  e.density = 2650;
  e.axialStrainRate = 1.0;
  e.curves = Table({"axial_strain", "top_force", "bottom_force"});
  e.curves.addRow({0.0, 0.0, 0.0});
  e.curves.addRow({0.01, 1.0, 0.8});
  Scan s0;
  s0.file = "scan_000.csv";
  s0.ids = {3, 7};
  s0.positions = {Vec3(0, 0, 5e-4), Vec3(0, 0, 1.5e-3)};
  s0.radii = {4e-4, 4e-4};
  Scan s1 = s0;
  s1.file = "scan_001.csv";
  s1.axialStrain = 0.01;
  s1.hasOrientation = true;
  s1.orientations = {Quat::Identity(), Quat(Eigen::AngleAxisd(0.1, Vec3::UnitZ()))};
  s1.hasFractured = true;
  s1.fractured = {0, 1};
  e.scans = {s0, s1};
  return e;
}

/// Writes a valid bundle, then lets `mutate` edit its manifest JSON and files before reading.
template <typename F>
ErrorKind readMutated(const std::string& name, F mutate, std::string* message = nullptr) {
  fs::path d = tempDir(name);
  writeExperiment(d.string(), smallBundle());
  Json j = readJsonFile((d / "experiment.json").string());
  mutate(j, d);
  writeJsonAtomic((d / "experiment.json").string(), j);
  try {
    readExperiment(d.string());
  } catch (const Error& err) {
    if (message) *message = err.what();
    fs::remove_all(d);
    return err.kind();
  }
  fs::remove_all(d);
  return ErrorKind::Internal;  // means: no error thrown
}

}  // namespace

TEST(Experiment, ReadsPublicBundle) {
  const std::string dir = std::string(GRAINLAB_SHARED_DIR) + "/experiments/P1_wall_friction_public";
  if (!fs::exists(dir + "/experiment.json")) GTEST_SKIP() << "shared bundle " << dir << " not present";
  Experiment e = readExperiment(dir);
  EXPECT_EQ(e.test, TestKind::Oedometer);
  EXPECT_EQ(e.specimen.shape, SpecimenShape::Cylinder);
  EXPECT_DOUBLE_EQ(e.specimen.radius, 0.00216);
  EXPECT_NEAR(e.specimen.height, 0.00519309189051976, 1e-15);
  EXPECT_DOUBLE_EQ(e.density, 2650.0);
  EXPECT_EQ(e.movingPlaten, MovingPlaten::Top);
  ASSERT_EQ(e.scans.size(), 5u);
  EXPECT_EQ(e.scans[0].size(), 200u);
  EXPECT_TRUE(e.scans[0].hasOrientation);
  EXPECT_NEAR(e.scans[4].axialStrain, 0.08, 1e-6);
  EXPECT_EQ(e.curves.rows(), 161u);
  EXPECT_TRUE(e.curves.has("top_force"));
  EXPECT_TRUE(e.curves.has("bottom_force"));
  // every grain of scan_000 lies inside the mold
  for (std::size_t i = 0; i < e.scans[0].size(); ++i) {
    const Vec3& p = e.scans[0].positions[i];
    EXPECT_LE(std::hypot(p.x(), p.y()) + e.scans[0].radii[i], e.specimen.radius * 1.01);
  }
  // load-only-first-scan option
  ExperimentReadOptions o;
  o.loadLaterScans = false;
  Experiment e2 = readExperiment(dir, o);
  EXPECT_EQ(e2.scans[0].size(), 200u);
  EXPECT_EQ(e2.scans[1].size(), 0u);
}

TEST(Experiment, WriteReadRoundTrip) {
  fs::path d = tempDir("roundtrip");
  Experiment e = smallBundle();
  writeExperiment(d.string(), e);
  Experiment r = readExperiment(d.string());
  EXPECT_EQ(r.test, e.test);
  EXPECT_EQ(r.description, "tiny");
  EXPECT_DOUBLE_EQ(r.specimen.radius, 1e-3);
  ASSERT_EQ(r.scans.size(), 2u);
  EXPECT_EQ(r.scans[1].ids, (std::vector<std::int64_t>{3, 7}));
  EXPECT_TRUE(r.scans[1].hasFractured);
  EXPECT_EQ(r.scans[1].fractured[1], 1);
  EXPECT_NEAR(r.scans[1].orientations[1].angularDistance(e.scans[1].orientations[1]), 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.curves.at(1, "bottom_force"), 0.8);
  // triaxial box bundle
  Experiment t = smallBundle();
  t.test = TestKind::Triaxial;
  t.specimen.shape = SpecimenShape::Box;
  t.specimen.boxMin = Vec3(-1e-3, -1e-3, 0);
  t.specimen.boxMax = Vec3(1e-3, 1e-3, 2e-3);
  t.specimen.confiningStress = 1e5;
  t.specimen.lateralBoundary = LateralBoundary::FlexibleMembrane;
  fs::path d2 = tempDir("roundtrip_tx");
  writeExperiment(d2.string(), t);
  Experiment rt = readExperiment(d2.string());
  EXPECT_EQ(rt.specimen.shape, SpecimenShape::Box);
  EXPECT_DOUBLE_EQ(rt.specimen.confiningStress, 1e5);
  EXPECT_EQ(rt.specimen.lateralBoundary, LateralBoundary::FlexibleMembrane);
  EXPECT_NEAR(rt.specimen.area(), 4e-6, 1e-18);
  fs::remove_all(d);
  fs::remove_all(d2);
}

TEST(Experiment, BadManifests) {
  std::string msg;
  EXPECT_EQ(readMutated("nofmt", [](Json& j, const fs::path&) { j.erase("format"); }, &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("format"), std::string::npos);
  EXPECT_EQ(readMutated("badfmt", [](Json& j, const fs::path&) { j["format"] = "grainlab-experiment/2"; }), ErrorKind::Format);
  EXPECT_EQ(readMutated("badtest", [](Json& j, const fs::path&) { j["test"] = "shear_box"; }, &msg), ErrorKind::Value);
  EXPECT_NE(msg.find("shear_box"), std::string::npos);
  EXPECT_EQ(readMutated("noradius", [](Json& j, const fs::path&) { j["specimen"].erase("radius"); }, &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("specimen.radius"), std::string::npos);
  EXPECT_EQ(readMutated("negradius", [](Json& j, const fs::path&) { j["specimen"]["radius"] = -1.0; }), ErrorKind::Value);
  EXPECT_EQ(readMutated("strradius", [](Json& j, const fs::path&) { j["specimen"]["radius"] = "big"; }), ErrorKind::Format);
  EXPECT_EQ(readMutated("shape", [](Json& j, const fs::path&) { j["specimen"]["shape"] = "sphere"; }), ErrorKind::Value);
  EXPECT_EQ(readMutated("density", [](Json& j, const fs::path&) { j["grain_material"]["density"] = 0.0; }), ErrorKind::Value);
  EXPECT_EQ(readMutated("rate", [](Json& j, const fs::path&) { j["loading"].erase("axial_strain_rate"); }), ErrorKind::Format);
  EXPECT_EQ(readMutated("platen", [](Json& j, const fs::path&) { j["loading"]["moving_platen"] = "bottom"; }), ErrorKind::Value);
  EXPECT_EQ(readMutated("dotdot", [](Json& j, const fs::path&) { j["curves"] = "../load.csv"; }, &msg), ErrorKind::Format);
  EXPECT_NE(msg.find(".."), std::string::npos);
  EXPECT_EQ(readMutated("abs", [](Json& j, const fs::path&) { j["scans"][1]["file"] = "/etc/passwd"; }, &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("absolute"), std::string::npos);
  EXPECT_EQ(readMutated("nested_dotdot", [](Json& j, const fs::path&) { j["scans"][1]["file"] = "a/../../x.csv"; }), ErrorKind::Format);
  EXPECT_EQ(readMutated("missingscan", [](Json& j, const fs::path&) { j["scans"][1]["file"] = "scan_009.csv"; }), ErrorKind::Io);
  EXPECT_EQ(readMutated("noscans", [](Json& j, const fs::path&) { j["scans"] = Json::array(); }), ErrorKind::Format);
  EXPECT_EQ(readMutated("strain0", [](Json& j, const fs::path&) { j["scans"][0]["axial_strain"] = 0.01; }), ErrorKind::Value);
  EXPECT_EQ(readMutated("decreasing", [](Json& j, const fs::path&) { j["scans"][1]["axial_strain"] = -0.01; }), ErrorKind::Value);
  EXPECT_EQ(readMutated("triax_noconf", [](Json& j, const fs::path&) { j["test"] = "triaxial"; }, &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("confining_stress"), std::string::npos);
  EXPECT_EQ(readMutated("nomanifest", [](Json&, const fs::path& d) { fs::remove(d / "load.csv"); }), ErrorKind::Io);
}

TEST(Experiment, BadTables) {
  std::string msg;
  EXPECT_EQ(readMutated("nan", [](Json&, const fs::path& d) {
              writeText(d / "load.csv", "axial_strain,top_force\n0,0\n0.01,nan\n");
            }, &msg), ErrorKind::Value);
  EXPECT_EQ(readMutated("nostrain", [](Json&, const fs::path& d) {
              writeText(d / "load.csv", "axial_displacement,top_force\n0,0\n");
            }, &msg), ErrorKind::Format);
  EXPECT_NE(msg.find("axial_strain"), std::string::npos);
  EXPECT_EQ(readMutated("negr", [](Json&, const fs::path& d) {
              writeText(d / "scan_000.csv", "id,x,y,z,radius\n0,0,0,0,-1e-4\n1,0,0,1e-3,1e-4\n");
            }, &msg), ErrorKind::Value);
  EXPECT_NE(msg.find("radius"), std::string::npos);
  EXPECT_EQ(readMutated("dupid", [](Json&, const fs::path& d) {
              writeText(d / "scan_000.csv", "id,x,y,z,radius\n0,0,0,0,1e-4\n0,0,0,1e-3,1e-4\n");
            }, &msg), ErrorKind::Value);
  EXPECT_NE(msg.find("duplicate"), std::string::npos);
  EXPECT_EQ(readMutated("noradiuscol", [](Json&, const fs::path& d) {
              writeText(d / "scan_000.csv", "id,x,y,z\n0,0,0,0\n");
            }), ErrorKind::Format);
  EXPECT_EQ(readMutated("fracid", [](Json&, const fs::path& d) {
              writeText(d / "scan_000.csv", "id,x,y,z,radius\n0.5,0,0,0,1e-4\n");
            }), ErrorKind::Value);
  EXPECT_EQ(readMutated("badquat", [](Json&, const fs::path& d) {
              writeText(d / "scan_001.csv", "id,x,y,z,radius,qw,qx,qy,qz\n3,0,0,0,1e-4,2,0,0,0\n");
            }, &msg), ErrorKind::Value);
  EXPECT_NE(msg.find("quaternion"), std::string::npos);
  EXPECT_EQ(readMutated("partialquat", [](Json&, const fs::path& d) {
              writeText(d / "scan_001.csv", "id,x,y,z,radius,qw\n3,0,0,0,1e-4,1\n");
            }), ErrorKind::Format);
  EXPECT_EQ(readMutated("badfrac", [](Json&, const fs::path& d) {
              writeText(d / "scan_001.csv", "id,x,y,z,radius,fractured\n3,0,0,0,1e-4,2\n");
            }), ErrorKind::Value);
  EXPECT_EQ(readMutated("ragged", [](Json&, const fs::path& d) {
              writeText(d / "scan_000.csv", "id,x,y,z,radius\n0,0,0,0\n");
            }), ErrorKind::Format);
  EXPECT_EQ(readMutated("emptyscan", [](Json&, const fs::path& d) {
              writeText(d / "scan_000.csv", "id,x,y,z,radius\n");
            }), ErrorKind::Format);
  EXPECT_EQ(readMutated("json", [](Json&, const fs::path& d) {
              writeText(d / "experiment.json.tmp", "x");  // harmless
            }), ErrorKind::Internal);  // still valid: no error thrown
  // syntax error in the manifest
  fs::path d = tempDir("syntax");
  writeExperiment(d.string(), smallBundle());
  writeText(d / "experiment.json", "{ \"format\": ");
  EXPECT_THROW(readExperiment(d.string()), Error);
  try { readExperiment(d.string()); } catch (const Error& e) { EXPECT_EQ(e.kind(), ErrorKind::Format); }
  fs::remove_all(d);
  EXPECT_THROW(readExperiment("/nonexistent/bundle"), Error);
}

TEST(Experiment, WriterRefusesInvalid) {
  Experiment e = smallBundle();
  e.scans[0].radii[0] = 0;
  fs::path d = tempDir("refuse");
  fs::remove_all(d);
  EXPECT_THROW(writeExperiment(d.string(), e), Error);
  EXPECT_FALSE(fs::exists(d / "experiment.json"));
  Experiment e2 = smallBundle();
  e2.scans[1].file = "../escape.csv";
  EXPECT_THROW(writeExperiment(d.string(), e2), Error);
  fs::remove_all(d);
}

TEST(Experiment, LaterScansOptionalForSimulation) {
  fs::path d = tempDir("later");
  writeExperiment(d.string(), smallBundle());
  fs::remove(d / "scan_001.csv");
  EXPECT_THROW(readExperiment(d.string()), Error);
  ExperimentReadOptions o;
  o.loadLaterScans = false;
  EXPECT_THROW(readExperiment(d.string(), o), Error);
  o.requireLaterScans = false;
  Experiment e = readExperiment(d.string(), o);
  EXPECT_EQ(e.scans.size(), 2u);
  EXPECT_DOUBLE_EQ(e.scans[1].axialStrain, 0.01);
  fs::remove_all(d);
}
