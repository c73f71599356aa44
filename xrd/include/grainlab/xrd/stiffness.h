/// @file stiffness.h
/// @brief Single-crystal elastic stiffness (quartz: Heyliger, Ledbetter & Kim 2003), rotation to the sample
/// frame through U R (R: real {x||a} -> reciprocal {x||a*} Cartesian frame, 30 degrees about c for quartz),
/// stress sigma = C eps with uncertainty propagation, and the inverse (compliance) used by the DEM bridge.
///
/// Voigt order [11, 22, 33, 23, 13, 12] with ENGINEERING shear strains (gamma = 2 eps) in the 6x6 matrices,
/// as in every elastic-constant table. Public functions take and return TENSOR components in the order of
/// strain_fit.h, [xx, yy, zz, xy, xz, yz], so there is no factor 2 to forget.
///
/// Quartz constants (GPa, Heyliger 2003, as tabulated in MSAT MS_elasticDB): C11 87.17, C12 6.61, C13 12.02,
/// C14 -18.23, C33 105.80, C44 58.27, C66 = (C11 - C12)/2 = 40.28; trigonal (class 32) pattern
/// C24 = -C14, C56 = C14. The sign of C14 depends on the frame: it is NEGATIVE for the IEEE-type frame
/// x || a, z || c used here (right-handed alpha-quartz); rotating the frame by 60 or 180 degrees about c
/// flips it, and using it in the x || a* frame without R (the 30-degree pitfall) turns C14 into a C15-type
/// term: always pass through realToReciprocalFrame().
#pragma once
#include <grainlab/core/types.h>
#include <grainlab/xrd/strain_fit.h>

#include <string>

namespace grainlab::xrd {

/// Frame of a stiffness matrix.
enum class ElasticFrame {
  RealCartesian,        ///< x || a, z || c (IEEE; quartz tables)
  ReciprocalCartesian,  ///< Fable crystal frame x || a* (ImageD11 eps_sig)
};

struct Stiffness {
  Matrix6 C = Matrix6::Zero();  ///< Pa, Voigt, engineering shear
  ElasticFrame frame = ElasticFrame::RealCartesian;
  std::string name;
};

/// Heyliger et al. (2003) alpha-quartz, Pa.
Stiffness quartzHeyliger2003();
/// McSkimin et al. (1965) alpha-quartz at 25 C, Pa (for comparison).
Stiffness quartzMcSkimin();
/// Trigonal (32, 3m, -3m) stiffness from its 6 independent constants (C66 = (C11 - C12)/2).
Matrix6 trigonalStiffness(double c11, double c12, double c13, double c14, double c33, double c44);
/// Cubic stiffness.
Matrix6 cubicStiffness(double c11, double c12, double c44);
/// Throws Value error if C is not symmetric positive definite.
void validateStiffness(const Matrix6& C, const std::string& name = "stiffness");

/// Rotates a Voigt stiffness (engineering shear) by the rotation Q (new = Q old): C' = K C K^T (Bond matrix).
Matrix6 rotateStiffness(const Matrix6& C, const Mat3& Q);

/// The 6x6 linear map M with sigma_sample = M eps_sample, both as tensor components [xx,yy,zz,xy,xz,yz]:
/// stiffness rotated into the sample frame through U (crystal Fable frame -> sample) and, for RealCartesian
/// constants, R = realToReciprocalFrame(lattice).
Matrix6 sampleStiffnessMap(const Stiffness& s, const Mat3& U, const Mat3& R);

struct StressResult {
  Vector6 stress = Vector6::Zero();          ///< Pa, [xx,yy,zz,xy,xz,yz] sample frame
  Matrix6 covariance = Matrix6::Zero();      ///< Pa^2
  Vector6 sigma() const { return covariance.diagonal().cwiseMax(0).cwiseSqrt(); }
};
/// sigma = C(U R) eps with covariance M Cov_eps M^T. The sign convention of the stress is that of the strain.
StressResult stressFromStrain(const Vector6& strainSample, const Matrix6& strainCovariance, const Stiffness& s,
                              const Mat3& U, const Mat3& R);
/// eps = C(U R)^-1 sigma (tensor components, sample frame).
Vector6 strainFromStress(const Vector6& stressSample, const Stiffness& s, const Mat3& U, const Mat3& R);

}  // namespace grainlab::xrd
