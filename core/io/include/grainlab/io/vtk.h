/// @file vtk.h
/// @brief ParaView-ready VTK XML writers (VTK library): particles (.vtu), lines/networks (.vtp),
/// image data (.vti), label surfaces (.vtp) and time series (.pvd). All writes are atomic.
/// Provenance (grainlab version, command line, inputs) is added to every file's field data.
#pragma once
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "grainlab/core/volume.h"
#include "grainlab/io/data_array.h"

namespace grainlab::io {

/// Spheres as vertices of an unstructured grid; "radius" is always written (unit m) as a point array.
/// Every array must have positions.size() entries (Internal error otherwise).
void writeParticlesVtu(const std::string& path, const std::vector<Vec3>& positions, const std::vector<double>& radii,
                       const std::vector<DataArray>& pointArrays = {}, const FieldData& fieldData = {});

/// Line segments (contact networks, bonds) as polydata: `lines[k] = (a, b)` indexes `points`;
/// cellArrays have one value per line, pointArrays one per point.
void writeLinesVtp(const std::string& path, const std::vector<Vec3>& points,
                   const std::vector<std::pair<int, int>>& lines, const std::vector<DataArray>& cellArrays = {},
                   const std::vector<DataArray>& pointArrays = {}, const FieldData& fieldData = {});

/// Closed triangle meshes (walls, membranes, grain surfaces) as polydata.
void writeTrianglesVtp(const std::string& path, const std::vector<Vec3>& points,
                       const std::vector<std::array<int, 3>>& triangles, const std::vector<DataArray>& cellArrays = {},
                       const FieldData& fieldData = {});

/// Image data with spacing and origin from the volume; the scalar array is named `arrayName`.
void writeImageVti(const std::string& path, const Volume<float>& v, const std::string& arrayName = "grey",
                   const FieldData& fieldData = {});
void writeImageVti(const std::string& path, const LabelVolume& v, const std::string& arrayName = "label",
                   const FieldData& fieldData = {});
void writeImageVti(const std::string& path, const Volume<std::uint8_t>& v, const std::string& arrayName = "mask",
                   const FieldData& fieldData = {});

/// Surfaces of every label > 0 (discrete marching cubes / flying edges), cell array "grain_id".
void writeLabelSurfacesVtp(const std::string& path, const LabelVolume& labels, const FieldData& fieldData = {});

/// A .pvd collection (time series). Paths of datasets are stored relative to the .pvd's folder.
class PvdWriter {
 public:
  explicit PvdWriter(std::string pvdPath);
  /// Records that `datasetPath` (absolute, or relative to the working directory — not to the .pvd)
  /// holds the state at `time` (part = block index); it is stored relative to the .pvd folder.
  void add(double time, const std::string& datasetPath, int part = 0);
  /// Writes (atomically) the collection so far; may be called repeatedly.
  void write() const;
  std::size_t size() const { return mEntries.size(); }

 private:
  struct Entry { double time; std::string file; int part; };
  std::string mPath;
  std::vector<Entry> mEntries;
};

/// Readers used by tests and by `grainlab report`: point count and array names of a .vtu/.vtp/.vti.
struct VtkSummary {
  std::size_t points = 0;
  std::size_t cells = 0;
  std::vector<std::string> pointArrays;
  std::vector<std::string> cellArrays;
  std::vector<std::string> fieldArrays;
  /// Bounds of the points (xmin, xmax, ymin, ymax, zmin, zmax).
  std::array<double, 6> bounds{};
  /// Value range (min, max over all components) of every point / cell array, by name.
  std::vector<std::pair<std::string, std::array<double, 2>>> pointRanges, cellRanges;
};
VtkSummary readVtkSummary(const std::string& path);

/// One <DataSet> of a .pvd collection (file as written: relative to the .pvd's folder).
struct PvdEntry {
  double time = 0;
  int part = 0;
  std::string file;
};
/// Reads a .pvd collection (Io error if missing, Format error if not a VTK collection).
std::vector<PvdEntry> readPvd(const std::string& path);

}  // namespace grainlab::io

namespace grainlab::io {

/// What a ParaView view script shows (paths relative to the script's folder; empty = not shown).
struct ParaviewView {
  std::string particles;      ///< .pvd/.vtu of spheres with a "radius" point array: sphere glyphs
  std::string colourBy;       ///< point array to colour the spheres by ("fractured", "agglomerate_id", ...)
  std::string contacts;       ///< .pvd/.vtp of lines with a cell array `forceArray`: tubes scaled by force
  std::string forceArray = "normal_force";
  std::string walls;          ///< .pvd/.vtp surfaces drawn translucent
  std::string title;
  // Added for issue 8 (all optional; empty = not shown):
  std::string brokenBonds;    ///< .pvd/.vtp of broken bonds (lines): thick tubes coloured by `brokenColourBy`
  std::string brokenColourBy = "mode";  ///< 0 = tensile (red), 1 = shear (blue)
  std::string bonds;          ///< .vtp of intact bonds as lines between sphere centres (e.g. pack's agglomerate.vtp): thin tubes
  double particleOpacity = 1.0;  ///< < 1 to see bonds inside an agglomerate
  std::string surfaces;       ///< .vtp grain surfaces (label meshes) coloured by `surfaceColourBy` (cell array)
  std::string surfaceColourBy = "grain_id";
  std::string image;          ///< .vti volume shown as three orthogonal slices through its centre
  std::string imageArray;     ///< point array of the image ("label", "grey"; "" = the active scalars)
  std::string membrane;       ///< .pvd/.vtp of a flexible membrane's surface, drawn translucent grey
};

/// A view script name beside an output file: `dir/labels.vti` -> `dir/labels_vti_view.py` (the extension
/// is kept so that labels.vti and labels.vtp get different scripts).
std::string viewScriptPathFor(const std::string& outputPath);

/// Writes a pvpython script beside the outputs that opens a sensible view (seed Figs. 7.7, 9.5):
/// spheres as glyphs scaled by radius and coloured by `colourBy`, force chains as tubes whose radius
/// follows the force, walls translucent, camera reset, last time step. Use it as
/// `paraview --script=view.py` (GUI) or `pvbatch view.py --screenshot out.png` (image). Atomic.
void writeParaviewScript(const std::string& path, const ParaviewView& view);

}  // namespace grainlab::io
