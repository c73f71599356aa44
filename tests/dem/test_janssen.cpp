// Janssen's silo: spheres settled in a cylindrical mold with wall friction (bottom yielded slightly so
// the column slides down the mold). With μ the mobilised wall friction (wall shear / wall normal force),
// the lateral wall stress saturates at σ_h,∞ = ρ_b g D / (4 μ) (K-free) and follows
// σ_h(z) = σ_h,∞ (1 − exp(−z/λ)), λ = D/(4 μ K); the bottom force matches Janssen with the fitted K.
#include <gtest/gtest.h>

#include <random>

#include "dem_test_util.h"

using namespace demtest;

TEST(Janssen, SiloStressProfileWithWallFriction) {
  const double Rc = 3e-3, D = 2 * Rc, r = 0.5e-3, rho = 2650, g = 9.81, muW = 0.5;
  Scene s;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const double a = 1.03e-3;
  int n = 0;
  for (int layer = 0; n < 760; ++layer)
    for (int i = -3; i <= 3; ++i)
      for (int j = -3; j <= 3; ++j) {
        const double x = i * a + (layer % 2) * 0.5 * a, y = j * a + (layer % 2) * 0.5 * a;
        if (std::hypot(x, y) > Rc - 1.05 * r) continue;
        const double rr = r * (1 + 0.04 * u(rng));
        s.addSphere(sphere({x + 0.01 * r * u(rng), y + 0.01 * r * u(rng), r * 1.05 + layer * a}, rr, rho));
        ++n;
      }
  s.addWall(Wall::cylinder("mold", {0, 0, 0}, {0, 0, 1}, Rc, -1.0, 1.0, WallRole::Side));
  s.addWall(Wall::plane("bottom", {0, 0, 0}, {0, 0, 1}, WallRole::Platen));
  SimulationOptions o;
  ParamSet lp = Registry::instance().defaults(PluginKind::ContactLaw, "linear");
  lp.set("normal_stiffness", 2e3);
  lp.set("stiffness_ratio", 2.5);
  lp.set("friction", 0.5);
  lp.set("normal_damping_ratio", 0.7);
  lp.set("shear_damping_ratio", 0.3);
  Simulation sim(std::move(s), Registry::instance().makeContactLaw("linear", lp), o);
  sim.addEffect(gravityEffect(g));
  ParamSet pw = Registry::instance().defaults(PluginKind::Effect, "wall_friction");
  pw.set("mu_wall", muW);
  sim.addEffect(Registry::instance().makeEffect("wall_friction", pw));
  sim.initialize();
  const double dt = sim.timestep();
  sim.run(static_cast<Index>(0.10 / dt));
  sim.scene().particles.vx.assign(sim.scene().particles.size(), 0.0);  // let the last fallers come to rest
  sim.run(static_cast<Index>(0.05 / dt));
  // let the bottom yield slowly (0.3 mm): the column slides down the mold and mobilises the wall
  // friction (Janssen's assumption), then rest
  sim.scene().walls[1].velocity = Vec3(0, 0, -0.01);
  sim.run(static_cast<Index>(0.03 / dt));
  sim.scene().walls[1].velocity = Vec3::Zero();
  sim.run(static_cast<Index>(0.02 / dt));
  const auto& P = sim.scene().particles;
  double mass = 0, top = 0, ke = 0;
  for (std::size_t k = 0; k < P.size(); ++k) {
    mass += P.mass[k];
    top = std::max(top, P.z[k] + P.radius[k]);
    ke += 0.5 * P.mass[k] * P.velocity(k).squaredNorm();
  }
  std::printf("settled: KE %.3g J, m g H %.3g J, top %.2f mm, t %.3f s\n", ke, mass * g * top, top * 1e3, sim.time());
  ASSERT_LT(ke, 1e-4 * mass * g * top) << "not settled";
  const double H = top;
  const double rhoB = mass / (std::numbers::pi * Rc * Rc * H);
  // lateral stress in height bins from the wall contacts
  const int nb = 4;
  std::vector<double> fr(nb, 0);
  double wallVertical = 0, wallRadial = 0;
  for (const auto& c : sim.contacts()) {
    if (c.wall != 0) continue;
    const double depth = H - c.point.z();
    const int b = std::min(nb - 1, std::max(0, static_cast<int>(depth / H * nb)));
    const double radial = c.force.dot(c.normal);  // on the particle, along the inward normal
    fr[b] += radial;
    wallRadial += radial;
    wallVertical += c.force.z();
  }
  // Janssen's μ is the mobilised wall friction: spheres partly roll along the mold, so it is below μ_w
  const double muEff = wallVertical / wallRadial;
  EXPECT_GT(muEff, 0.1 * muW);
  EXPECT_LE(muEff, muW * (1 + 1e-9));
  const double sigmaInf = rhoB * g * D / (4 * muEff);
  std::vector<double> depth(nb), sh(nb);
  for (int b = 0; b < nb; ++b) {
    depth[b] = (b + 0.5) * H / nb;
    sh[b] = fr[b] / (2 * std::numbers::pi * Rc * H / nb);
  }
  // fit λ of σ_h(z) = σ∞ (1 − e^{−z/λ}) (σ∞ from Janssen, no free amplitude)
  double bestL = 0, bestErr = 1e300;
  for (double lam = 0.2e-3; lam < 40e-3; lam *= 1.01) {
    double err = 0;
    for (int b = 0; b < nb; ++b) err += std::pow(sh[b] - sigmaInf * (1 - std::exp(-depth[b] / lam)), 2);
    if (err < bestErr) { bestErr = err; bestL = lam; }
  }
  const double K = D / (4 * muEff * bestL);
  for (int b = 0; b < nb; ++b) {
    const double pred = sigmaInf * (1 - std::exp(-depth[b] / bestL));
    if (depth[b] > 0.5 * bestL) {
      EXPECT_NEAR(sh[b] / pred, 1.0, 0.10) << "bin " << b << " depth " << depth[b];
    }
  }
  // bottom force vs Janssen with the fitted K
  const double fbJanssen = std::numbers::pi * Rc * Rc * rhoB * g * bestL * (1 - std::exp(-H / bestL));
  EXPECT_NEAR(sim.wallForces()[1].normalForce / fbJanssen, 1.0, 0.10);
  // global equilibrium and full wall-friction mobilisation
  EXPECT_NEAR(sim.wallForces()[1].normalForce + wallVertical, mass * g, 0.01 * mass * g);
  EXPECT_GT(K, 0.2);
  EXPECT_LT(K, 1.5);
  RecordProperty("janssen_K", std::to_string(K));
  std::printf("Janssen: N=%zu H=%.2f mm rho_b=%.0f sigma_inf=%.1f Pa lambda=%.2f mm K=%.3f Fb=%.4g N (Janssen %.4g N), W=%.4g N\n",
              P.size(), H * 1e3, rhoB, sigmaInf, bestL * 1e3, K, sim.wallForces()[1].normalForce, fbJanssen, mass * g);
  for (int b = 0; b < nb; ++b) std::printf("  depth %.2f mm: sigma_h %.1f Pa (Janssen %.1f)\n", depth[b] * 1e3, sh[b], sigmaInf * (1 - std::exp(-depth[b] / bestL)));
}
