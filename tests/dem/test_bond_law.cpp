// Bonded two-sphere beam: parallel-bond stiffness in tension, shear, bending, torsion and the
// strength criterion, exactly (Potyondy & Cundall 2004, DESIGN.md); contact bonds; strengths.
#include <gtest/gtest.h>

#include "dem_test_util.h"

using namespace demtest;

namespace {
constexpr double R = 1e-3, KN = 2e13, KS = 8e12;
const Vec3 Z = Vec3::Zero();

struct Beam {
  std::unique_ptr<Simulation> sim;
  double A, I, J;
};

Beam makeBeam(Vec3 vi, Vec3 vj, Vec3 wi, Vec3 wj, double sigmaC = 1e300, double tauC = 1e300,
              BondKind kind = BondKind::Parallel, double kn = KN, double ks = KS) {
  Scene s;
  SphereSpec a = sphere({0, 0, 0}, R, 2650, vi, wi);
  SphereSpec b = sphere({2 * R + 1e-9, 0, 0}, R, 2650, vj, wj);
  a.fixed = FixAll;
  b.fixed = FixAll;
  s.addSphere(a);
  s.addSphere(b);
  BondSpec bs;
  bs.i = 0; bs.j = 1; bs.kind = kind; bs.kn = kn; bs.ks = ks; bs.tensileStrength = sigmaC; bs.shearStrength = tauC;
  bs.agglomerate = 7;
  s.addBond(bs);
  SimulationOptions o = opts(1e-7);
  o.forceTimestep = true;  // particles are driven kinematically
  Beam beam;
  beam.sim = std::make_unique<Simulation>(std::move(s), linearLaw(1e5, 4e4, 0.5), o);
  const auto& B = beam.sim->scene().bonds;
  beam.A = B.area(0); beam.I = B.inertiaMoment(0); beam.J = B.polarMoment(0);
  return beam;
}
}  // namespace

TEST(BondLaw, GeometryOfBondSection) {
  auto b = makeBeam(Z, Z, Z, Z);
  EXPECT_DOUBLE_EQ(b.A, std::numbers::pi * R * R);
  EXPECT_DOUBLE_EQ(b.I, std::numbers::pi * R * R * R * R / 4);
  EXPECT_DOUBLE_EQ(b.J, std::numbers::pi * R * R * R * R / 2);
}

TEST(BondLaw, TensionStiffnessExact) {
  const double v = 1e-3;
  auto b = makeBeam(Z, {v, 0, 0}, Z, Z);
  const int n = 50;
  b.sim->run(n);
  const auto& P = b.sim->scene().particles;
  const double delta = P.x[1] - (2 * R + 1e-9);
  const auto& B = b.sim->scene().bonds;
  EXPECT_NEAR(B.fn[0], -KN * b.A * delta, 1e-9 * KN * b.A * delta);
  EXPECT_NEAR(P.fx[1], -KN * b.A * delta, 1e-9 * KN * b.A * delta);  // pulls j back
  EXPECT_NEAR(P.fx[0], KN * b.A * delta, 1e-9 * KN * b.A * delta);
  EXPECT_NEAR(b.sim->energy().bondStrain, 0.5 * KN * b.A * delta * delta, 1e-9 * KN * b.A * delta * delta);
}

TEST(BondLaw, ShearStiffness) {
  const double v = 1e-3;
  auto b = makeBeam(Z, {0, v, 0}, Z, Z);
  b.sim->run(20);
  const auto& P = b.sim->scene().particles;
  const double us = P.y[1];
  const auto& B = b.sim->scene().bonds;
  const Vec3 fs(B.fsx[0], B.fsy[0], B.fsz[0]);
  EXPECT_NEAR(fs.norm(), KS * b.A * us, 1e-6 * KS * b.A * us);
  EXPECT_LT(fs.y(), 0);  // opposes the motion of j
}

TEST(BondLaw, BendingStiffnessExact) {
  const double w = 0.5;
  auto b = makeBeam(Z, Z, {0, 0, -w}, {0, 0, w});  // opposite spins: pure bending, no shear
  const int n = 40;
  b.sim->run(n);
  const double theta = 2 * w * n * 1e-7;
  const auto& B = b.sim->scene().bonds;
  EXPECT_NEAR(B.msz[0], -KN * b.I * theta, 1e-9 * KN * b.I * theta);
  EXPECT_NEAR(std::hypot(B.fsx[0], B.fsy[0], B.fsz[0]), 0.0, 1e-12);
  EXPECT_NEAR(b.sim->scene().particles.tz[1], -KN * b.I * theta, 1e-9 * KN * b.I * theta);
}

