// Checkpoint / restart (dem/checkpoint.h, docs/checkpoint.md): save at step k, restore into a fresh
// Simulation, step both on and compare the complete state bitwise; runExperiment stopped / interrupted
// and resumed ends bitwise identical to an uninterrupted run; mismatched inputs are refused.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <random>

#include "dem_test_util.h"
#include "grainlab/core/atomic_file.h"
#include "grainlab/core/json.h"
#include "grainlab/dem/checkpoint.h"
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/scenario.h"
#include "grainlab/io/hdf5.h"

namespace fs = std::filesystem;
using namespace demtest;

namespace {

fs::path tempDir(const std::string& tag) {
  fs::path d = fs::temp_directory_path() / ("grainlab_ckpt_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// A custom stage with state carried across steps (Stage::saveState / restoreState): it integrates the
/// lid force over time and pushes particle 0 sideways with a force proportional to it, so a restore that
/// lost its state would change the trajectory.
class ImpulseStage final : public Stage {
 public:
  const char* name() const override { return "impulse"; }
  void run(Simulation& sim) override {
    mImpulse += sim.wallForces().back().normalForce * sim.timestep();
    sim.scene().particles.fx[0] += 50.0 * mImpulse;
  }
  std::vector<double> saveState() const override { return {mImpulse}; }
  void restoreState(const std::vector<double>& s) override { mImpulse = s.at(0); }

 private:
  double mImpulse = 0;
};

/// 64 spheres in a box (random radii and velocities, seeded), pairs bonded along x (parallel bonds, every
/// third one a contact bond, weak enough to break), a servo lid pushing down, gravity, rolling resistance,
/// and a custom stage with state.
std::unique_ptr<Simulation> makeBondedBox(bool hertz, int threads, bool rolling = true) {
  Scene s;
  const double r = 1e-3, pitch = 2.02e-3, L = 4 * pitch;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (int c = 0; c < 4; ++c)
    for (int b = 0; b < 4; ++b)
      for (int a = 0; a < 4; ++a) {
        SphereSpec p = sphere(Vec3((a + 0.5) * pitch, (b + 0.5) * pitch, (c + 0.5) * pitch), r * (0.97 + 0.03 * u(rng)), 2650,
                              0.05 * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5),
                              20.0 * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
        s.addSphere(p);
      }
  int nb = 0;
  for (int k = 0; k < 64; k += 2) {
    BondSpec bs;
    bs.i = k;
    bs.j = k + 1;
    bs.agglomerate = k / 8;
    if (nb++ % 3 == 2) {
      bs.kind = BondKind::Contact;
      bs.kn = 2e4;
      bs.ks = 1e4;
      bs.tensileStrength = 0.02;  // N
      bs.shearStrength = 0.02;
    } else {
      bs.kind = BondKind::Parallel;
      bs.kn = 5e9;  // Pa/m
      bs.ks = 2e9;
      bs.tensileStrength = 1.2e4;  // Pa
      bs.shearStrength = 1.2e4;
    }
    s.addBond(bs);
  }
  s.addWall(Wall::plane("x0", {0, 0, 0}, {1, 0, 0}, WallRole::Side));
  s.addWall(Wall::plane("x1", {L, 0, 0}, {-1, 0, 0}, WallRole::Side));
  s.addWall(Wall::cylinder("mold", {0.5 * L, 0.5 * L, 0}, {0, 0, 1}, 0.75 * L, 0, 2 * L, WallRole::Side));
  s.addWall(Wall::plane("floor", {0, 0, 0}, {0, 0, 1}, WallRole::Platen));
  Wall lid = Wall::plane("lid", {0, 0, L + 0.2e-3}, {0, 0, -1}, WallRole::Platen);
  lid.servo.enabled = true;
  lid.servo.targetStress = 3e3;
  lid.servo.area = L * L;
  lid.servo.maxVelocity = 0.2;
  s.addWall(lid);
  SimulationOptions o;
  o.threads = threads;
  o.localDamping = 0.1;
  o.checkInterval = 50;
  auto law = hertz ? hertzLaw(5e7, 0.3, 0.4, 0.1) : linearLaw(1e5, 4e4, 0.4, 0.1);
  auto sim = std::make_unique<Simulation>(std::move(s), std::move(law), o);
  sim->addEffect(gravityEffect(9.81));
  ParamSet p = Registry::instance().defaults(PluginKind::Effect, "rolling_resistance");
  p.set("mu_roll", 0.05);
  p.set("k_roll", 0.5);
  if (rolling) sim->addEffect(Registry::instance().makeEffect("rolling_resistance", p));
  sim->insertStage("integrate", std::make_unique<ImpulseStage>());
  return sim;
}

void saveRestoreRun(bool hertz, int threads) {
  const fs::path dir = tempDir(std::string(hertz ? "hertz" : "linear") + std::to_string(threads));
  const std::string file = (dir / "checkpoint.h5").string();
  // k: bonds have broken before and break after it (linear: breaks from step ~550 to ~1300; hertz: ~300 to
  // ~600); with threads fewer steps and no break requirement (OpenMP barriers spin: 20x slower on a
  // loaded machine unless OMP_WAIT_POLICY=passive)
  const Index k = threads > 1 ? 300 : (hertz ? 400 : 700), m = threads > 1 ? 500 : (hertz ? 1200 : 1800);
  auto a = makeBondedBox(hertz, threads);
  a->run(k);
  const std::size_t breaksAtK = a->bondBreaks().size();
  StateBlock extra;
  extra.set("answer", 42.5);
  extra.setInts("list", {1, -2, 3});
  extra.setText("note", "hello, checkpoint");
  Table t({"a", "b"});
  t.addRow({1.0, 0.1});
  extra.setTable("tab", t);
  writeCheckpoint(file, *a, {{"case", hertz ? "hertz" : "linear"}}, {{"extra", extra}});
  ASSERT_TRUE(fs::exists(file));
  const CheckpointInfo info = readCheckpointInfo(file);
  EXPECT_EQ(info.format, kCheckpointFormat);
  EXPECT_EQ(info.step, k);
  EXPECT_EQ(info.threads, threads);
  EXPECT_EQ(info.particles, 64u);
  EXPECT_EQ(info.inputs.at("case"), hertz ? "hertz" : "linear");
  EXPECT_NO_THROW(requireMatchingInputs(info, {{"case", hertz ? "hertz" : "linear"}}));
  EXPECT_THROW(requireMatchingInputs(info, {{"case", "other"}}), Error);

  auto b = makeBondedBox(hertz, threads);  // a fresh simulation built the same way
  auto blocks = restoreCheckpoint(file, *b);
  EXPECT_EQ(compareState(*a, *b), "") << "restored state differs";
  EXPECT_EQ(hashState(*a), hashState(*b));
  ASSERT_EQ(blocks.count("extra"), 1u);
  EXPECT_EQ(blocks.at("extra").real("answer"), 42.5);
  EXPECT_EQ(blocks.at("extra").ints("list"), (std::vector<std::int64_t>{1, -2, 3}));
  EXPECT_EQ(blocks.at("extra").text("note"), "hello, checkpoint");
  EXPECT_EQ(blocks.at("extra").table("tab").col("b"), std::vector<double>{0.1});
  EXPECT_THROW(blocks.at("extra").real("missing"), Error);

  a->run(m - k);
  b->run(m - k);
  EXPECT_EQ(b->stepCount(), m);
  EXPECT_EQ(compareState(*a, *b), "") << "continued runs diverged";
  // the run exercised what the checkpoint must carry: contacts with history, breaks, servo motion, rebuilds
  EXPECT_GT(a->contactCount(), 5);
  EXPECT_GT(a->pairContactCount(), 2);
  if (threads == 1) {
    EXPECT_GT(a->bondBreaks().size(), breaksAtK) << "no bond broke after the checkpoint (weaken the bonds)";
    EXPECT_GT(breaksAtK, 0u) << "no bond broke before the checkpoint";
  }
  EXPECT_NE(a->scene().walls[4].velocity.z(), 0.0);
  EXPECT_GT(a->neighbors().builds(), 2u);
  fs::remove_all(dir);
}

}  // namespace

TEST(Checkpoint, LinearBondsServoBitwiseAfterRestore) { saveRestoreRun(false, 1); }
TEST(Checkpoint, HertzBondsServoBitwiseAfterRestore) { saveRestoreRun(true, 1); }
TEST(Checkpoint, TwoThreadsBitwiseAfterRestore) { saveRestoreRun(true, 2); }

namespace {
/// Rewrites checkpoint `from` into `to` in the layout written before session 6: "neighbors/history" and
/// "neighbors/wall_history" as (entries, 6) = fs[3], mr[3] (mr from the effect slots, zero without them),
/// no slot datasets; every other dataset and the root attributes copied as they are.
void writeOldLayout(const std::string& from, const std::string& to) {
  io::H5File in(from, io::H5File::Mode::Read);
  io::H5File out(to, io::H5File::Mode::Create);
  out.setCompression(0);
  for (const char* a : {"format", "contact_law", "bond_law", "wall_names"}) out.setAttribute("/", a, in.stringAttribute("/", a));
  for (const char* a : {"step", "time", "timestep", "threads", "particles", "bonds", "walls"})
    out.setAttribute("/", a, in.numberAttribute("/", a));
  auto merged = [&](const std::string& hist, const std::string& slots) {
    std::vector<std::size_t> shape;
    const std::vector<double> fs = in.readArray(hist, &shape);
    const std::size_t n = fs.size() / 3;
    std::vector<double> mr(3 * n, 0.0);
    if (in.exists(slots)) mr = in.readArray(slots);
    EXPECT_EQ(mr.size(), 3 * n);
    std::vector<double> v(6 * n);
    for (std::size_t k = 0; k < n; ++k)
      for (int c = 0; c < 3; ++c) { v[6 * k + c] = fs[3 * k + c]; v[6 * k + 3 + c] = mr[3 * k + c]; }
    out.writeArray(hist, v.data(), v.size(), {n, 6});
  };
  for (const auto& g : in.list("/")) {
    if (g == "inputs" || g == "blocks") continue;
    for (const auto& d : in.list("/" + g)) {
      const std::string name = "/" + g + "/" + d;
      if (name == "/neighbors/history") merged(name, "/neighbors/history_slots");
      else if (name == "/neighbors/wall_history") merged(name, "/neighbors/wall_history_slots");
      else if (name == "/neighbors/history_slots" || name == "/neighbors/wall_history_slots") continue;
      else {
        std::vector<std::size_t> shape;
        const std::vector<double> v = in.readArray(name, &shape);
        out.writeArray(name, v.data(), v.size(), shape);
      }
    }
  }
  out.commit();
}
}  // namespace

TEST(Checkpoint, RollingMomentsSurviveRebuildsAndResumeBitwise) {
  // rolling resistance on: the effect's history slots are written ((pairs, 3) beside the (pairs, 3)
  // shear history), restored, and carried through the rebuilds after the restore; the resumed run ends
  // bitwise where a run without a checkpoint ends
  const fs::path dir = tempDir("rolling");
  const std::string file = (dir / "checkpoint.h5").string();
  auto ref = makeBondedBox(false, 1);
  ref->run(1400);
  auto a = makeBondedBox(false, 1);
  a->run(700);
  ASSERT_EQ(a->neighbors().historySlots(), 3);
  {
    double mk = 0;
    for (double m : a->neighbors().slots()) mk = std::max(mk, std::abs(m));
    ASSERT_GT(mk, 0.0) << "no rolling moment at the checkpoint";
  }
  writeCheckpoint(file, *a, {});
  {
    io::H5File f(file, io::H5File::Mode::Read);
    std::vector<std::size_t> shape;
    f.readArray("/neighbors/history", &shape);
    EXPECT_EQ(shape, (std::vector<std::size_t>{a->neighbors().pairCount(), 3}));
    f.readArray("/neighbors/history_slots", &shape);
    EXPECT_EQ(shape, (std::vector<std::size_t>{a->neighbors().pairCount(), 3}));
  }
  const std::size_t buildsAtK = a->neighbors().builds();
  a.reset();
  auto b = makeBondedBox(false, 1);
  restoreCheckpoint(file, *b);
  b->run(700);
  EXPECT_EQ(compareState(*ref, *b), "") << "resumed run with rolling resistance differs from the uninterrupted one";
  EXPECT_GT(b->neighbors().builds(), buildsAtK + 1) << "no neighbour rebuild after the restore";
  double mmax = 0;
  for (double m : b->neighbors().slots()) mmax = std::max(mmax, std::abs(m));
  EXPECT_GT(mmax, 0.0) << "no rolling moment carried";
  fs::remove_all(dir);
}

TEST(Checkpoint, ReadsTheOldSixColumnHistoryLayout) {
  // a checkpoint in the layout written before session 6 ((entries, 6) histories, no slot datasets),
  // written here by hand through the same HDF5 helpers, restores the same state, with and without
  // rolling resistance (its moment comes from columns 3..5)
  for (bool rolling : {true, false}) {
    const fs::path dir = tempDir(rolling ? "old6r" : "old6");
    const std::string file = (dir / "checkpoint.h5").string(), old = (dir / "old.h5").string();
    auto a = makeBondedBox(false, 1, rolling);
    a->run(1000);  // rolling moments at pairs and walls by then
    writeCheckpoint(file, *a, {});
    writeOldLayout(file, old);
    {
      io::H5File f(old, io::H5File::Mode::Read);
      std::vector<std::size_t> shape;
      f.readArray("/neighbors/history", &shape);
      EXPECT_EQ(shape, (std::vector<std::size_t>{a->neighbors().pairCount(), 6}));
      EXPECT_FALSE(f.exists("/neighbors/history_slots"));
    }
    auto b = makeBondedBox(false, 1, rolling);
    restoreCheckpoint(old, *b);
    EXPECT_EQ(compareState(*a, *b), "") << "old layout restored a different state (rolling " << rolling << ")";
    if (rolling) {
      double mmax = 0;
      for (double m : b->neighbors().slots()) mmax = std::max(mmax, std::abs(m));
      EXPECT_GT(mmax, 0.0);
    } else {
      EXPECT_TRUE(b->neighbors().slots().empty());
    }
    a->run(300);
    b->run(300);
    EXPECT_EQ(compareState(*a, *b), "") << "continued runs diverged (rolling " << rolling << ")";
    fs::remove_all(dir);
  }
  // a history that fits neither layout is a Format error naming the dataset
  {
    const fs::path dir = tempDir("old6bad");
    const std::string file = (dir / "checkpoint.h5").string();
    auto a = makeBondedBox(false, 1, false);
    a->run(50);
    writeCheckpoint(file, *a, {});
    // new layout but rolling resistance on in the restoring run: its slots are missing
    auto b = makeBondedBox(false, 1, true);
    try {
      restoreCheckpoint(file, *b);
      ADD_FAILURE() << "missing effect slots accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::Format);
      EXPECT_NE(e.field().find("history_slots"), std::string::npos) << e.field();
    }
    fs::remove_all(dir);
  }
}

TEST(Checkpoint, ComparisonDetectsOneUlp) {
  // the bitwise check can fail: one ulp in one velocity makes the trajectories differ
  auto a = makeBondedBox(false, 1);
  auto b = makeBondedBox(false, 1);
  a->run(200);
  b->run(200);
  ASSERT_EQ(compareState(*a, *b), "");
  b->scene().particles.vx[5] = std::nextafter(b->scene().particles.vx[5], 1.0);
  EXPECT_NE(compareState(*a, *b), "");
  a->run(300);
  b->run(300);
  const std::string d = compareState(*a, *b);
  EXPECT_NE(d, "");
  EXPECT_NE(hashState(*a), hashState(*b));
}

TEST(Checkpoint, RefusesAMismatchedSimulationAndDamagedFiles) {
  const fs::path dir = tempDir("mismatch");
  const std::string file = (dir / "checkpoint.h5").string();
  auto a = makeBondedBox(false, 1);
  a->run(50);
  writeCheckpoint(file, *a, {});
  // another thread count
  auto two = makeBondedBox(false, 2);
  try {
    restoreCheckpoint(file, *two);
    ADD_FAILURE() << "thread mismatch accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Value);
    EXPECT_EQ(e.field(), "threads");
  }
  // another scene (one particle fewer)
  {
    Scene s;
    s.addSphere(sphere({0, 0, 0}, 1e-3, 2650));
    Simulation one(std::move(s), linearLaw(1e5, 4e4, 0.4), SimulationOptions{});
    try {
      restoreCheckpoint(file, one);
      ADD_FAILURE() << "particle-count mismatch accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::Value);
      EXPECT_EQ(e.field(), "particles");
    }
  }
  // missing file: Io; a file that is not a checkpoint: Format; truncated: an Error, never a crash
  EXPECT_THROW(
      {
        try { readCheckpointInfo((dir / "none.h5").string()); } catch (const Error& e) {
          EXPECT_EQ(e.kind(), ErrorKind::Io);
          throw;
        }
      },
      Error);
  {
    io::H5File f((dir / "other.h5").string(), io::H5File::Mode::Create);
    f.setAttribute("/", "format", std::string("something-else/1"));
    f.commit();
  }
  EXPECT_THROW(
      {
        try { readCheckpointInfo((dir / "other.h5").string()); } catch (const Error& e) {
          EXPECT_EQ(e.kind(), ErrorKind::Format);
          throw;
        }
      },
      Error);
  const std::string text = readTextFile(file);
  writeTextFileAtomic((dir / "trunc.h5").string(), text.substr(0, text.size() / 2));
  auto c = makeBondedBox(false, 1);
  EXPECT_THROW(restoreCheckpoint((dir / "trunc.h5").string(), *c), Error);
  // writing replaces the file atomically: no temporary or staged file is left beside it
  a->run(10);
  writeCheckpoint(file, *a, {});
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    EXPECT_EQ(n.find(".tmp"), std::string::npos) << n;
    EXPECT_EQ(n.find(".new"), std::string::npos) << n;
  }
  EXPECT_EQ(readCheckpointInfo(file).step, 60);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// runExperiment: stopped / interrupted and resumed == uninterrupted

namespace {

Experiment smallBundle(TestKind test) {
  Experiment e;
  e.test = test;
  e.specimen.shape = SpecimenShape::Cylinder;
  e.specimen.radius = 1.2e-3;
  e.density = 2650;
  e.axialStrainRate = 4.0;
  if (test == TestKind::Triaxial) e.specimen.confiningStress = 2e4;
  const double rmax = 0.3e-3, d = 2.0 * rmax, dz = d * std::sqrt(2.0 / 3.0);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ur(0.95, 1.0);
  Scan s;
  s.file = "scan_000.csv";
  std::int64_t id = 0;
  double ztop = 0;
  for (int layer = 0; layer < 4; ++layer) {
    const double z = rmax + layer * dz;
    const Vec3 shift = (layer % 2) ? Vec3(0.5 * d, 0.5 * d / std::sqrt(3.0), 0) : Vec3::Zero();
    for (int i = -3; i <= 3; ++i)
      for (int j = -3; j <= 3; ++j) {
        Vec3 p = i * Vec3(d, 0, 0) + j * Vec3(0.5 * d, 0.5 * std::sqrt(3.0) * d, 0) + shift;
        if (std::hypot(p.x(), p.y()) + rmax > e.specimen.radius) continue;
        const double r = rmax * ur(rng);
        s.ids.push_back(id++);
        s.positions.emplace_back(p.x(), p.y(), z);
        s.radii.push_back(r);
        ztop = std::max(ztop, z + r);
      }
  }
  e.specimen.height = ztop;
  e.scans.push_back(s);
  for (int k = 1; k <= 2; ++k) {
    Scan sk;
    sk.file = "scan_00" + std::to_string(k) + ".csv";
    sk.axialStrain = 0.01 * k;
    e.scans.push_back(sk);
  }
  e.curves = Table({"axial_strain", "top_force"});
  for (int k = 1; k <= 10; ++k) e.curves.addRow({0.002 * k, 0.0});
  return e;
}

Model smallModel() {
  Model m;
  m.set("contact.normal_stiffness", 1e5);
  m.set("contact.friction", 0.5);
  m.set("time.density_scaling", 100.0);
  m.enableEffect("wall_friction");
  m.set("effects.wall_friction.mu_wall", 0.3);
  m.enableEffect("rolling_resistance");
  return m;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expectSameResult(const SimulationResult& a, const SimulationResult& b) {
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.completed, b.completed);
  ASSERT_EQ(a.curves.columns(), b.curves.columns());
  for (std::size_t c = 0; c < a.curves.cols(); ++c)
    EXPECT_TRUE(sameBits(a.curves.col(c), b.curves.col(c))) << "curve column " << a.curves.columns()[c];
  ASSERT_EQ(a.scans.size(), b.scans.size());
  for (std::size_t k = 0; k < a.scans.size(); ++k) {
    EXPECT_EQ(a.scans[k].file, b.scans[k].file);
    EXPECT_EQ(a.scans[k].ids, b.scans[k].ids);
    for (std::size_t i = 0; i < a.scans[k].size(); ++i) {
      EXPECT_EQ(std::memcmp(a.scans[k].positions[i].data(), b.scans[k].positions[i].data(), 3 * sizeof(double)), 0);
      EXPECT_EQ(std::memcmp(a.scans[k].orientations[i].coeffs().data(), b.scans[k].orientations[i].coeffs().data(),
                            4 * sizeof(double)),
                0);
    }
  }
  ASSERT_EQ(a.breaks.size(), b.breaks.size());
  EXPECT_EQ(std::memcmp(&a.maxInertialNumber, &b.maxInertialNumber, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&a.finalStrain, &b.finalStrain, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&a.simulatedTime, &b.simulatedTime, sizeof(double)), 0);
  for (std::size_t g = 0; g < a.finalState.position.size(); ++g)
    EXPECT_EQ(std::memcmp(a.finalState.position[g].data(), b.finalState.position[g].data(), 3 * sizeof(double)), 0);
}

Json summaryWithoutWallTime(const fs::path& dir) {
  Json j = readJsonFile((dir / "summary.json").string());
  j.erase("wall_seconds");
  return j;
}

}  // namespace

TEST(Checkpoint, OedometerStoppedAndResumedIsBitwiseUninterrupted) {
  const Experiment e = smallBundle(TestKind::Oedometer);
  const Model m = smallModel();
  const fs::path da = tempDir("oedo_a"), db = tempDir("oedo_b");
  RunOptions o;
  o.vtkFrames = 3;
  o.writeHdf5 = false;
  o.outDir = da.string();
  const SimulationResult ref = runExperiment(e, m, o);
  ASSERT_TRUE(ref.completed);
  ASSERT_GT(ref.steps, 400);

  RunOptions c = o;
  c.outDir = db.string();
  c.checkpointPath = (db / "checkpoint.h5").string();
  c.checkpointEvery = 97;
  c.maxSteps = ref.steps / 2 + 3;  // stop mid-run: a final checkpoint at that step
  const SimulationResult first = runExperiment(e, m, c);
  EXPECT_FALSE(first.completed);
  ASSERT_TRUE(fs::exists(c.checkpointPath));
  EXPECT_EQ(readCheckpointInfo(c.checkpointPath).step, c.maxSteps);
  EXPECT_EQ(first.checkpointsWritten, c.maxSteps / 97 + 1);

  c.maxSteps = -1;
  c.resume = true;
  const SimulationResult second = runExperiment(e, m, c);
  EXPECT_EQ(second.resumedFromStep, ref.steps / 2 + 3);
  ASSERT_TRUE(second.completed);
  expectSameResult(ref, second);
  EXPECT_FALSE(fs::exists(c.checkpointPath)) << "a completed run removes its checkpoint";
  // the files too: load.csv, scans, summary.json (minus wall time), the VTK series (the VTK frames
  // themselves carry a provenance string with the creation time)
  for (const char* f : {"load.csv", "scan_001.csv", "scan_002.csv", "particles.pvd", "contacts.pvd"})
    EXPECT_EQ(readTextFile((da / f).string()), readTextFile((db / f).string())) << f;
  EXPECT_EQ(summaryWithoutWallTime(da), summaryWithoutWallTime(db));
  fs::remove_all(da);
  fs::remove_all(db);
}

TEST(Checkpoint, TriaxialResumedInConsolidationAndInLoading) {
  const Experiment e = smallBundle(TestKind::Triaxial);
  const Model m = smallModel();
  const fs::path d = tempDir("triax");
  const SimulationResult ref = runExperiment(e, m, RunOptions{});
  ASSERT_TRUE(ref.completed);
  ASSERT_EQ(ref.curves.rows(), 10u);
  // steps of the axial loading (to 2 % strain) and of the isotropic consolidation before it
  const Index loading = static_cast<Index>(0.02 / (ref.appliedStrainRate * ref.timestep));
  const Index consolidation = ref.steps - loading;
  ASSERT_GT(consolidation, 400) << "consolidation too short to stop inside it";
  RunOptions c;
  c.checkpointPath = (d / "checkpoint.h5").string();
  c.maxSteps = 150;  // inside the isotropic consolidation (checked every 200 steps)
  runExperiment(e, m, c);
  c.resume = true;
  c.maxSteps = consolidation + loading / 2;  // inside the axial loading
  const SimulationResult mid = runExperiment(e, m, c);
  EXPECT_EQ(mid.resumedFromStep, 150);
  EXPECT_GT(mid.curves.rows(), 0u);
  EXPECT_LT(mid.curves.rows(), 10u);
  c.maxSteps = -1;
  const SimulationResult last = runExperiment(e, m, c);
  EXPECT_EQ(last.resumedFromStep, consolidation + loading / 2);
  expectSameResult(ref, last);
  fs::remove_all(d);
}

TEST(Checkpoint, InterruptWritesCheckpointThenResumes) {
  const Experiment e = smallBundle(TestKind::Oedometer);
  const Model m = smallModel();
  const fs::path d = tempDir("interrupt");
  RunOptions o;
  o.writeVtk = false;
  o.writeHdf5 = false;
  const SimulationResult ref = runExperiment(e, m, o);
  RunOptions c = o;
  c.outDir = d.string();
  c.checkpointPath = (d / "checkpoint.h5").string();
  int polls = 0;
  c.interrupted = [&polls] { return ++polls == 333; };
  try {
    runExperiment(e, m, c);
    ADD_FAILURE() << "no Interrupted error";
  } catch (const Error& err) {
    EXPECT_EQ(err.kind(), ErrorKind::Interrupted);
    EXPECT_EQ(err.exitCode(), 10);
    EXPECT_NE(std::string(err.what()).find("--resume"), std::string::npos) << err.what();
  }
  ASSERT_TRUE(fs::exists(c.checkpointPath));
  EXPECT_FALSE(fs::exists(d / "load.csv")) << "an interrupted run writes no final outputs";
  const Index at = readCheckpointInfo(c.checkpointPath).step;
  EXPECT_GT(at, 300);
  c.interrupted = nullptr;
  c.resume = true;
  const SimulationResult r = runExperiment(e, m, c);
  EXPECT_EQ(r.resumedFromStep, at);
  expectSameResult(ref, r);
  fs::remove_all(d);
}

TEST(Checkpoint, OneRunPerCheckpoint) {
  // a second run on the same checkpoint while the first is running is refused (Io), the first goes on
  const Experiment e = smallBundle(TestKind::Oedometer);
  const Model m = smallModel();
  const fs::path d = tempDir("lock");
  RunOptions c;
  c.checkpointPath = (d / "sub" / "checkpoint.h5").string();  // the folder is created
  c.maxSteps = 300;
  int polls = 0;
  bool refused = false;
  c.interrupted = [&] {
    if (++polls == 100) {
      RunOptions c2 = c;
      c2.interrupted = nullptr;
      try {
        runExperiment(e, m, c2);
      } catch (const Error& err) {
        refused = err.kind() == ErrorKind::Io;
      }
    }
    return false;
  };
  const SimulationResult r = runExperiment(e, m, c);
  EXPECT_TRUE(refused);
  EXPECT_EQ(r.steps, 300);
  EXPECT_TRUE(fs::exists(c.checkpointPath));
  EXPECT_FALSE(fs::exists(d / "sub" / ".checkpoint.h5.lock")) << "the lock file is removed at the end";
  fs::remove_all(d);
}

TEST(Checkpoint, ResumeRefusesOtherInputs) {
  const Experiment e = smallBundle(TestKind::Oedometer);
  const Model m = smallModel();
  const fs::path d = tempDir("refuse");
  RunOptions c;
  c.checkpointPath = (d / "checkpoint.h5").string();
  c.maxSteps = 120;
  runExperiment(e, m, c);
  ASSERT_TRUE(fs::exists(c.checkpointPath));
  c.resume = true;
  c.maxSteps = 200;
  auto expectRefused = [&](const Experiment& ee, const Model& mm, const RunOptions& oo, const std::string& field) {
    try {
      runExperiment(ee, mm, oo);
      ADD_FAILURE() << "accepted a checkpoint of other inputs (" << field << ")";
    } catch (const Error& err) {
      EXPECT_EQ(err.kind(), ErrorKind::Value) << err.what();
      EXPECT_EQ(err.field(), field) << err.what();
    }
  };
  Model m2 = m;
  m2.set("contact.friction", 0.45);
  expectRefused(e, m2, c, "inputs.model");
  Experiment e2 = e;
  e2.axialStrainRate = 3.0;
  expectRefused(e2, m, c, "inputs.experiment");
  Experiment e3 = e;
  e3.scans[0].radii[3] *= 0.99;
  expectRefused(e3, m, c, "inputs.specimen");
  RunOptions c2 = c;
  c2.threads = 2;
  expectRefused(e, m, c2, "inputs.options");
  // and the matching inputs resume
  EXPECT_EQ(runExperiment(e, m, c).resumedFromStep, 120);
  // no checkpoint at all: an Io error naming the file
  fs::remove(c.checkpointPath);
  try {
    runExperiment(e, m, c);
    ADD_FAILURE() << "resumed without a checkpoint";
  } catch (const Error& err) {
    EXPECT_EQ(err.kind(), ErrorKind::Io);
  }
  fs::remove_all(d);
}

TEST(Checkpoint, SingleParticleWithBreakingBondsResumes) {
  auto [e, m] = demtest::singleAgglomerateCrushCase();
  const SimulationResult ref = runExperiment(e, m, RunOptions{});
  ASSERT_TRUE(ref.completed);
  ASSERT_FALSE(ref.breaks.empty());
  const fs::path d = tempDir("single");
  RunOptions c;
  c.checkpointPath = (d / "checkpoint.h5").string();
  c.checkpointEvery = 1000;
  // stop after the first breaks (so the checkpoint carries broken bonds and break records)
  c.maxSteps = static_cast<Index>(0.6 * static_cast<double>(ref.steps));
  const SimulationResult first = runExperiment(e, m, c);
  c.maxSteps = -1;
  c.resume = true;
  const SimulationResult r = runExperiment(e, m, c);
  expectSameResult(ref, r);
  EXPECT_EQ(std::memcmp(&ref.failureForce, &r.failureForce, sizeof(double)), 0);
  EXPECT_GT(ref.breaks.size(), 0u);
  EXPECT_GT(first.breaks.size(), 0u) << "no break before the checkpoint: stop later";
  fs::remove_all(d);
}
