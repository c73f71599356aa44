/// @file volume.h
/// @brief Volume<T>: a dense 3-D voxel array with voxel size and origin (x fastest).
///
/// Voxel (i, j, k) has its centre at origin + (i, j, k) * voxelSize (physical units, metres).
/// Linear index = i + nx * (j + ny * k).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "grainlab/core/error.h"
#include "grainlab/core/types.h"

namespace grainlab {

/// Default ceiling on a single allocation (bytes) when the caller gives none: 16 GiB.
inline constexpr std::uint64_t kDefaultMaxVolumeBytes = 16ull << 30;

/// Throws a Resource error if nx*ny*nz*bytesPerVoxel exceeds maxBytes (or overflows), naming `what`.
void checkVolumeSize(std::int64_t nx, std::int64_t ny, std::int64_t nz, std::size_t bytesPerVoxel,
                     std::uint64_t maxBytes, const std::string& what);

template <typename T>
class Volume {
 public:
  using value_type = T;
  Volume() = default;
  Volume(int nx, int ny, int nz, double voxelSize = 1.0, Vec3 origin = Vec3::Zero(), T fill = T{},
         std::uint64_t maxBytes = kDefaultMaxVolumeBytes)
      : mDims(nx, ny, nz), mVoxelSize(Vec3::Constant(voxelSize)), mOrigin(origin) {
    if (nx < 0 || ny < 0 || nz < 0) throwValue({}, "dimensions", fmtDims(), "negative volume dimension", ">= 0");
    if (!(voxelSize > 0.0)) throwValue({}, "voxel_size", std::to_string(voxelSize), "voxel size must be positive", "> 0");
    checkVolumeSize(nx, ny, nz, sizeof(T), maxBytes, "volume");
    mData.assign(static_cast<std::size_t>(nx) * ny * nz, fill);
  }

  int nx() const { return mDims.x(); }
  int ny() const { return mDims.y(); }
  int nz() const { return mDims.z(); }
  const Vec3i& dims() const { return mDims; }
  std::size_t size() const { return mData.size(); }
  bool empty() const { return mData.empty(); }

  /// Isotropic voxel size (x component when anisotropic).
  double voxelSize() const { return mVoxelSize.x(); }
  const Vec3& voxelSize3() const { return mVoxelSize; }
  void setVoxelSize(double h) { mVoxelSize = Vec3::Constant(h); }
  void setVoxelSize(const Vec3& h) { mVoxelSize = h; }
  const Vec3& origin() const { return mOrigin; }
  void setOrigin(const Vec3& o) { mOrigin = o; }

  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(mDims.x()) *
                                             (static_cast<std::size_t>(j) + static_cast<std::size_t>(mDims.y()) * k);
  }
  bool inside(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < mDims.x() && j < mDims.y() && k < mDims.z();
  }
  T& operator()(int i, int j, int k) { return mData[index(i, j, k)]; }
  const T& operator()(int i, int j, int k) const { return mData[index(i, j, k)]; }
  T& operator[](std::size_t n) { return mData[n]; }
  const T& operator[](std::size_t n) const { return mData[n]; }
  T* data() { return mData.data(); }
  const T* data() const { return mData.data(); }
  std::vector<T>& values() { return mData; }
  const std::vector<T>& values() const { return mData; }

  /// Physical position of the centre of voxel (i, j, k).
  Vec3 position(double i, double j, double k) const {
    return mOrigin + Vec3(i * mVoxelSize.x(), j * mVoxelSize.y(), k * mVoxelSize.z());
  }
  /// Physical bounds covered by the voxels (voxel faces, not centres).
  Aabb bounds() const {
    Vec3 lo = mOrigin - 0.5 * mVoxelSize;
    return Aabb(lo, lo + Vec3(mDims.x() * mVoxelSize.x(), mDims.y() * mVoxelSize.y(), mDims.z() * mVoxelSize.z()));
  }
  /// Same geometry (dims, voxel size, origin) as another volume.
  template <typename U>
  bool sameGeometry(const Volume<U>& o) const {
    return mDims == o.dims() && mVoxelSize == o.voxelSize3() && mOrigin == o.origin();
  }
  /// A volume of another type with the same geometry.
  template <typename U>
  Volume<U> like(U fill = U{}) const {
    Volume<U> v(nx(), ny(), nz(), 1.0, mOrigin, fill);
    v.setVoxelSize(mVoxelSize);
    return v;
  }

 private:
  std::string fmtDims() const {
    return std::to_string(mDims.x()) + "x" + std::to_string(mDims.y()) + "x" + std::to_string(mDims.z());
  }
  Vec3i mDims = Vec3i::Zero();
  Vec3 mVoxelSize = Vec3::Ones();
  Vec3 mOrigin = Vec3::Zero();
  std::vector<T> mData;
};

using VolumeF = Volume<float>;
using VolumeU8 = Volume<std::uint8_t>;
using VolumeU16 = Volume<std::uint16_t>;
using LabelVolume = Volume<std::int32_t>;
using Mask = Volume<std::uint8_t>;

}  // namespace grainlab
