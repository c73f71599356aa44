// Scan-built specimens with the random BPM template (SpecimenOptions::agglomerateTemplate = "random"):
// one template for the specimen, the same sphere count in every grain, sub-spheres inside each grain's
// sphere, every agglomerate with its grain's mass and a connected bond graph.
#include <gtest/gtest.h>

#include <cmath>

#include "grainlab/core/error.h"
#include "grainlab/dem/specimen.h"
#include "grainlab/dem/tracking.h"

using namespace grainlab;
using namespace grainlab::dem;

namespace {
Scan threeGrains() {
  Scan s;
  s.file = "scan_000.csv";
  s.ids = {10, 11, 12};
  s.positions = {Vec3(0, 0, 1e-3), Vec3(1e-3, 0, 1e-3), Vec3(0, 1e-3, 1.1e-3)};
  s.radii = {0.40e-3, 0.45e-3, 0.35e-3};
  return s;
}
}  // namespace

TEST(SpecimenRandom, SameTemplateInEveryGrainScaledToItsRadius) {
  const Scan scan = threeGrains();
  SpecimenGeometry geo;
  geo.radius = 3e-3;
  geo.height = 3e-3;
  SpecimenOptions o;
  o.agglomerates = true;
  o.agglomerateTemplate = "random";
  o.subRadius = 0.06e-3;
  o.rmaxOverRmin = 1.2;
  o.density = 2650;
  o.bondTemplate.kind = BondKind::Parallel;
  o.bondTemplate.kn = 7e14;
  o.bondTemplate.ks = 3e14;
  const Specimen sp = buildSpecimen(scan, geo, o);
  ASSERT_EQ(sp.grainCount(), 3u);
  const auto& P = sp.scene.particles;
  const std::size_t n0 = sp.members[0].size();
  EXPECT_GT(n0, 30u);
  const double meanR = (0.40e-3 + 0.45e-3 + 0.35e-3) / 3;
  for (std::size_t g = 0; g < 3; ++g) {
    EXPECT_EQ(sp.members[g].size(), n0) << "grain " << g;  // one template
    EXPECT_GT(sp.initialBonds[g], n0) << "grain " << g;    // bonded (coordination > 2)
    double mass = 0, rmin = 1e9, rmax = 0;
    for (auto id : sp.members[g]) {
      const Vec3 p(P.x[id], P.y[id], P.z[id]);
      const double r = P.radius[id];
      EXPECT_LE((p - scan.positions[g]).norm() + r, scan.radii[g] * (1 + 1e-9));
      mass += P.mass[id];
      rmin = std::min(rmin, r), rmax = std::max(rmax, r);
    }
    EXPECT_NEAR(mass, 2650 * 4.0 / 3.0 * M_PI * std::pow(scan.radii[g], 3), 1e-9 * mass);
    // radii scale with the grain radius; the template's are within [Rmin, Rmax] at the mean radius
    // (BPM's final uniform radius scale may take them up to ~12 % below Rmin, docs/packing.md)
    const double s = scan.radii[g] / meanR;
    EXPECT_GE(rmin, 0.80 * 0.06e-3 * s);
    EXPECT_LE(rmax, 1.2 * 0.06e-3 * s * (1 + 1e-9));
    EXPECT_LE(rmax / rmin, 1.25);  // 1.2, plus the few per cent removeInitialOverlaps takes off
  }
  // bond graph of each grain is one piece
  std::vector<Index> all(P.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = static_cast<Index>(k);
  std::vector<int> label;
  EXPECT_EQ(bondComponents(sp.scene.bonds, all, label), 3);
}

TEST(SpecimenRandom, RefusesTooLargeSpheresAndUnknownTemplates) {
  const Scan scan = threeGrains();
  SpecimenGeometry geo;
  geo.radius = 3e-3;
  geo.height = 3e-3;
  SpecimenOptions o;
  o.agglomerates = true;
  o.agglomerateTemplate = "random";
  o.subRadius = 0.2e-3;
  EXPECT_THROW(buildSpecimen(scan, geo, o), Error);
  o.subRadius = 0.06e-3;
  o.agglomerateTemplate = "cubicle";
  try {
    buildSpecimen(scan, geo, o);
    FAIL() << "unknown template accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Value);
    EXPECT_NE(std::string(e.what()).find("cubicle"), std::string::npos);
  }
}

TEST(SpecimenRandom, InitialOverlapsRemovedSoBondedSpheresStartAtRest) {
  packing::Agglomerate a;
  a.centers = {Vec3(0, 0, 0), Vec3(1.9, 0, 0), Vec3(0, 2.5, 0), Vec3(3.8, 0, 0)};
  a.radii = {1.0, 1.0, 1.0, 1.0};  // 0-1 and 1-3 overlap by 0.1; 0-2 has a gap
  const double worst = removeInitialOverlaps(a);
  EXPECT_NEAR(worst, 0.05, 1e-12);
  EXPECT_NEAR(a.radii[0], 0.95, 1e-12);
  EXPECT_NEAR(a.radii[1], 0.95, 1e-12);
  EXPECT_NEAR(a.radii[2], 1.0, 1e-12);
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = i + 1; j < 4; ++j)
      EXPECT_GE((a.centers[i] - a.centers[j]).norm(), a.radii[i] + a.radii[j] - 1e-12) << i << "-" << j;
}

// SpecimenOptions::closeBondGaps (model specimen.close_bond_gaps, default 1 through makeSpecimenOptions): the
// template's bonded pairs touch (PFC genesis: bonds at contacts), instead of the ~85 % left apart by the
// overlap removal alone.
TEST(SpecimenRandom, CloseBondGapsPutsTheTemplateBondsAtContacts) {
  const Scan scan = threeGrains();
  SpecimenGeometry geo;
  geo.radius = 3e-3;
  geo.height = 3e-3;
  SpecimenOptions o;
  o.agglomerates = true;
  o.agglomerateTemplate = "random";
  o.subRadius = 0.06e-3;
  o.bondTemplate.kind = BondKind::Parallel;
  o.bondTemplate.kn = 7e14;
  o.bondTemplate.ks = 3e14;
  auto touchingShare = [&](bool close) {
    o.closeBondGaps = close;
    const Specimen sp = buildSpecimen(scan, geo, o);
    const auto& P = sp.scene.particles;
    const auto& B = sp.scene.bonds;
    std::size_t touching = 0;
    for (std::size_t b = 0; b < B.size(); ++b) {
      const Index i = B.i[b], j = B.j[b];
      const double dist = std::sqrt(std::pow(P.x[i] - P.x[j], 2) + std::pow(P.y[i] - P.y[j], 2) + std::pow(P.z[i] - P.z[j], 2));
      const double gap = dist - P.radius[i] - P.radius[j];
      if (std::abs(gap) < 1e-3 * std::min(P.radius[i], P.radius[j])) ++touching;
    }
    return static_cast<double>(touching) / static_cast<double>(B.size());
  };
  const double open = touchingShare(false), closed = touchingShare(true);
  EXPECT_LT(open, 0.5);
  EXPECT_GT(closed, 0.95);
  std::printf("bonded pairs touching: %.3f without closure, %.3f with\n", open, closed);
}
