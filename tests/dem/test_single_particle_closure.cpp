// Crushing study with specimen.close_bond_gaps (single_particle.h, packing/bond_closure.h): the bonded
// pairs of the random BPM agglomerate touch when it is crushed (PFC BPM genesis: bonds at contacts, seed
// ch. 6); without it the overlap removal leaves most bonded pairs apart.
#include <gtest/gtest.h>

#include "grainlab/dem/model.h"
#include "grainlab/dem/single_particle.h"

using namespace grainlab;
using namespace grainlab::dem;

TEST(SingleParticle, CloseBondGapsPutsEveryBondAtAContact) {
  Model m;
  m.set("contact.contact_modulus", 280e9);
  m.set("contact.wall_stiffness", 2e7);
  m.set("bond.modulus", 70e9);
  m.set("bond.tensile_strength_mean", 475e6);
  m.set("bond.tensile_strength_sd", 0.0);
  m.set("bond.shear_strength_mean", 475e6);
  m.set("bond.shear_strength_sd", 0.0);
  m.set("time.density_scaling", 1e3);
  CrushStudyOptions o;
  o.count = 1;
  o.diameterMin = o.diameterMax = 0.3e-3;
  o.packing = packing::PackingKind::Random;
  o.rmin = {0.04e-3};
  o.platenVelocity = 0.05;
  Model mp = m;
  mp.set("specimen.close_bond_gaps", 0.0);  // sessions 2-4: overlap removal only
  const auto plain = crushStudy(mp, o);
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_EQ(plain[0].closure.sweeps, 0);
  EXPECT_GT(plain[0].medianBondGap, 1e-3);  // overlap removal alone: the median bond has a gap

  Model mc = m;
  mc.set("specimen.close_bond_gaps", 1.0);
  const auto closed = crushStudy(mc, o);
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_GT(closed[0].closure.sweeps, 0);
  EXPECT_TRUE(closed[0].closure.converged);
  EXPECT_LT(closed[0].medianBondGap, 1e-3);
  EXPECT_GE(closed[0].medianBondGap, 0.0);  // touching, not overlapping (overlap removal runs after)
  // same agglomerate (spheres, bonds, diameter), other geometry of the bonded pairs
  EXPECT_EQ(closed[0].spheres, plain[0].spheres);
  EXPECT_EQ(closed[0].bonds, plain[0].bonds);
  EXPECT_DOUBLE_EQ(closed[0].diameter, plain[0].diameter);
  EXPECT_GT(closed[0].tensileStrength, 0.0);
  EXPECT_GT(closed[0].brokenBonds, 0u);

  // the option without the model key: on by default, off reproduces the plain crush
  const auto viaDefault = crushStudy(m, o);
  EXPECT_LT(viaDefault[0].medianBondGap, 1e-3);
  EXPECT_DOUBLE_EQ(viaDefault[0].tensileStrength, closed[0].tensileStrength);
  CrushStudyOptions off = o;
  off.closeBondGaps = false;
  const auto viaOption = crushStudy(m, off);
  EXPECT_DOUBLE_EQ(viaOption[0].tensileStrength, plain[0].tensileStrength);
  EXPECT_GT(viaOption[0].medianBondGap, 1e-3);
}
