/// @file motion_bound.h
/// @brief Cramer-Rao lower bound of the rigid motion measured between two noisy scans of an
/// ellipsoidal grain: what precision any unbiased tracker can reach at a given SNR, blur and size.
///
/// Model: grey f = C * Phi(d / sigmaE) across the surface (d signed distance, Phi the normal CDF),
/// white Gaussian noise of std sigmaN per voxel, unit voxels. A rigid motion (omega, t) moves the
/// surface point p along its normal n by J . (omega, t), J = [p x n, n], so the Fisher information
/// of one scan is F = C^2 / (2 sqrt(pi) sigmaE sigmaN^2) * int_S J J^T dA (the edge profile gives
/// int (df/dd)^2 dd = C^2 / (2 sqrt(pi) sigmaE)). The motion between two scans, each with its own
/// noise, has covariance >= 2 F^-1. Contacts with neighbours only lower the information.
#pragma once
#include <Eigen/Core>

#include "grainlab/core/types.h"

namespace grainlab::imaging {

/// 6x6 lower bound of the covariance of (rotation vector [rad], translation [voxels]) of the motion
/// between two scans of an ellipsoid with semi-axes `semiAxes` (voxels, body frame), contrast
/// `contrast`, noise std `noiseSigma` and edge blur `edgeSigma` (voxels; PSF and partial volume:
/// sqrt(psf^2 + 1/12)). Surface quadrature on nu x 2nu (theta, phi) cells. Value error for
/// non-positive arguments. Rotation about a symmetry axis of a spheroid (or any rotation of a
/// sphere) carries no information: a 1e-12 trace ridge gives such directions a huge variance.
Eigen::Matrix<double, 6, 6> ellipsoidMotionBound(const Vec3& semiAxes, double contrast, double noiseSigma, double edgeSigma,
                                                 int nu = 200);

}  // namespace grainlab::imaging
