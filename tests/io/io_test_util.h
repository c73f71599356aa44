// Helpers for the io tests: a temporary folder per test, files written from bytes, error checks.
#pragma once
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "grainlab/core/error.h"
#include "grainlab/core/volume.h"

namespace iotest {
namespace fs = std::filesystem;

/// A fresh folder under the system temp dir, removed with its content at the end of the test.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    mPath = fs::temp_directory_path() / ("grainlab_io_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(mPath);
    fs::create_directories(mPath);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(mPath, ec);
  }
  std::string operator/(const std::string& name) const { return (mPath / name).string(); }
  const fs::path& path() const { return mPath; }
  /// Names of all entries (hidden temporaries included).
  std::vector<std::string> entries() const {
    std::vector<std::string> n;
    for (const auto& e : fs::directory_iterator(mPath)) n.push_back(e.path().filename().string());
    std::sort(n.begin(), n.end());
    return n;
  }

 private:
  fs::path mPath;
};

inline void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream o(path, std::ios::binary);
  o.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}
inline std::string readBytes(const std::string& path) {
  std::ifstream i(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(i), {});
}
inline void truncateFile(const std::string& path, std::size_t keep) {
  std::string b = readBytes(path);
  writeBytes(path, b.substr(0, std::min(keep, b.size())));
}
template <typename T>
std::string bytesOf(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

/// Runs f, expects a grainlab::Error of `kind`; returns it for further checks.
template <typename F>
grainlab::Error expectError(grainlab::ErrorKind kind, F&& f) {
  try {
    f();
  } catch (const grainlab::Error& e) {
    EXPECT_EQ(static_cast<int>(e.kind()), static_cast<int>(kind)) << e.what();
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected grainlab::Error, got std::exception: " << e.what();
    return grainlab::Error(grainlab::ErrorKind::Internal, "wrong exception");
  }
  ADD_FAILURE() << "expected a grainlab::Error of kind " << static_cast<int>(kind) << ", nothing was thrown";
  return grainlab::Error(grainlab::ErrorKind::Internal, "no exception");
}

/// A grey test volume with distinct values per voxel, anisotropic voxels and an offset origin.
inline grainlab::Volume<float> greyVolume(int nx = 7, int ny = 5, int nz = 4) {
  grainlab::Volume<float> v(nx, ny, nz, 1.0, grainlab::Vec3(1e-3, -2e-3, 5e-4));
  v.setVoxelSize(grainlab::Vec3(2.5e-6, 3e-6, 4e-6));
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) v(i, j, k) = 0.25f + i + 10.0f * j + 100.0f * k - 150.0f;
  return v;
}

inline grainlab::LabelVolume labelVolume(int nx = 6, int ny = 5, int nz = 4, int maxLabel = 70000) {
  grainlab::LabelVolume v(nx, ny, nz, 5e-6, grainlab::Vec3(-1e-4, 2e-4, 3e-4));
  for (std::size_t n = 0; n < v.size(); ++n) v[n] = static_cast<std::int32_t>((n * 7919) % static_cast<std::size_t>(maxLabel));
  return v;
}

template <typename A, typename B>
void expectSameGeometry(const grainlab::Volume<A>& a, const grainlab::Volume<B>& b, double rel = 1e-12) {
  ASSERT_EQ(a.dims(), b.dims());
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(a.voxelSize3()[c], b.voxelSize3()[c], rel * std::abs(a.voxelSize3()[c])) << "voxel size axis " << c;
    EXPECT_NEAR(a.origin()[c], b.origin()[c], rel * std::max(1e-6, std::abs(a.origin()[c]))) << "origin axis " << c;
  }
}

template <typename A, typename B>
void expectSameValues(const grainlab::Volume<A>& a, const grainlab::Volume<B>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t n = 0; n < a.size(); ++n)
    if (static_cast<double>(a[n]) != static_cast<double>(b[n])) {
      ADD_FAILURE() << "voxel " << n << ": " << +a[n] << " != " << +b[n];
      return;
    }
}

}  // namespace iotest
