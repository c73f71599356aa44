/// @file single_particle.h
/// @brief Single-particle crushing between two platens (seed ch. 6 and 8): load–displacement curve,
/// failure load, tensile strength σ = F/d², and a crushing study over many random agglomerates for the
/// Weibull fit (`grainlab weibull --crush N`).
///
/// The agglomerate lies between a fixed bottom platen touching its lowest sphere and a top platen
/// touching its highest sphere, moving down at `platenVelocity`. Failure: the peak top-platen force
/// before the force falls below `dropFraction` × peak (or the displacement reaches maxStrain × d).
/// Platens have role Platen (platen_friction applies); the wall stiffness is the model's
/// contact.wall_stiffness when > 0 (seed Table 6.1: 2e7 N/m).
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "grainlab/core/csv.h"
#include "grainlab/dem/model.h"
#include "grainlab/packing/agglomerate.h"

namespace grainlab::dem {

struct CrushOptions {
  double platenVelocity = 0.02;  ///< m/s (seed Table 6.1)
  double dropFraction = 0.5;     ///< failure when the force falls below this fraction of the peak
  double maxStrain = 0.3;        ///< stop at this displacement / diameter
  double diameter = 0;           ///< m, d of σ = F/d² (0: bounding-sphere diameter of the agglomerate)
  int threads = 1;
  std::int64_t maxSteps = 50'000'000;
  std::uint64_t seed = 1;        ///< strength draw
  int recordEvery = 50;          ///< steps between curve rows
};

struct CrushResult {
  double diameter = 0;
  double failureForce = 0;       ///< N
  double failureDisplacement = 0;  ///< m
  double tensileStrength = 0;    ///< Pa
  std::size_t spheres = 0, bonds = 0, brokenBonds = 0, tensionBreaks = 0, shearBreaks = 0;
  int fragments = 0;             ///< bond-graph components at the end
  double timestep = 0;
  std::int64_t steps = 0;
  Table curve;                   ///< axial_displacement, top_force, bottom_force, broken_bonds
};

/// Crushes one agglomerate (spheres + bonds) with the model's contact law, [bond] properties (one
/// strength draw for the agglomerate) and effects.
CrushResult crushAgglomerate(const packing::Agglomerate& a, const Model& model, const CrushOptions& options = {});

struct CrushStudyOptions {
  int count = 40;
  double diameterMin = 0.6e-3, diameterMax = 0.8e-3;  ///< m (seed Table 6.1: 0.6–0.8 mm)
  double subRadius = 0;          ///< m; 0: model specimen.sub_radius, else d / 10
  double platenVelocity = 0.02;
  int threads = 1;
  std::uint64_t seed = 1;
  std::function<void(int done, int total)> progress;
};

/// `count` hcp agglomerates of random diameter and random lattice orientation (seeded), each with its
/// own strength draw, crushed one after the other.
std::vector<CrushResult> crushStudy(const Model& model, const CrushStudyOptions& options);

}  // namespace grainlab::dem
