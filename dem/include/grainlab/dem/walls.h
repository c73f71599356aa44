/// @file walls.h
/// @brief Rigid walls: infinite planes, finite discs and rectangles, a cylindrical mold (inside
/// contact); velocity-controlled motion and servo control to a target stress.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "grainlab/core/types.h"

namespace grainlab::dem {

enum class WallKind : std::uint8_t {
  Plane = 0,      ///< infinite, one-sided: particles on the +normal side
  Disc = 1,       ///< finite disc (centre, normal, radius), two-sided
  Rectangle = 2,  ///< finite rectangle (centre, normal, in-plane axis u, half sizes), two-sided
  Cylinder = 3,   ///< mold: particles inside radius R about the axis, optional axial range
};

/// Role tag used by effects: wall_friction applies to Side walls, platen_friction to Platens.
enum class WallRole : std::uint8_t { Side = 0, Platen = 1, Other = 2 };
const char* wallKindName(WallKind k);
const char* wallRoleName(WallRole r);

/// Servo control (PFC style): the wall moves along its normal (planes/discs/rectangles; the
/// cylinder changes its radius) with velocity v = gain * (σ_measured − σ_target), clipped to
/// ±maxVelocity. σ_measured = (normal force on the wall, compressive > 0) / area; for a cylinder the
/// radial force sum over 2πRh. gain <= 0 means automatic: gain = alpha * area / (k_n,sum * dt) with
/// k_n,sum the summed normal stiffness of the wall's current contacts (at least one contact's).
struct ServoControl {
  bool enabled = false;
  double targetStress = 0;   ///< Pa (compression positive)
  double area = 0;           ///< m^2; 0 => disc/rectangle own area (planes need it; cylinder: 2πRh)
  double gain = 0;           ///< m/(s Pa); <= 0 => automatic
  double alpha = 0.5;        ///< relaxation factor of the automatic gain (0 < alpha < 1)
  double maxVelocity = 1.0;  ///< m/s
};

/// One rigid wall. Material values < 0 mean "use the contact law's own value".
struct Wall {
  std::string name;                 ///< e.g. "top_platen"
  WallKind kind = WallKind::Plane;
  WallRole role = WallRole::Other;
  Vec3 point = Vec3::Zero();        ///< plane point / disc & rectangle centre / cylinder axis point
  Vec3 normal = Vec3::UnitZ();      ///< unit normal (plane, disc, rectangle) or axis (cylinder)
  Vec3 axisU = Vec3::UnitX();       ///< rectangle in-plane axis (⊥ normal)
  double radius = 0;                ///< disc / cylinder radius (m)
  double halfU = 0, halfV = 0;      ///< rectangle half sizes along u and n×u (m)
  double axialMin = -1e300, axialMax = 1e300;  ///< cylinder axial range (coordinate along axis from point)
  double kn = -1;                   ///< normal stiffness (N/m); < 0 => law default (kn or E R)
  double ks = -1;                   ///< shear stiffness (N/m); < 0 => law default
  double friction = -1;             ///< Coulomb μ; < 0 => law's grain friction
  Vec3 velocity = Vec3::Zero();     ///< translation velocity (m/s), velocity-controlled motion
  double radialVelocity = 0;        ///< cylinder radius rate (m/s)
  ServoControl servo;

  /// Contact with a sphere (centre c, radius r): returns overlap (> 0 when touching), the unit
  /// normal from the wall to the sphere and the contact point. Returns false if not in range
  /// `r + margin`.
  bool distance(const Vec3& c, double r, double margin, double& overlap, Vec3& n, Vec3& contact) const;
  /// Servo area (m^2) as described in ServoControl.
  double servoArea() const;
  /// Throws Value error (naming the wall) for a malformed definition.
  void validate() const;

  static Wall plane(std::string name, const Vec3& point, const Vec3& normal, WallRole role = WallRole::Other);
  static Wall disc(std::string name, const Vec3& centre, const Vec3& normal, double radius,
                   WallRole role = WallRole::Platen);
  static Wall rectangle(std::string name, const Vec3& centre, const Vec3& normal, const Vec3& u, double halfU,
                        double halfV, WallRole role = WallRole::Other);
  static Wall cylinder(std::string name, const Vec3& axisPoint, const Vec3& axis, double radius,
                       double axialMin = -1e300, double axialMax = 1e300, WallRole role = WallRole::Side);
};

/// Force exerted by the particles on a wall during the last step.
struct WallForce {
  Vec3 force = Vec3::Zero();  ///< total force on the wall (N)
  double normalForce = 0;     ///< compressive force along −normal (planes) / radial outward sum (cylinder), N
  Index contacts = 0;
  double stiffnessSum = 0;    ///< Σ kn of its contacts (N/m), for servo gains and the timestep
};

}  // namespace grainlab::dem
