#include "grainlab/core/volume.h"

#include <fmt/format.h>

namespace grainlab {

void checkVolumeSize(std::int64_t nx, std::int64_t ny, std::int64_t nz, std::size_t bytesPerVoxel,
                     std::uint64_t maxBytes, const std::string& what) {
  if (nx < 0 || ny < 0 || nz < 0)
    throwValue(what, "dimensions", fmt::format("{}x{}x{}", nx, ny, nz), "negative dimension", ">= 0");
  // 128-bit product avoids overflow for absurd headers
  unsigned __int128 bytes = static_cast<unsigned __int128>(nx) * static_cast<unsigned __int128>(ny) *
                            static_cast<unsigned __int128>(nz) * bytesPerVoxel;
  if (bytes > maxBytes) {
    throw Error(Error::Info{ErrorKind::Resource, what, "dimensions", fmt::format("{}x{}x{}", nx, ny, nz),
                            fmt::format("needs {:.3g} GiB", static_cast<double>(bytes) / (1ull << 30)),
                            fmt::format("at most {:.3g} GiB (raise --max-memory)",
                                        static_cast<double>(maxBytes) / (1ull << 30))});
  }
}

}  // namespace grainlab
