/// @file strain_fit.h
/// @brief Grain-averaged lattice strain by least squares from N >= 6 g-vectors (seed Eqs. 3.2-3.8), with the
/// 6x6 covariance, outlier rejection (mis-indexed g-vectors), optional Friedel-pair averaging, results in the
/// sample and crystal frames; and the UB-matrix fit (orientation + finite strain) used by ImageD11.
///
/// Projected strain of g-vector i with reference g_i0 = U B0 h_i (B0 from the unstrained lattice):
///   compression-positive (seed Eq. 3.3, default): eps_i = (|g_i| - |g_i0|) / |g_i0|
///   tension-positive (ImageD11, materials science): eps_i = (d_i - d_0) / d_0 = |g_i0| / |g_i| - 1
/// and eps_i = n_i^T eps n_i with n_i = g_i / |g_i| (Eq. 3.2). The rows of A are
/// [l^2, m^2, n^2, 2lm, 2ln, 2mn] (Eq. 3.7), the unknowns the TENSOR components
/// [exx, eyy, ezz, exy, exz, eyz] (shear not engineering).
#pragma once
#include <grainlab/core/types.h>

#include <Eigen/Core>
#include <string>
#include <vector>

namespace grainlab::xrd {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

enum class SignConvention {
  CompressionPositive,  ///< geotechnical, seed Eq. 3.3 (default)
  TensionPositive,      ///< materials science, eps = delta d / d0 (ImageD11)
};
const char* signConventionName(SignConvention s);   ///< "compression-positive" / "tension-positive"
SignConvention parseSignConvention(const std::string& text);  ///< throws Value error on other names

/// One measured g-vector: Miller indices and the sample-frame vector (1/angstrom, no 2pi).
struct GObservation {
  Vec3 hkl = Vec3::Zero();
  Vec3 g = Vec3::Zero();
  double weight = 1.0;  ///< relative weight (1 / variance ratio); > 0
};

struct StrainFitOptions {
  SignConvention sign = SignConvention::CompressionPositive;
  /// |eps_i| above this marks a g-vector as mis-indexed; if the MEDIAN |eps_i| exceeds it the reference lattice
  /// (or wavelength) is wrong and the fit throws.
  double maxAbsStrain = 0.01;
  /// Angle between g_i and U B0 h_i above which the g-vector is mis-indexed (degrees); <= 0 disables.
  double maxAngleDeg = 2.0;
  /// Iterative rejection of |residual| > outlierSigma * robust sigma (1.4826 MAD); <= 0 disables.
  double outlierSigma = 4.0;
  int maxIterations = 10;
  /// Weight each projected strain by |g0|^2 (in addition to GObservation::weight): for errors dominated by the
  /// spot position on the detector, sigma(eps_i) = sigma(2theta) / (2 tan theta) ~ 1 / |g|, so |g|^2 is the
  /// inverse-variance weight. false = the seed's plain least squares.
  bool weightByG2 = true;
  /// Replace each (h k l) / (-h -k -l) pair by one observation: mean length, mean (anti-parallel) direction.
  bool friedelAverage = false;
  /// Smallest/largest eigenvalue of A^T W A below this: the directions do not fix all 6 components.
  double minConditionRatio = 1e-8;
};

struct StrainFitResult {
  SignConvention sign = SignConvention::CompressionPositive;
  Vector6 strainSampleVoigt = Vector6::Zero();  ///< [exx, eyy, ezz, exy, exz, eyz] sample frame (tensor comps)
  Matrix6 covariance = Matrix6::Zero();         ///< of strainSampleVoigt
  Mat3 strainSample = Mat3::Zero();
  Mat3 strainCrystal = Mat3::Zero();            ///< Fable crystal frame (x || a*): U^T eps U
  Matrix6 covarianceCrystal = Matrix6::Zero();
  int nInput = 0, nUsed = 0;                    ///< after Friedel merging: nInput observations, nUsed kept
  std::vector<char> used;                       ///< per (merged) observation
  double rmsResidual = 0;                       ///< of the used projected strains
  bool covarianceEstimated = false;             ///< false when nUsed == 6 (no redundancy)
};

/// Fits the grain-averaged strain. `U` is the grain orientation (crystal -> sample), `B0` the unstrained B.
/// Throws grainlab::Error: Value for NaN/Inf input, fewer than 6 g-vectors, a wrong reference lattice;
/// Numerical when the used directions do not determine all 6 components (collinear / coplanar g-vectors).
StrainFitResult fitStrain(const std::vector<GObservation>& obs, const Mat3& U, const Mat3& B0,
                          const StrainFitOptions& options = {});

/// Rotates a Voigt-ordered [xx,yy,zz,xy,xz,yz] symmetric tensor covariance/vector by R (t' = R t R^T).
Matrix6 tensorRotationVoigt(const Mat3& R);  ///< linear map on [xx,yy,zz,xy,xz,yz] tensor components
Vector6 toVoigt(const Mat3& t);              ///< [t00,t11,t22,t01,t02,t12]
Mat3 fromVoigt(const Vector6& v);

/// Least-squares UB from indexed g-vectors: UB = (sum g h^T)(sum h h^T)^-1. Throws like fitStrain.
Mat3 fitUB(const std::vector<GObservation>& obs);
/// UB = U B with U a rotation and B upper triangular with positive diagonal (Fable convention, QR).
void decomposeUB(const Mat3& UB, Mat3& U, Mat3& B);
/// Orientation from a fitted UB: the rotation of the polar decomposition of UB B0^-1 = (I + eps)^-1 U
/// (exact for a symmetric sample-frame strain eps, unlike the QR U of decomposeUB).
Mat3 orientationFromUB(const Mat3& UB, const Mat3& B0);
/// Finite (Biot) strain of a UB relative to B0, tension-positive: F = (UB)^-T B0^T;
/// crystal frame E = sqrt(F^T F) - I, sample frame e = sqrt(F F^T) - I.
void ubStrain(const Mat3& UB, const Mat3& B0, Mat3& strainCrystal, Mat3& strainSample);

}  // namespace grainlab::xrd
