/// @file geometry.h
/// @brief Far-field diffraction geometry: g-vectors from (2theta, eta, omega) (seed Eq. 2.15) and back, the
/// flat-detector model (distance, beam centre, pixel size, tilts) pixel <-> (2theta, eta), wavelength <-> energy.
///
/// Lab frame (seed Fig. 2.9, APS 1-ID, ImageD11/PolyXSim): x along the beam, z up (the omega axis), y completes
/// a right-handed frame. eta is measured from +z (vertical) towards -y. Scattered direction
/// v = [cos2th, -sin2th sin eta, sin2th cos eta]; g_l = (1/lambda)[cos2th - 1, -sin2th sin eta, sin2th cos eta]
/// (Eq. 2.15 without the 2pi, |g| = 1/d). Sample frame: g_s = (Omega S)^T g_l.
/// Angles in radians; wavelength and g in angstrom / 1/angstrom; detector lengths and positions in metres.
#pragma once
#include <grainlab/core/types.h>

#include <array>
#include <optional>

namespace grainlab::xrd {

/// hc = 12.398419843320026 keV angstrom (CODATA 2018).
constexpr double kHcKeVAngstrom = 12.398419843320026;
double energyKeVToWavelength(double keV);
double wavelengthToEnergyKeV(double angstrom);

/// Diffraction angles of one spot.
struct SpotAngles {
  double tth = 0, eta = 0, omega = 0;  ///< radians
};

/// Lab-frame g-vector (1/angstrom, no 2pi) of a spot with angles tth, eta.
Vec3 gLab(double tth, double eta, double wavelength);
/// Sample-frame g-vector: g_s = (Omega(omega) S)^T g_l.
Vec3 gSample(const SpotAngles& a, double wavelength, const Mat3& S = Mat3::Identity());
/// Angles at which the sample-frame vector g_s diffracts: 0, 1 or 2 solutions (omega in (-pi, pi]).
/// Empty when |g| lambda / 2 > 1 or g_s is (nearly) parallel to the rotation axis so the Bragg condition is
/// never met.
std::vector<SpotAngles> anglesFromG(const Vec3& gSample, double wavelength, const Mat3& S = Mat3::Identity());

/// Flat detector, PolyXSim geometry: plane through (distance, 0, 0) with normal R e_x,
/// R = Rx(tiltX) Ry(tiltY) Rz(tiltZ); pixel (dety, detz) = (R e_y . L / ySize + yCenter, R e_z . L / zSize + zCenter),
/// L = point - (distance, 0, 0). The grain at sample position p scatters from Omega p.
struct Detector {
  double distance = 1.593;        ///< sample-detector distance (m)
  double yCenter = 1023.5;        ///< beam centre (pixels)
  double zCenter = 1023.5;
  double ySize = 200e-6;          ///< pixel size (m)
  double zSize = 200e-6;
  double tiltX = 0, tiltY = 0, tiltZ = 0;  ///< radians
  int nY = 2048, nZ = 2048;       ///< pixels (for the on-detector test)

  void validate() const;
  Mat3 tiltRotation() const;
  /// Pixel hit by direction (tth, eta) scattered from lab point origin; nullopt if the ray misses the plane.
  std::optional<std::array<double, 2>> pixel(double tth, double eta, const Vec3& originLab = Vec3::Zero()) const;
  /// (tth, eta) of the ray from originLab to pixel (dety, detz).
  std::array<double, 2> angles(double dety, double detz, const Vec3& originLab = Vec3::Zero()) const;
  /// Lab-frame point of a pixel.
  Vec3 point(double dety, double detz) const;
  bool onDetector(double dety, double detz) const {
    return dety >= -0.5 && dety <= nY - 0.5 && detz >= -0.5 && detz <= nZ - 0.5;
  }
};

/// The detector of the seed's chapters 3-4 (APS 1-ID, GE 41RT 2048^2 x 200 um at 1593 mm; 80.725 keV).
Detector seedDetector();

/// Position-offset correction (seed ch. 3): a spot whose (tth, eta) were computed for a grain on the rotation
/// axis is re-computed for a grain at sample position `position` (m): the detector point is kept, the ray
/// starts at Omega(omega) S position.
SpotAngles correctPositionOffset(const SpotAngles& a, const Detector& det, const Vec3& position,
                                 const Mat3& S = Mat3::Identity());

}  // namespace grainlab::xrd
