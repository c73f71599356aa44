/// @file crystal.h
/// @brief Crystal lattice: direct/reciprocal bases, the Fable/ImageD11 B matrix (seed Eq. 2.12), d-spacings,
/// allowed reflections with multiplicities (quartz P3_2 21) and ring lists up to a 2theta.
///
/// Units: lattice lengths in angstrom, angles in degrees (as in every crystallographic file); reciprocal
/// quantities in 1/angstrom WITHOUT the 2*pi factor (|g| = 1/d, ImageD11 convention). Strains are ratios and
/// do not depend on this choice.
#pragma once
#include <grainlab/core/types.h>

#include <string>
#include <vector>

namespace grainlab::xrd {

/// Unit cell. Lengths in angstrom, angles in degrees.
struct Lattice {
  double a = 0, b = 0, c = 0;
  double alpha = 90, beta = 90, gamma = 90;

  /// Throws grainlab::Error (Value) naming the field when a length is not positive/finite, an angle is not
  /// in (0,180) or the angles cannot close a cell (non-positive volume).
  void validate(const std::string& source = {}) const;
  /// Cell volume (angstrom^3).
  double volume() const;
  /// Reciprocal cell (a*, b*, c* in 1/angstrom without 2pi; alpha*, beta*, gamma* in degrees).
  Lattice reciprocal() const;
  /// Parses "a,b,c,alpha,beta,gamma" (comma separated, 6 numbers) and validates; errors name `field`.
  static Lattice parse(const std::string& text, const std::string& field = "lattice");
};

/// alpha-quartz at room temperature (seed Table/xrd_experiment_geometry.csv): a = 4.916, c = 5.4054 angstrom.
Lattice quartzLattice();

/// B matrix of seed Eq. 2.12 (Fable/ImageD11 convention): g_c = B h, crystal Cartesian frame with x || a*,
/// z || c (for hexagonal cells). Upper triangular, no 2pi: |B h| = 1/d_hkl.
Mat3 bMatrix(const Lattice& lattice);
/// Lattice parameters from a B matrix (inverse of bMatrix; B need not be triangular: uses the metric B^T B).
Lattice latticeFromB(const Mat3& B);
/// Direct basis: columns are a, b, c expressed in the Fable crystal Cartesian frame (= B^-T).
Mat3 directBasis(const Lattice& lattice);
/// d-spacing of (h k l) in angstrom. Throws Value error for (0 0 0).
double dSpacing(const Lattice& lattice, const Vec3& hkl);
/// Change-of-basis R from the real crystal Cartesian frame {x || a, z || c} (IEEE, used by elastic constants)
/// to the Fable frame {x || a*, z || c*}: v_fable = R v_real. For hexagonal cells R is a 30 degree rotation
/// about c (seed ch. 3: stiffness rotated to the sample through U R).
Mat3 realToReciprocalFrame(const Lattice& lattice);

/// Space groups with reflection conditions implemented.
enum class SpaceGroup {
  P1,        ///< no condition
  P3221,     ///< alpha-quartz (also P3121): 0 0 0 l only with l = 3n
  Fm3m,      ///< face-centred cubic: h,k,l all even or all odd
  Im3m,      ///< body-centred cubic: h+k+l even
};
/// The Laue (centrosymmetric point) group used to merge equivalent reflections: -3m1 for P3221/P3121,
/// m-3m for the cubic groups, -1 for P1. Returned as 3x3 Cartesian rotations/roto-inversions in the
/// Fable crystal frame of `lattice`.
std::vector<Mat3> laueGroup(SpaceGroup group, const Lattice& lattice);
/// Proper rotations of the crystal point group in the Fable crystal frame: the 6 of point group 32 for
/// P3221 (3-fold about c, 2-fold axes along a, b, a+b: NOT along a*), the 24 of 432 for cubic groups, {I} for P1.
std::vector<Mat3> properRotations(SpaceGroup group, const Lattice& lattice);
/// Closes a set of generator matrices under multiplication (tolerance 1e-9).
std::vector<Mat3> generateGroup(const std::vector<Mat3>& generators);
/// True if reflection (h k l) is allowed by the space-group reflection conditions.
bool isAllowed(SpaceGroup group, int h, int k, int l);

/// A family of symmetry-equivalent reflections.
struct ReflectionFamily {
  Vec3 hkl;                        ///< representative (largest h, then k, then l)
  std::vector<Vec3> members;       ///< all equivalents (size = multiplicity), Friedel mates included
  double d = 0;                    ///< d-spacing (angstrom)
  double tth = 0;                  ///< 2theta at the wavelength asked (degrees)
  int multiplicity() const { return static_cast<int>(members.size()); }
};
/// A ring: all families with the same d (within 1e-6 relative). r{10-11} and z{01-11} of quartz share a ring.
struct Ring {
  double d = 0, tth = 0;
  std::vector<ReflectionFamily> families;
  int multiplicity() const;
};

/// All allowed reflections with 0 < 2theta <= tthMaxDeg at `wavelength` (angstrom), grouped in families
/// (orbits of the Laue group) and sorted by increasing 2theta. Throws Value error on bad arguments.
std::vector<ReflectionFamily> reflectionFamilies(const Lattice& lattice, SpaceGroup group, double wavelength,
                                                 double tthMaxDeg);
/// Families grouped into rings of equal d.
std::vector<Ring> ringList(const Lattice& lattice, SpaceGroup group, double wavelength, double tthMaxDeg);

}  // namespace grainlab::xrd
