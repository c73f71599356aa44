#include <grainlab/xrd/geometry.h>

#include <grainlab/core/error.h>
#include <grainlab/xrd/orientation.h>

#include <cmath>

namespace grainlab::xrd {

double energyKeVToWavelength(double keV) {
  requireInRange(keV, 1e-3, 1e4, "energy_keV");
  return kHcKeVAngstrom / keV;
}
double wavelengthToEnergyKeV(double a) {
  requireInRange(a, 1e-6, 1e4, "wavelength");
  return kHcKeVAngstrom / a;
}

Vec3 gLab(double tth, double eta, double wavelength) {
  return Vec3(std::cos(tth) - 1, -std::sin(tth) * std::sin(eta), std::sin(tth) * std::cos(eta)) / wavelength;
}

Vec3 gSample(const SpotAngles& a, double wavelength, const Mat3& S) {
  return (omegaMatrix(a.omega) * S).transpose() * gLab(a.tth, a.eta, wavelength);
}

std::vector<SpotAngles> anglesFromG(const Vec3& g, double wavelength, const Mat3& S) {
  std::vector<SpotAngles> out;
  const double g2 = g.squaredNorm();
  const double sinth = 0.5 * std::sqrt(g2) * wavelength;
  if (!(sinth > 0) || sinth >= 1) return out;
  const Vec3 v = S * g;
  // Bragg: (Omega v)_x = -lambda |g|^2 / 2  <=>  cos w vx - sin w vy = c  <=>  r cos(w + phi) = c
  const double c = -0.5 * wavelength * g2;
  const double r = std::hypot(v.x(), v.y());
  if (r < 1e-14 || std::abs(c) > r) return out;
  const double phi = std::atan2(v.y(), v.x());
  const double a = std::acos(std::clamp(c / r, -1.0, 1.0));
  for (double w : {a - phi, -a - phi}) {
    w = std::remainder(w, 2 * M_PI);
    if (w <= -M_PI) w += 2 * M_PI;
    const Vec3 gl = omegaMatrix(w) * v;
    SpotAngles s;
    s.omega = w;
    s.tth = 2 * std::asin(sinth);
    s.eta = std::atan2(-gl.y(), gl.z());
    out.push_back(s);
    if (a == 0) break;
  }
  return out;
}

void Detector::validate() const {
  requireInRange(distance, 1e-6, 1e3, "detector.distance");
  requireInRange(ySize, 1e-9, 1, "detector.y_size");
  requireInRange(zSize, 1e-9, 1, "detector.z_size");
  requireFinite(yCenter, "detector.y_center");
  requireFinite(zCenter, "detector.z_center");
  requireInRange(tiltX, -M_PI / 2, M_PI / 2, "detector.tilt_x");
  requireInRange(tiltY, -M_PI / 2, M_PI / 2, "detector.tilt_y");
  requireInRange(tiltZ, -M_PI / 2, M_PI / 2, "detector.tilt_z");
}

Mat3 Detector::tiltRotation() const {
  return (Eigen::AngleAxisd(tiltX, Vec3::UnitX()) * Eigen::AngleAxisd(tiltY, Vec3::UnitY()) *
          Eigen::AngleAxisd(tiltZ, Vec3::UnitZ()))
      .toRotationMatrix();
}

std::optional<std::array<double, 2>> Detector::pixel(double tth, double eta, const Vec3& t) const {
  const Mat3 R = tiltRotation();
  const Vec3 v(std::cos(tth), -std::sin(tth) * std::sin(eta), std::sin(tth) * std::cos(eta));
  const double den = R.col(0).dot(v);
  if (std::abs(den) < 1e-12) return std::nullopt;
  const double s = (R(0, 0) * distance - R.col(0).dot(t)) / den;
  if (s <= 0) return std::nullopt;
  const Vec3 L = t - Vec3(distance, 0, 0) + s * v;
  return std::array<double, 2>{R.col(1).dot(L) / ySize + yCenter, R.col(2).dot(L) / zSize + zCenter};
}

Vec3 Detector::point(double dety, double detz) const {
  const Mat3 R = tiltRotation();
  return Vec3(distance, 0, 0) + R.col(1) * ((dety - yCenter) * ySize) + R.col(2) * ((detz - zCenter) * zSize);
}

std::array<double, 2> Detector::angles(double dety, double detz, const Vec3& t) const {
  const Vec3 v = (point(dety, detz) - t).normalized();
  return {std::acos(std::clamp(v.x(), -1.0, 1.0)), std::atan2(-v.y(), v.z())};
}

Detector seedDetector() {
  Detector d;
  d.distance = 1.593;
  d.ySize = d.zSize = 200e-6;
  d.nY = d.nZ = 2048;
  d.yCenter = d.zCenter = 1023.5;
  return d;
}

SpotAngles correctPositionOffset(const SpotAngles& a, const Detector& det, const Vec3& position, const Mat3& S) {
  const auto px = det.pixel(a.tth, a.eta, Vec3::Zero());
  if (!px) throwValue({}, "tth", std::to_string(a.tth), "spot direction does not hit the detector plane");
  const Vec3 t = omegaMatrix(a.omega) * S * position;
  const auto ang = det.angles((*px)[0], (*px)[1], t);
  return SpotAngles{ang[0], ang[1], a.omega};
}

}  // namespace grainlab::xrd
