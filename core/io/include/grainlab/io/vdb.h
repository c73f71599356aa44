/// @file vdb.h
/// @brief Conversion between dense volumes and OpenVDB grids: Volume<float> <-> openvdb::FloatGrid,
/// LabelVolume <-> openvdb::Int32Grid, and .vdb files of such grids.
///
/// HEAVY HEADER: this one includes <openvdb/openvdb.h> (long compile times, OpenVDB link). Include it
/// only in modules that work with OpenVDB grids themselves; everything else reads and writes .vdb
/// files through volume_io.h (probeVolume/readVolumeF/readLabels/writeVolume), which hides OpenVDB.
///
/// Geometry: dense voxel (i, j, k) becomes grid coordinate (i, j, k); the grid's linear transform maps
/// index (i, j, k) to (origin + (i*hx, j*hy, k*hz)) / lengthUnit, so voxel centres keep their physical
/// positions (OpenVDB, like Volume<T>, puts voxel centres at integer index coordinates).
/// Length unit: OpenVDB refuses transforms whose determinant is below ~3e-15, i.e. voxels under
/// ~14 um expressed in metres. grainlab therefore writes grid transforms in micrometres by default
/// and records the unit as grid metadata "grainlab_length_unit" (metres per world unit); readers
/// convert back to metres. Grids without that metadata are taken to be in metres.
/// The dense dimensions are stored as grid metadata "grainlab_dims" (Vec3i) so a round trip keeps
/// background-only margins; grids without it are densified over their active bounding box.
#pragma once
#include <openvdb/openvdb.h>

#include <string>

#include "grainlab/core/volume.h"

namespace grainlab::io {

/// Calls openvdb::initialize() once (thread-safe); every function below calls it itself.
void initOpenVdb();

struct ToGridOptions {
  /// Voxels with |value - background| <= tolerance are left inactive (not stored).
  float background = 0.0f;
  float tolerance = 0.0f;
  std::string name = "volume";  ///< grid name
  double lengthUnit = 1e-6;     ///< metres per world unit of the grid transform (default: um)
};

struct FromGridOptions {
  /// Dense box in grid index space; when empty: metadata "grainlab_dims" from indexOffset, else the
  /// active-voxel bounding box.
  openvdb::CoordBBox box{};
  /// Refuse to densify a grid needing more than this (Resource error).
  std::uint64_t maxBytes = kDefaultMaxVolumeBytes;
  /// Metres per world unit of the grid transform; 0 = metadata "grainlab_length_unit", else 1 (metres).
  double lengthUnit = 0;
};

/// Dense float volume -> sparse FloatGrid (transform from voxel size and origin).
openvdb::FloatGrid::Ptr toFloatGrid(const Volume<float>& v, const ToGridOptions& options = {});
/// Label volume -> Int32Grid; label 0 (or options.background) stays inactive. Tolerance is ignored.
openvdb::Int32Grid::Ptr toInt32Grid(const LabelVolume& v, const ToGridOptions& options = {});

/// FloatGrid -> dense volume (inactive voxels get the grid background). The grid transform must be an
/// axis-aligned scale + translation (Format error otherwise).
Volume<float> fromFloatGrid(const openvdb::FloatGrid& grid, const FromGridOptions& options = {});
LabelVolume fromInt32Grid(const openvdb::Int32Grid& grid, const FromGridOptions& options = {});

/// Writes grids to a .vdb file atomically (temporary + rename).
void writeVdbFile(const std::string& path, const openvdb::GridPtrVec& grids);

}  // namespace grainlab::io
