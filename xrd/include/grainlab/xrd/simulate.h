/// @file simulate.h
/// @brief Forward simulation of far-field 3DXRD spots for an omega scan: for grains with known U, position,
/// volume and strain, every reflection (hkl, 2theta, eta, omega, detector pixel), with optional noise.
/// Produces synthetic data sets with known answers (round-trip tests, DEM -> XRD predictions).
///
/// Strained reciprocal lattice: with the sample-frame small strain eps (TENSION-positive, eps = delta d / d0)
/// and F = I + eps, g = F^-T U B0 h. Spots are computed for the grain at its position (Omega S p is the
/// scattering origin), and the reported tth/eta are those an analysis that assumes the grain on the rotation
/// axis would see (as a peak search gives them); correctPositionOffset() recovers the true angles.
#pragma once
#include <grainlab/core/types.h>
#include <grainlab/xrd/crystal.h>
#include <grainlab/xrd/geometry.h>
#include <grainlab/xrd/strain_fit.h>

#include <cstdint>
#include <vector>

namespace grainlab::xrd {

struct SimGrain {
  int id = 0;
  Mat3 U = Mat3::Identity();
  Vec3 position = Vec3::Zero();          ///< sample frame (m)
  double volume = 1e-12;                 ///< m^3 (intensity scale only)
  Mat3 strain = Mat3::Zero();            ///< sample frame, tension-positive tensor
};

struct ScanOptions {
  double wavelength = 0.15358;           ///< angstrom (seed ch. 3-4)
  double omegaMin = -M_PI / 2, omegaMax = M_PI / 2;  ///< radians
  double tthMax = 12 * M_PI / 180;       ///< radians
  Mat3 S = Mat3::Identity();
  Detector detector = seedDetector();
  bool requireOnDetector = true;
  // noise (Gaussian, standard deviations); all zero = exact
  double sigmaPixel = 0;                 ///< detector y and z (pixels)
  double sigmaOmega = 0;                 ///< radians
  std::uint64_t seed = 1;
};

struct Spot {
  int grain = 0;
  Vec3 hkl = Vec3::Zero();
  double tth = 0, eta = 0, omega = 0;    ///< radians, as seen from the rotation axis (after noise)
  double dety = 0, detz = 0;             ///< pixels (after noise)
  Vec3 gTrue = Vec3::Zero();             ///< exact sample-frame g (1/angstrom)
};

/// All spots of the grains in the scan. Throws Value error for invalid lattice/options.
std::vector<Spot> simulateScan(const std::vector<SimGrain>& grains, const Lattice& lattice, SpaceGroup group,
                               const ScanOptions& options);

/// Sample-frame g-vectors of a grain's spots, with position-offset correction for the grain position.
std::vector<GObservation> spotsToObservations(const std::vector<Spot>& spots, int grain, const Vec3& position,
                                              const ScanOptions& options);

}  // namespace grainlab::xrd
