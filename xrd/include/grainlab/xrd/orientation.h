/// @file orientation.h
/// @brief Grain orientation U (Fable: crystal frame {x||a*, z||c} -> sample frame), Bunge Euler angles
/// (seed Eq. 2.10), the omega rotation (Eq. 2.9), the sample tilt S, misorientation under the crystal's proper
/// rotations (6 for point group 32), Rodrigues vectors in the fundamental zone and orientation paths.
///
/// Chain of frames (seed Eq. 2.8/2.14): g_l = Omega S U B h. Angles in radians unless a name says Deg.
#pragma once
#include <grainlab/core/types.h>

#include <vector>

namespace grainlab::xrd {

/// Bunge Euler angles (radians): U = Rz(phi1) Rx(Phi) Rz(phi2), seed Eq. 2.10 (xfab euler_to_u).
struct Euler {
  double phi1 = 0, Phi = 0, phi2 = 0;
};
Mat3 eulerToU(const Euler& e);
/// Inverse of eulerToU: phi1, phi2 in [0, 2pi), Phi in [0, pi]. At Phi = 0 or pi (gimbal lock) phi2 = 0.
/// Throws Value error if U is not a proper rotation (|U^T U - I| > 1e-6 or det < 0).
Euler uToEuler(const Mat3& U);
/// Omega rotation about the lab z axis (seed Eq. 2.9): [[cos w, -sin w, 0], [sin w, cos w, 0], [0, 0, 1]].
Mat3 omegaMatrix(double omega);
/// Sample tilt S = Rx(tiltX) Ry(tiltY) (small tilts of the sample on the rotation stage; S = I without tilt).
Mat3 tiltMatrix(double tiltX, double tiltY);
/// Rotation angle of a rotation matrix (radians, [0, pi]); robust near 0 and pi.
double rotationAngle(const Mat3& R);
/// Nearest proper rotation (polar decomposition via SVD).
Mat3 orthonormalize(const Mat3& M);

/// Rodrigues vector rho = axis * tan(angle / 2) of a rotation matrix (infinite at 180 deg: returned large).
Vec3 rodrigues(const Mat3& U);
Mat3 fromRodrigues(const Vec3& rho);

/// Misorientation between U1 and U2 (both crystal -> sample) under the proper rotations `sym` (crystal frame):
/// min over O of angle(U1^T U2 O). Radians.
double misorientation(const Mat3& U1, const Mat3& U2, const std::vector<Mat3>& sym);
/// The symmetry-equivalent U O with the smallest rotation angle: its Rodrigues vector lies in the fundamental
/// zone (for 32: |rho . c| <= tan 30 deg, |rho . a_k| <= 1 for the three 2-fold axes). Idempotent.
Mat3 reduceToFundamentalZone(const Mat3& U, const std::vector<Mat3>& sym);
/// True if U's Rodrigues vector is in the fundamental zone (no equivalent with a smaller angle, tol radians).
bool inFundamentalZone(const Mat3& U, const std::vector<Mat3>& sym, double tol = 1e-9);

/// One step of an orientation path (seed Fig. 3.7).
struct PathStep {
  Mat3 U;                   ///< equivalent chosen closest to the previous step (no symmetry jumps)
  Vec3 rodrigues;           ///< of U
  double fromStart = 0;     ///< misorientation to the first step (radians)
  double fromPrevious = 0;  ///< misorientation to the previous step (radians)
};
/// Follows a grain across load steps: the first U is reduced to the fundamental zone, each later U is replaced
/// by its symmetry equivalent closest to the previous one.
std::vector<PathStep> orientationPath(const std::vector<Mat3>& Us, const std::vector<Mat3>& sym);

}  // namespace grainlab::xrd
