/// @file shape.h
/// @brief Shape: a grain given by a signed distance function (negative inside, metres), its bounds,
/// volume, centroid and principal axes. Built from analytic primitives (sphere, ellipsoid, box) or
/// from a voxel mask / one label of a label volume (exact Euclidean distance transform of the mask,
/// sampled at voxel centres and interpolated trilinearly). Every packing clips against a Shape, so the
/// same code runs on analytic test grains and on CT grains.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "grainlab/core/types.h"
#include "grainlab/core/volume.h"

namespace grainlab::packing {

struct Shape {
  /// Signed distance (m): < 0 inside, > 0 outside, 0 on the surface. For the ellipsoid it is a
  /// first-order approximation (exact sign, exact on the surface); for masks it is the distance between
  /// voxel faces' boundary and the point, interpolated from voxel-centre samples.
  std::function<double(const Vec3&)> sdf;
  Aabb bounds;                       ///< box containing the whole shape (m)
  double volume = 0;                 ///< m^3: exact for analytic shapes, voxel count * voxel volume for masks
  Vec3 centroid = Vec3::Zero();      ///< m
  Mat3 principalAxes = Mat3::Identity();  ///< columns: principal axes, largest extent first
  /// Semi-axes (m) of the ellipsoid with the same second moments, sqrt(5 * eigenvalue), in the order of
  /// principalAxes (largest first). 2 * principalSemiAxes.z() estimates the grain's smallest width.
  Vec3 principalSemiAxes = Vec3::Zero();
  double minFeature = 0;             ///< m: resolution of the shape (voxel size for masks, 0 analytic)
  std::string name;                  ///< "sphere", "ellipsoid", "box", "mask", "label 17", ...

  bool inside(const Vec3& p) const { return sdf(p) < 0.0; }
};

/// Sphere of radius r centred at c.
Shape sphereShape(double radius, const Vec3& center = Vec3::Zero());
/// Ellipsoid with semi-axes (a, b, c) along the columns of `rotation`, centred at `center`.
Shape ellipsoidShape(const Vec3& semiAxes, const Vec3& center = Vec3::Zero(), const Mat3& rotation = Mat3::Identity());
/// Box with half extents h (exact signed distance), rotated by `rotation`.
Shape boxShape(const Vec3& halfExtents, const Vec3& center = Vec3::Zero(), const Mat3& rotation = Mat3::Identity());
/// Any signed-distance functor; volume, centroid and principal axes are estimated by sampling the
/// bounds on a grid of `samplesPerAxis`^3 points unless `volume` > 0 is given (then only the axes).
Shape functionShape(std::function<double(const Vec3&)> sdf, const Aabb& bounds, double volume = 0,
                    int samplesPerAxis = 64, std::string name = "function");

/// Shape of the set voxels (value != 0) of a mask. The mask is cropped to the set voxels plus a
/// margin before the distance transform. Throws a Value error if no voxel is set.
/// Anisotropic voxel sizes are supported.
Shape maskShape(const Mask& mask, const std::string& source = "mask");
/// Shape of label `id` of a label volume (Value error if the label has no voxel).
Shape labelShape(const LabelVolume& labels, std::int32_t id, const std::string& source = "labels");

/// The cropped binary mask of one label (with `pad` empty voxels around it; origin adjusted so the
/// physical frame is unchanged). Throws a Value error if the label is absent.
Mask cropLabel(const LabelVolume& labels, std::int32_t id, int pad = 1, const std::string& source = "labels");
/// The mask cropped to its set voxels plus `pad` (physical frame unchanged).
Mask cropMask(const Mask& mask, int pad = 1, const std::string& source = "mask");

/// Exact squared Euclidean distance transform (Felzenszwalb & Huttenlocher 2012) of a mask, in m^2,
/// per voxel centre: for each voxel the squared distance to the nearest voxel centre whose value
/// equals `target` (0 when the voxel itself has that value). Anisotropic spacing honoured; TBB parallel.
Volume<float> squaredDistanceTransform(const Mask& mask, std::uint8_t target);

/// Signed distance field of a mask sampled at voxel centres (m; negative inside, -h/2 at boundary voxels).
Volume<float> signedDistanceField(const Mask& mask);

}  // namespace grainlab::packing
