#include "grainlab/dem/walls.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "grainlab/core/error.h"

namespace grainlab::dem {

const char* wallKindName(WallKind k) {
  switch (k) {
    case WallKind::Plane: return "plane";
    case WallKind::Disc: return "disc";
    case WallKind::Rectangle: return "rectangle";
    case WallKind::Cylinder: return "cylinder";
  }
  return "?";
}
const char* wallRoleName(WallRole r) {
  switch (r) {
    case WallRole::Side: return "side";
    case WallRole::Platen: return "platen";
    case WallRole::Other: return "other";
  }
  return "?";
}

bool Wall::distance(const Vec3& c, double r, double margin, double& overlap, Vec3& n, Vec3& contact) const {
  switch (kind) {
    case WallKind::Plane: {
      const double d = (c - point).dot(normal);
      if (d > r + margin || d < -r) return false;
      overlap = r - d;
      n = normal;
      contact = c - d * normal;
      return true;
    }
    case WallKind::Disc:
    case WallKind::Rectangle: {
      const Vec3 rel = c - point;
      const double d = rel.dot(normal);
      if (std::abs(d) > r + margin) return false;
      Vec3 inPlane = rel - d * normal;
      Vec3 e;
      if (kind == WallKind::Disc) {
        const double rho = inPlane.norm();
        e = rho <= radius ? Vec3(point + inPlane) : Vec3(point + inPlane * (radius / rho));
      } else {
        const Vec3 v = normal.cross(axisU);
        const double a = std::clamp(inPlane.dot(axisU), -halfU, halfU);
        const double b = std::clamp(inPlane.dot(v), -halfV, halfV);
        e = point + a * axisU + b * v;
      }
      const Vec3 diff = c - e;
      const double dist = diff.norm();
      if (dist > r + margin) return false;
      overlap = r - dist;
      if (dist > 1e-12 * r) n = diff / dist;
      else n = d >= 0 ? normal : Vec3(-normal);
      contact = e;
      return true;
    }
    case WallKind::Cylinder: {
      const Vec3 rel = c - point;
      const double s = rel.dot(normal);
      if (s < axialMin || s > axialMax) return false;
      const Vec3 rv = rel - s * normal;
      const double rho = rv.norm();
      const double gap = radius - rho;
      if (gap > r + margin) return false;
      if (rho < 1e-12 * radius) return false;
      overlap = r - gap;
      const Vec3 out = rv / rho;
      n = -out;
      contact = point + s * normal + radius * out;
      return true;
    }
  }
  return false;
}

double Wall::servoArea() const {
  if (servo.area > 0) return servo.area;
  switch (kind) {
    case WallKind::Disc: return std::numbers::pi * radius * radius;
    case WallKind::Rectangle: return 4 * halfU * halfV;
    case WallKind::Cylinder:
      if (std::isfinite(axialMax - axialMin) && axialMax - axialMin < 1e299)
        return 2 * std::numbers::pi * radius * (axialMax - axialMin);
      return 0;
    case WallKind::Plane: return 0;
  }
  return 0;
}

void Wall::validate() const {
  const std::string f = "wall '" + name + "'";
  if (std::abs(normal.norm() - 1) > 1e-9)
    throwValue("", f + ".normal", std::to_string(normal.norm()), "wall normal/axis must be a unit vector", "|n| = 1");
  for (int k = 0; k < 3; ++k) {
    requireFinite(point[k], f + ".point");
    requireFinite(velocity[k], f + ".velocity");
  }
  if ((kind == WallKind::Disc || kind == WallKind::Cylinder) && !(radius > 0))
    throwValue("", f + ".radius", std::to_string(radius), "disc/cylinder radius must be positive", "> 0 m");
  if (kind == WallKind::Rectangle) {
    if (!(halfU > 0) || !(halfV > 0))
      throwValue("", f + ".half_size", std::to_string(halfU) + "," + std::to_string(halfV), "rectangle sizes must be positive");
    if (std::abs(axisU.dot(normal)) > 1e-9 || std::abs(axisU.norm() - 1) > 1e-9)
      throwValue("", f + ".axis_u", "", "rectangle axis u must be a unit vector perpendicular to the normal");
  }
  if (kind == WallKind::Cylinder && !(axialMax > axialMin))
    throwValue("", f + ".axial_range", std::to_string(axialMin) + ".." + std::to_string(axialMax), "empty axial range");
  if (servo.enabled) {
    if (!(servoArea() > 0))
      throwValue("", f + ".servo.area", std::to_string(servo.area), "servo wall needs a positive area (set servo.area)", "> 0 m^2");
    if (!(servo.maxVelocity > 0)) throwValue("", f + ".servo.max_velocity", std::to_string(servo.maxVelocity), "must be positive");
    if (servo.gain <= 0 && !(servo.alpha > 0 && servo.alpha < 1))
      throwValue("", f + ".servo.alpha", std::to_string(servo.alpha), "automatic servo gain needs 0 < alpha < 1");
  }
  if (std::isnan(kn) || std::isnan(ks) || std::isnan(friction)) throwValue("", f, "nan", "wall material is NaN");
}

Wall Wall::plane(std::string name, const Vec3& point, const Vec3& normal, WallRole role) {
  Wall w; w.name = std::move(name); w.kind = WallKind::Plane; w.role = role; w.point = point; w.normal = normal.normalized();
  return w;
}
Wall Wall::disc(std::string name, const Vec3& centre, const Vec3& normal, double radius, WallRole role) {
  Wall w; w.name = std::move(name); w.kind = WallKind::Disc; w.role = role; w.point = centre; w.normal = normal.normalized();
  w.radius = radius;
  return w;
}
Wall Wall::rectangle(std::string name, const Vec3& centre, const Vec3& normal, const Vec3& u, double halfU, double halfV,
                     WallRole role) {
  Wall w; w.name = std::move(name); w.kind = WallKind::Rectangle; w.role = role; w.point = centre;
  w.normal = normal.normalized(); w.axisU = u.normalized(); w.halfU = halfU; w.halfV = halfV;
  return w;
}
Wall Wall::cylinder(std::string name, const Vec3& axisPoint, const Vec3& axis, double radius, double axialMin,
                    double axialMax, WallRole role) {
  Wall w; w.name = std::move(name); w.kind = WallKind::Cylinder; w.role = role; w.point = axisPoint;
  w.normal = axis.normalized(); w.radius = radius; w.axialMin = axialMin; w.axialMax = axialMax;
  return w;
}

}  // namespace grainlab::dem
