/// @file types.h
/// @brief Basic geometric types (Eigen based): Vec3, Mat3, Quat, integer index triples, axis-aligned boxes.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>

namespace grainlab {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using Vec3i = Eigen::Vector3i;
using Index = std::int64_t;

/// Axis-aligned box [min, max] in physical units. An empty box has min > max.
struct Aabb {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());

  Aabb() = default;
  Aabb(const Vec3& lo, const Vec3& hi) : min(lo), max(hi) {}
  bool empty() const { return (min.array() > max.array()).any(); }
  Vec3 extent() const { return empty() ? Vec3::Zero() : Vec3(max - min); }
  Vec3 center() const { return 0.5 * (min + max); }
  double volume() const { Vec3 e = extent(); return e.x() * e.y() * e.z(); }
  void expand(const Vec3& p) { min = min.cwiseMin(p); max = max.cwiseMax(p); }
  void expand(const Vec3& p, double r) { expand(p - Vec3::Constant(r)); expand(p + Vec3::Constant(r)); }
  void expand(const Aabb& b) { if (!b.empty()) { expand(b.min); expand(b.max); } }
  bool contains(const Vec3& p) const { return (p.array() >= min.array()).all() && (p.array() <= max.array()).all(); }
  bool intersects(const Aabb& b) const {
    return !empty() && !b.empty() && (min.array() <= b.max.array()).all() && (b.min.array() <= max.array()).all();
  }
  Aabb padded(double d) const { return Aabb(min - Vec3::Constant(d), max + Vec3::Constant(d)); }
};

}  // namespace grainlab