TEST(BondLaw, TorsionStiffnessExact) {
  const double w = 0.5;
  auto b = makeBeam(Z, Z, Z, {w, 0, 0});
  const int n = 40;
  b.sim->run(n);
  const double theta = w * n * 1e-7;
  const auto& B = b.sim->scene().bonds;
  EXPECT_NEAR(B.mn[0], -KS * b.J * theta, 1e-9 * KS * b.J * theta);
  EXPECT_NEAR(b.sim->scene().particles.tx[1], -KS * b.J * theta, 1e-9 * KS * b.J * theta);
}

TEST(BondLaw, TensileStrengthExact) {
  const double v = 1e-3, dt = 1e-7, sigmaC = 3.3e5;
  auto b = makeBeam(Z, {v, 0, 0}, Z, Z, sigmaC, 1e300);
  // σ after step s (0-based) = KN (s+1) v dt; breaks at the first s with σ >= σc
  const Index expected = static_cast<Index>(std::ceil(sigmaC / (KN * v * dt))) - 1;
  b.sim->run(expected + 5);
  const auto& ev = b.sim->bondBreaks();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].step, expected);
  EXPECT_EQ(ev[0].mode, BreakMode::Tension);
  EXPECT_EQ(ev[0].agglomerate, 7);
  EXPECT_GE(ev[0].sigmaMax, sigmaC);
  EXPECT_LT(ev[0].sigmaMax - KN * v * dt, sigmaC);
  EXPECT_NEAR(ev[0].position.x(), R, 1e-6);
  EXPECT_EQ(b.sim->scene().bonds.broken[0], 1);
  EXPECT_EQ(b.sim->scene().particles.fx[1], 0.0);  // no force once broken and apart
}

TEST(BondLaw, BendingBreaksInTensionAtEdgeStress) {
  const double w = 0.5, dt = 1e-7, sigmaC = 2.1e5;
  auto b = makeBeam(Z, Z, {0, 0, -w}, {0, 0, w}, sigmaC, 1e300);
  // σmax = |Ms| R̄/I = KN θ R̄ with θ = 2 w (s+1) dt
  const Index expected = static_cast<Index>(std::ceil(sigmaC / (KN * 2 * w * dt * R))) - 1;
  b.sim->run(expected + 3);
  const auto& ev = b.sim->bondBreaks();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].step, expected);
  EXPECT_EQ(ev[0].mode, BreakMode::Tension);
}

TEST(BondLaw, TorsionBreaksInShear) {
  const double w = 0.5, dt = 1e-7, tauC = 1.7e5;
  auto b = makeBeam(Z, Z, Z, {w, 0, 0}, 1e300, tauC);
  // τmax = |Mn| R̄/J = KS θ R̄
  const Index expected = static_cast<Index>(std::ceil(tauC / (KS * w * dt * R))) - 1;
  b.sim->run(expected + 3);
  const auto& ev = b.sim->bondBreaks();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].step, expected);
  EXPECT_EQ(ev[0].mode, BreakMode::Shear);
  EXPECT_NEAR(ev[0].tauMax, tauC, KS * w * dt * R);
}

TEST(BondLaw, ContactStaysActiveAfterBreakage) {
  // compress a bonded pair: once the bond breaks in shear, the linear contact keeps pushing
  auto b = makeBeam(Z, {-1e-2, 0, 0}, Z, Z, 1e300, 1e300);
  b.sim->run(100);
  EXPECT_GT(b.sim->contactCount(), 0);
  const double fBond = b.sim->scene().bonds.fn[0];
  EXPECT_GT(fBond, 0);  // compression
  b.sim->scene().bonds.broken[0] = 1;
  b.sim->step();
  EXPECT_GT(b.sim->scene().particles.fx[1], 0);  // contact force pushes j away
  EXPECT_GT(b.sim->contactCount(), 0);
}

