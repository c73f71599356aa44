// The MPI wire format of diagnose's distributed simulations (distributed.h) round-trips exactly, and
// an installed RemoteRunner receives every uncached simulation of an Evaluator.
#include <gtest/gtest.h>

#include <cstring>

#include "grainlab/diagnose/distributed.h"
#include "synthetic.h"

using namespace grainlab::diagnose;

namespace {
bool bitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

TEST(Distributed, StateRoundTripIsExact) {
  ModelState s;
  s.effects = {"wall_friction", "rolling_resistance"};
  s.params = {{"normal_stiffness", 3.0e4 / 7.0}, {"mu_wall", 0.1 + 0.2}, {"tiny", 1e-300}};
  std::string name;
  ModelState back;
  distributed::unpackState(distributed::packState("grainlab DEM", s), name, back);
  EXPECT_EQ(name, "grainlab DEM");
  EXPECT_EQ(back.effects, s.effects);
  ASSERT_EQ(back.params.size(), s.params.size());
  for (auto& [k, v] : s.params) EXPECT_TRUE(bitEqual(back.params.at(k), v)) << k;
  EXPECT_EQ(back.key(), s.key());
}

TEST(Distributed, RecordingRoundTripIsExact) {
  Recording r = synth::oedometerTemplate(30, 12, 3);
  r.load.addColumn("top_force", std::vector<double>(r.load.rows(), 1.0 / 3.0));
  r.scans[2].hasOrientation = true;
  r.scans[2].grains[4].qw = std::sqrt(0.5), r.scans[2].grains[4].qz = -std::sqrt(0.5);
  r.scans[3].hasFractured = true;
  r.scans[3].grains[7].fractured = 1;
  r.setup.lateralBoundary = "rigid_servo";
  r.setup.boxMax[2] = 0.125;
  const Recording b = distributed::unpackRecording(distributed::packRecording(r));
  EXPECT_EQ(b.setup.test, r.setup.test);
  EXPECT_EQ(b.setup.lateralBoundary, "rigid_servo");
  EXPECT_TRUE(bitEqual(b.setup.radius, r.setup.radius));
  EXPECT_TRUE(bitEqual(b.setup.boxMax[2], 0.125));
  ASSERT_EQ(b.load.columns(), r.load.columns());
  for (std::size_t c = 0; c < r.load.cols(); ++c)
    for (std::size_t i = 0; i < r.load.rows(); ++i) EXPECT_TRUE(bitEqual(b.load.col(c)[i], r.load.col(c)[i]));
  ASSERT_EQ(b.scans.size(), r.scans.size());
  for (std::size_t s = 0; s < r.scans.size(); ++s) {
    EXPECT_EQ(b.scans[s].hasOrientation, r.scans[s].hasOrientation);
    EXPECT_EQ(b.scans[s].hasFractured, r.scans[s].hasFractured);
    ASSERT_EQ(b.scans[s].grains.size(), r.scans[s].grains.size());
    for (std::size_t g = 0; g < r.scans[s].grains.size(); ++g) {
      const auto &x = r.scans[s].grains[g], &y = b.scans[s].grains[g];
      EXPECT_EQ(x.id, y.id);
      EXPECT_EQ(x.fractured, y.fractured);
      EXPECT_TRUE(bitEqual(x.x, y.x) && bitEqual(x.z, y.z) && bitEqual(x.radius, y.radius) && bitEqual(x.qz, y.qz));
    }
  }
}

namespace {
/// A RemoteRunner that runs locally but records what it was sent (what rank 0 sends the workers).
struct RecordingRunner final : RemoteRunner {
  const Simulator* sim = nullptr;
  std::vector<std::string> names;
  int jobs = 0;
  int workers() const override { return 5; }
  std::vector<Recording> runBatch(const std::string& name, const std::vector<ModelState>& states) override {
    names.push_back(name);
    std::vector<Recording> out;
    for (const auto& s : states) {
      ++jobs;
      // through the wire format, as over MPI
      std::string n;
      ModelState back;
      distributed::unpackState(distributed::packState(name, s), n, back);
      out.push_back(distributed::unpackRecording(distributed::packRecording(sim->run(back))));
    }
    return out;
  }
};
}  // namespace

TEST(Distributed, EvaluatorSendsUncachedRunsToTheRemoteRunner) {
  Recording tmpl = synth::oedometerTemplate(40, 20);
  ColumnModel model(tmpl);
  RecordingRunner runner;
  runner.sim = &model;
  setRemoteRunner(&runner);
  Evaluator ev(model, 1);
  EXPECT_EQ(ev.threads(), 5);  // the remote workers
  auto a = synth::baselineTruth(3e4), b = synth::baselineTruth(5e4);
  auto res = ev.runMany({a, b, a});
  setRemoteRunner(nullptr);
  EXPECT_EQ(runner.jobs, 2);  // the duplicate ran once
  ASSERT_EQ(runner.names.size(), 1u);
  EXPECT_EQ(runner.names[0], model.name());
  ASSERT_EQ(res.size(), 3u);
  const Recording local = model.run(b);
  const auto& remoteCol = res[1]->load.col(1);
  for (std::size_t i = 0; i < remoteCol.size(); ++i) EXPECT_TRUE(bitEqual(remoteCol[i], local.load.col(1)[i]));
  EXPECT_EQ(ev.run(a).get(), res[0].get());  // cached
}
