// `grainlab bench dem`: the shared DEM benchmark problem of ../shared/bench/README.md (issue 10).
#include <chrono>
#include <cstdio>
#include <fmt/format.h>
#include <memory>
#include <sstream>
#include <string>

#include "commands.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/dem/registry.h"
#include "grainlab/dem/simulation.h"

namespace grainlab::cli {

namespace {
struct BenchDemOptions {
  std::string packing;
  std::string box;
  long steps = 20000;
  long warmup = 100;
  double timestep = 5e-7;
  int threads = 1;
  double skin = 1.0e-4;
  bool sort = true;
};

void runBenchDem(const BenchDemOptions& o) {
  using namespace grainlab::dem;
  double lx = 0, ly = 0;
  {
    std::string b = o.box;
    const auto comma = b.find(',');
    if (comma == std::string::npos)
      throwValue("", "--box", o.box, "expected two comma-separated lengths", "LX,LY in metres, e.g. 0.016,0.016");
    try {
      std::size_t p1 = 0, p2 = 0;
      lx = std::stod(b.substr(0, comma), &p1);
      ly = std::stod(b.substr(comma + 1), &p2);
      if (p1 != comma || p2 != b.size() - comma - 1) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throwValue("", "--box", o.box, "not two numbers", "LX,LY in metres, e.g. 0.016,0.016");
    }
    if (!(lx > 0) || !(ly > 0)) throwValue("", "--box", o.box, "box lengths must be positive", "> 0 m");
  }
  const Table t = readCsv(o.packing);
  t.requireColumns({"x", "y", "z", "radius"}, o.packing);
  Scene scene;
  scene.particles.reserve(t.rows());
  const auto& X = t.col("x"); const auto& Y = t.col("y"); const auto& Z = t.col("z"); const auto& R = t.col("radius");
  const bool hasId = t.has("id");
  for (std::size_t k = 0; k < t.rows(); ++k) {
    SphereSpec s;
    s.position = Vec3(X[k], Y[k], Z[k]);
    s.radius = R[k];
    s.density = 2650;
    s.id = hasId ? static_cast<std::int64_t>(t.col("id")[k]) : static_cast<std::int64_t>(k);
    if (!(R[k] > 0)) throwValue(o.packing, "radius", std::to_string(R[k]), "row " + std::to_string(k + 1) + ": radius must be positive");
    scene.addSphere(s);
  }
  if (scene.particles.empty()) throwValue(o.packing, "rows", "0", "packing has no spheres");
  scene.addWall(Wall::plane("x0", Vec3(0, 0, 0), Vec3(1, 0, 0), WallRole::Side));
  scene.addWall(Wall::plane("x1", Vec3(lx, 0, 0), Vec3(-1, 0, 0), WallRole::Side));
  scene.addWall(Wall::plane("y0", Vec3(0, 0, 0), Vec3(0, 1, 0), WallRole::Side));
  scene.addWall(Wall::plane("y1", Vec3(0, ly, 0), Vec3(0, -1, 0), WallRole::Side));
  scene.addWall(Wall::plane("z0", Vec3(0, 0, 0), Vec3(0, 0, 1), WallRole::Platen));
  if (o.sort) scene.sortSpatially();
  const auto& reg = Registry::instance();
  ParamSet lp = reg.defaults(PluginKind::ContactLaw, "linear");
  lp.set("normal_stiffness", 3.6e4);
  lp.set("shear_stiffness", 1.08e4);
  lp.set("normal_gamma", 2.0e5);
  lp.set("friction", 0.5);
  SimulationOptions so;
  so.timestep = o.timestep;
  so.threads = o.threads;
  so.skin = o.skin;
  so.checkInterval = 1000;
  Simulation sim(std::move(scene), reg.makeContactLaw("linear", lp), so);
  ParamSet gp = reg.defaults(PluginKind::Effect, "gravity");
  gp.set("g", 9.81);
  sim.addEffect(reg.makeEffect("gravity", gp));
  sim.initialize();
  sim.run(o.warmup);
  const auto builds0 = sim.neighbors().builds();
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(o.steps);
  const auto t1 = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(t1 - t0).count();
  const std::size_t n = sim.scene().particles.size();
  const auto e = sim.energy();
  if (!globals().quiet)
    fmt::print(stderr, "bench dem: N={} dt={:.3g} s, critical dt={:.3g} s, pairs in list={}, rebuilds={}, KE={:.4g} J\n", n,
               sim.timestep(), sim.estimateTimestep().critical, sim.neighbors().pairCount(),
               sim.neighbors().builds() - builds0, e.kineticTranslational);
  fmt::print("GRAINLAB_BENCH N={} steps={} threads={} wall={:.3f} s sphere_steps_per_s={:.4g} contacts={}\n", n, o.steps,
             o.threads, wall, static_cast<double>(n) * static_cast<double>(o.steps) / wall, sim.contactCount());
}
}  // namespace

void registerBench(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "Benchmarks (see bench/ and bench/RESULTS.md)");
  bench->require_subcommand(1);
  auto* dem = bench->add_subcommand(
      "dem",
      "Shared DEM benchmark (../shared/bench/README.md): spheres of a packing CSV (id,x,y,z,radius; density 2650) in "
      "an open box of planes x=0,LX, y=0,LY, z=0; linear spring-dashpot kn 3.6e4 N/m, kt 1.08e4 N/m with tangential "
      "history, viscous normal damping gamma_n*m_eff (gamma_n 2e5 1/s), mu 0.5, gravity 9.81; 100 untimed warm-up "
      "steps, then --steps timed steps. Last line: GRAINLAB_BENCH N=... steps=... threads=... wall=... s "
      "sphere_steps_per_s=... contacts=...");
  auto o = std::make_shared<BenchDemOptions>();
  dem->add_option("--packing", o->packing, "packing CSV (id,x,y,z,radius in metres)")->required();
  dem->add_option("--box", o->box, "box side lengths LX,LY (m), e.g. 0.016,0.016")->required();
  dem->add_option("--steps", o->steps, "timed steps")->check(CLI::Range(1L, 1000000000L));
  dem->add_option("--timestep", o->timestep, "time step (s)")->check(CLI::PositiveNumber);
  dem->add_option("--threads", o->threads, "worker threads")->check(CLI::Range(1, 256));
  dem->add_option("--warmup", o->warmup, "untimed warm-up steps (the contract is 100)")->check(CLI::Range(0L, 1000000000L));
  dem->add_option("--skin", o->skin, "Verlet skin (m); LIGGGHTS bench.in uses 1e-4")->check(CLI::PositiveNumber);
  dem->add_flag("!--no-sort", o->sort, "do not sort the spheres spatially (Morton order) before the run");
  dem->callback([o] { runBenchDem(*o); });
}

}  // namespace grainlab::cli