// LAMMPS BPM two-body checks (bpm/spring 'spring_force' and bpm/zero break window) with a
// force-only contact bond: k = 1 N/m, r0 = 1 m, atom 2 pulled at 0.05 m/s, dt 0.01 s.
TEST(BondLaw, LammpsBpmTwoBodySpringAndBreak) {
  Scene s;
  SphereSpec a = sphere({0, 0, 0}, 0.5, 1.0), c = sphere({1.0, 0, 0}, 0.5, 1.0, {0.05, 0, 0});
  a.fixed = FixAll; c.fixed = FixAll;
  s.addSphere(a); s.addSphere(c);
  BondSpec bs; bs.i = 0; bs.j = 1; bs.kind = BondKind::Contact; bs.kn = 1.0; bs.ks = 1.0;
  bs.tensileStrength = 1.0 * 0.003;  // strain 0.003 at r0 = 1
  s.addBond(bs);
  SimulationOptions o = opts(0.01);
  o.forceTimestep = true;
  Simulation sim(std::move(s), linearLaw(1.0, 1.0, 0.0), o);
  sim.run(5);
  const double dr = sim.scene().particles.x[1] - 1.0;
  EXPECT_NEAR(std::abs(sim.scene().particles.fx[1]), 1.0 * dr, 1e-9 * dr);
  sim.run(10);  // t = 0.15 s; strain reaches 0.003 at t = 0.06 s
  ASSERT_EQ(sim.bondBreaks().size(), 1u);
  EXPECT_GT(sim.bondBreaks()[0].time, 0.05 - 1e-12);
  EXPECT_LT(sim.bondBreaks()[0].time, 0.10);
  EXPECT_EQ(sim.scene().particles.fx[1], 0.0);
}

TEST(BondLaw, AgglomerateStrengthsSeededNormal) {
  Scene s;
  for (int k = 0; k < 2001; ++k) s.addSphere(sphere({3e-3 * k, 0, 0}, 1e-3, 2650));
  for (int k = 0; k < 2000; ++k) {
    BondSpec b; b.i = k; b.j = k + 1; b.kn = 1; b.ks = 1; b.agglomerate = k / 2;  // 1000 agglomerates
    s.addBond(b);
  }
  Bonds b1 = s.bonds, b2 = s.bonds, b3 = s.bonds;
  assignAgglomerateStrengths(b1, 1e7, 2e6, 2e7, 4e6, 42);
  assignAgglomerateStrengths(b2, 1e7, 2e6, 2e7, 4e6, 42);
  assignAgglomerateStrengths(b3, 1e7, 2e6, 2e7, 4e6, 43);
  EXPECT_EQ(b1.sigmaC, b2.sigmaC);
  EXPECT_NE(b1.sigmaC, b3.sigmaC);
  double sum = 0, sum2 = 0;
  for (int a = 0; a < 1000; ++a) {
    EXPECT_EQ(b1.sigmaC[2 * a], b1.sigmaC[2 * a + 1]);  // one value per agglomerate
    sum += b1.sigmaC[2 * a];
    sum2 += b1.sigmaC[2 * a] * b1.sigmaC[2 * a];
  }
  const double mean = sum / 1000, sd = std::sqrt(sum2 / 1000 - mean * mean);
  EXPECT_NEAR(mean, 1e7, 4 * 2e6 / std::sqrt(1000.0));
  EXPECT_NEAR(sd, 2e6, 0.1 * 2e6);
  EXPECT_THROW(assignAgglomerateStrengths(b1, -1, 0, 1, 0, 1), grainlab::Error);
}

TEST(BondLaw, BadBondsRejected) {
  Scene s;
  s.addSphere(sphere({0, 0, 0}, 1e-3, 2650));
  BondSpec b; b.i = 0; b.j = 0;
  EXPECT_THROW(s.addBond(b), grainlab::Error);
  b.j = 3;
  EXPECT_THROW(s.addBond(b), grainlab::Error);
}

// The bond loop works in blocks of intact bonds (parallel_bond.cpp): many separate beams of both
// kinds, some broken beforehand and one breaking during the run, must each give what the same beam
// gives alone, and 1 and 2 threads must give bitwise the same bond state.
namespace {
struct ManyBeams {
  std::unique_ptr<Simulation> sim;
};
constexpr int kBeams = 77;  // > 2 blocks, not a multiple of the block size
const Vec3 kVj{1e-3, 2e-4, -1e-4}, kWi{0, 0, 5}, kWj{10, 3, 0};
BondKind kindOf(int k) { return k % 5 == 3 ? BondKind::Contact : BondKind::Parallel; }
bool brokenBefore(int k) { return k % 7 == 2; }
double strengthOf(int k) { return k == 40 ? 5e4 : 1e300; }  // beam 40 breaks in tension (σ ≈ k̄n Δu)

ManyBeams makeMany(int threads, int only = -1) {
  Scene s;
  int nb = 0;
  for (int k = 0; k < kBeams; ++k) {
    if (only >= 0 && k != only) continue;
    const Vec3 o(0, 20 * R * k, 0);
    SphereSpec a = sphere(o, R, 2650, Z, kWi), b = sphere(o + Vec3(2 * R + 1e-9, 0, 0), R, 2650, kVj, kWj);
    a.fixed = FixAll; b.fixed = FixAll;
    const Index ia = s.addSphere(a), ib = s.addSphere(b);
    BondSpec bs;
    bs.i = ia; bs.j = ib; bs.kind = kindOf(k);
    bs.kn = kindOf(k) == BondKind::Parallel ? KN : 1e6;
    bs.ks = kindOf(k) == BondKind::Parallel ? KS : 4e5;
    bs.tensileStrength = strengthOf(k); bs.shearStrength = 1e300;
    s.addBond(bs);
    if (brokenBefore(k)) s.bonds.broken[nb] = 1;
    ++nb;
  }
  SimulationOptions o = opts(1e-7, threads);
  o.forceTimestep = true;
  ManyBeams m;
  m.sim = std::make_unique<Simulation>(std::move(s), linearLaw(1e5, 4e4, 0.5), o);
  return m;
}
}  // namespace

