#include <grainlab/xrd/stiffness.h>

#include <grainlab/core/error.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

namespace grainlab::xrd {

Matrix6 trigonalStiffness(double c11, double c12, double c13, double c14, double c33, double c44) {
  const double c66 = 0.5 * (c11 - c12);
  Matrix6 C;
  C << c11, c12, c13, c14, 0, 0,  //
      c12, c11, c13, -c14, 0, 0,   //
      c13, c13, c33, 0, 0, 0,      //
      c14, -c14, 0, c44, 0, 0,     //
      0, 0, 0, 0, c44, c14,        //
      0, 0, 0, 0, c14, c66;
  return C;
}

Matrix6 cubicStiffness(double c11, double c12, double c44) {
  Matrix6 C = Matrix6::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C(i, j) = i == j ? c11 : c12;
  for (int i = 3; i < 6; ++i) C(i, i) = c44;
  return C;
}

Stiffness quartzHeyliger2003() {
  return {trigonalStiffness(87.17e9, 6.61e9, 12.02e9, -18.23e9, 105.80e9, 58.27e9), ElasticFrame::RealCartesian,
          "alpha-quartz, Heyliger, Ledbetter & Kim (2003)"};
}
Stiffness quartzMcSkimin() {
  return {trigonalStiffness(86.80e9, 7.04e9, 11.91e9, -18.04e9, 105.75e9, 58.20e9), ElasticFrame::RealCartesian,
          "alpha-quartz, McSkimin et al. (25 C)"};
}

void validateStiffness(const Matrix6& C, const std::string& name) {
  if (!C.allFinite()) throwValue({}, name, "NaN/Inf", "stiffness has non-finite entries");
  if ((C - C.transpose()).cwiseAbs().maxCoeff() > 1e-9 * C.cwiseAbs().maxCoeff())
    throwValue({}, name, "asymmetric", "stiffness matrix is not symmetric");
  Eigen::LLT<Matrix6> llt(C);
  if (llt.info() != Eigen::Success) throwValue({}, name, "not positive definite", "stiffness is not positive definite");
}

namespace {
// Bond stress-transformation matrix K for Voigt [11,22,33,23,13,12]: sigma' = K sigma, C' = K C K^T.
Matrix6 bondMatrix(const Mat3& Q) {
  Matrix6 K;
  const int p[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  for (int I = 0; I < 6; ++I)
    for (int J = 0; J < 6; ++J) {
      const int i = p[I][0], j = p[I][1], k = p[J][0], l = p[J][1];
      K(I, J) = J < 3 ? Q(i, k) * Q(j, l) : Q(i, k) * Q(j, l) + Q(i, l) * Q(j, k);
    }
  return K;
}
// tensor-order [xx,yy,zz,xy,xz,yz] <-> Voigt [11,22,33,23,13,12] with engineering shear for strain
Vector6 strainTensorToVoigt(const Vector6& t) {
  Vector6 v;
  v << t[0], t[1], t[2], 2 * t[5], 2 * t[4], 2 * t[3];
  return v;
}
Vector6 stressVoigtToTensor(const Vector6& s) {
  Vector6 t;
  t << s[0], s[1], s[2], s[5], s[4], s[3];
  return t;
}
}  // namespace

Matrix6 rotateStiffness(const Matrix6& C, const Mat3& Q) {
  const Matrix6 K = bondMatrix(Q);
  return K * C * K.transpose();
}

Matrix6 sampleStiffnessMap(const Stiffness& s, const Mat3& U, const Mat3& R) {
  const Mat3 Q = s.frame == ElasticFrame::RealCartesian ? Mat3(U * R) : U;
  const Matrix6 Cs = rotateStiffness(s.C, Q);
  Matrix6 M;
  for (int j = 0; j < 6; ++j) {
    Vector6 e = Vector6::Zero();
    e[j] = 1;
    M.col(j) = stressVoigtToTensor(Cs * strainTensorToVoigt(e));
  }
  return M;
}

StressResult stressFromStrain(const Vector6& eps, const Matrix6& cov, const Stiffness& s, const Mat3& U,
                              const Mat3& R) {
  if (!eps.allFinite()) throwValue({}, "strain", "NaN/Inf", "strain has non-finite components");
  validateStiffness(s.C, s.name.empty() ? "stiffness" : s.name);
  const Matrix6 M = sampleStiffnessMap(s, U, R);
  StressResult r;
  r.stress = M * eps;
  r.covariance = M * cov * M.transpose();
  return r;
}

Vector6 strainFromStress(const Vector6& sig, const Stiffness& s, const Mat3& U, const Mat3& R) {
  if (!sig.allFinite()) throwValue({}, "stress", "NaN/Inf", "stress has non-finite components");
  validateStiffness(s.C, s.name.empty() ? "stiffness" : s.name);
  return sampleStiffnessMap(s, U, R).lu().solve(sig);
}

}  // namespace grainlab::xrd
