/// @file random_packing.h
/// @brief Random dense BPM agglomerate template (Potyondy & Cundall 2004; seed ch. 6-7).
///
/// Procedure (seed ch. 7, steps i-iii):
///  1. N = round((1 - n) V / <4/3 pi r^3>) spheres, radii uniform in [Rmin, Rmax] (<r^3> =
///     (Rmax^4 - Rmin^4) / (4 (Rmax - Rmin))), porosity n = 0.35 (void ratio 0.54), centres uniform at
///     random inside the container (a sphere or any grain Shape), radii first at `initialScale`.
///  2. Isotropic radius expansion to the final radii in `expansionSteps` steps; after each step an
///     overlap-relaxation solver (Jacobi: each overlapping pair moves apart by half its overlap times
///     `relaxation`; a sphere sticking out of the container moves back along the SDF gradient) runs up to
///     `relaxIterations` sweeps or until the largest overlap is below `overlapTolerance` * Rmin.
///  2b. Isotropic compression by a uniform radius change: while the relaxation cannot bring the largest
///     overlap below `maxResidualOverlap` * Rmin, all radii shrink by 1 % and the solver runs again.
///  3. Floater elimination: a sphere with fewer than `minContacts` contacts (gap <= contactTolerance *
///     min(r_i, r_j)) is expanded by 2 % and pushed out of its overlaps (all other spheres fixed), repeated
///     until it has `minContacts` contacts; its radius may grow up to `maxFloaterGrowth` times; a sphere
///     that still floats is removed (Fidelity::spheresDropped counts it). Passes repeat until no floater.
/// Bonds: between contacts (same tolerance); connectivity fix as for the lattice packings.
#pragma once
#include <cstdint>
#include <vector>

#include "grainlab/packing/agglomerate.h"
#include "grainlab/packing/bonds.h"
#include "grainlab/packing/shape.h"

namespace grainlab::packing {

/// How step 1 sets the sphere count.
enum class RandomCountRule {
  MeanSphereVolume,  ///< N = (1 - n) V / (4/3 pi <r^3>), radii uniform in [Rmin, Rmax] (Potyondy & Cundall)
  MinRadius,         ///< N = (1 - n) V / (4/3 pi Rmin^3): reproduces the seed's SSP_2 / SSP_3 counts
                     ///< (129, 198) exactly and SSP_1 / SSP_4 (69, 281) to 66 / 306; the isotropic
                     ///< compression (step 2b) then scales the radii down uniformly
};

struct RandomPackingOptions {
  double rmin = 0;                 ///< m (> 0)
  double rmax = 0;                 ///< m (>= rmin; 0 = 1.2 * rmin, the seed's ratio)
  double porosity = 0.35;          ///< generation porosity (void ratio 0.54), in [0.05, 0.95]
  std::size_t count = 0;           ///< sphere count; 0 = from the porosity by `countRule`
  RandomCountRule countRule = RandomCountRule::MeanSphereVolume;
  double initialScale = 0.5;       ///< radii at generation, fraction of the final radii (0, 1]
  int expansionSteps = 10;
  int relaxIterations = 200;
  double relaxation = 0.8;         ///< fraction of the overlap removed per sweep (0, 1]
  double overlapTolerance = 0.01;  ///< stop relaxing when max overlap < this * Rmin
  double maxResidualOverlap = 0.05;  ///< isotropic compression: shrink radii until max overlap < this * Rmin
  int minContacts = 3;
  double contactTolerance = 0.02;  ///< contact / bond when gap <= this * min(r_i, r_j)
  double maxFloaterGrowth = 1.5;   ///< floater radius may grow up to this factor
  std::uint64_t seed = 1;
  double bondRadiusMultiplier = 1.0;
  double bondGapTolerance = 0.02;  ///< bonds (usually = contactTolerance)
  ConnectivityFix fix = ConnectivityFix::Reconnect;
  std::size_t maxSpheres = 20000;  ///< Value error above this (the solver is O(N) per sweep but slow)
};

/// Random BPM agglomerate filling `container` (Agglomerate::kind = Random). Fidelity: counts,
/// coordination and volumes are filled (lattice volume = sphere volume); call computeFidelity for the
/// surface distances.
Agglomerate packRandom(const Shape& container, const RandomPackingOptions& options);

/// Sphere count of step 1 for a container volume V.
double randomPackingExpectedCount(double volume, double rmin, double rmax, double porosity,
                                  RandomCountRule rule = RandomCountRule::MeanSphereVolume);

/// A reusable template: an agglomerate normalised to a container of radius 1 centred at the origin.
struct RandomTemplate {
  Agglomerate agglomerate;  ///< centres / radii in units of the container radius
};

/// Builds a template in a sphere of diameter D (radii rmin, rmax given for that D), normalised.
RandomTemplate makeRandomTemplate(double diameter, const RandomPackingOptions& options);
/// Places a template: rotated by `rotation`, scaled to `radius` (m), centred at `center`.
Agglomerate placeTemplate(const RandomTemplate& t, const Vec3& center, double radius, const Quat& rotation);
/// Template files: spheres.csv + bonds.csv of the normalised template in `dir` (reuse across runs).
void writeTemplate(const std::string& dir, const RandomTemplate& t);
RandomTemplate readTemplate(const std::string& dir);

}  // namespace grainlab::packing