TEST(BondLaw, BlockedLoopMatchesSingleBeamsAndThreads) {
  auto one = makeMany(1), two = makeMany(2);
  one.sim->run(60);
  two.sim->run(60);
  const auto& B1 = one.sim->scene().bonds;
  const auto& B2 = two.sim->scene().bonds;
  // threads: every bond is computed by the same arithmetic, whichever thread or block lane has it
  EXPECT_EQ(B1.fn, B2.fn); EXPECT_EQ(B1.fsx, B2.fsx); EXPECT_EQ(B1.fsy, B2.fsy); EXPECT_EQ(B1.fsz, B2.fsz);
  EXPECT_EQ(B1.mn, B2.mn); EXPECT_EQ(B1.msx, B2.msx); EXPECT_EQ(B1.msy, B2.msy); EXPECT_EQ(B1.msz, B2.msz);
  EXPECT_EQ(B1.broken, B2.broken);
  EXPECT_EQ(one.sim->scene().particles.fx, two.sim->scene().particles.fx);
  ASSERT_EQ(one.sim->bondBreaks().size(), 1u);
  EXPECT_EQ(one.sim->bondBreaks()[0].bond, 40);
  EXPECT_EQ(one.sim->bondBreaks()[0].mode, BreakMode::Tension);
  ASSERT_EQ(two.sim->bondBreaks().size(), 1u);
  EXPECT_EQ(two.sim->bondBreaks()[0].step, one.sim->bondBreaks()[0].step);
  // each beam as if alone (positions differ by an offset, so agree to round-off, not bitwise)
  for (int k : {0, 3, 31, 32, 33, 63, 64, 76}) {
    auto ref = makeMany(1, k);
    ref.sim->run(60);
    const auto& R1 = ref.sim->scene().bonds;
    auto near = [](double a, double b) { return std::abs(a - b) <= 1e-7 * (std::abs(b) + 1e-30) + 1e-18; };
    EXPECT_TRUE(near(B1.fn[k], R1.fn[0])) << "beam " << k << ": " << B1.fn[k] << " vs " << R1.fn[0];
    EXPECT_TRUE(near(B1.fsy[k], R1.fsy[0])) << "beam " << k;
    EXPECT_TRUE(near(B1.fsz[k], R1.fsz[0])) << "beam " << k;
    EXPECT_TRUE(near(B1.mn[k], R1.mn[0])) << "beam " << k;
    EXPECT_TRUE(near(B1.msy[k], R1.msy[0])) << "beam " << k;
    EXPECT_TRUE(near(B1.msz[k], R1.msz[0])) << "beam " << k;
    EXPECT_TRUE(near(one.sim->scene().particles.tz[2 * k + 1], ref.sim->scene().particles.tz[1])) << "beam " << k;
    EXPECT_EQ(B1.broken[k], R1.broken[0]);
  }
  for (int k = 0; k < kBeams; ++k) {
    if (brokenBefore(k)) {  // a bond broken beforehand stays untouched and gives no force
      EXPECT_EQ(B1.fn[k], 0.0);
      EXPECT_EQ(one.sim->scene().particles.fx[2 * k + 1], 0.0);
    } else if (k != 40) {
      EXPECT_NE(B1.fn[k], 0.0) << "beam " << k;
      if (kindOf(k) == BondKind::Contact) EXPECT_EQ(B1.msz[k], 0.0) << "beam " << k;  // force only
      else EXPECT_NE(B1.msz[k], 0.0) << "beam " << k;
    }
  }
}
