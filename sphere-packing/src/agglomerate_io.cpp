// Agglomerate files: CSV, HDF5 (grainlab::io) and VTK polydata.
#include "grainlab/packing/agglomerate_io.h"

#include <cmath>
#include <filesystem>

#include "grainlab/core/csv.h"
#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"
#include "grainlab/io/hdf5.h"
#include "grainlab/io/vtk.h"

#include "agglomerate_detail.h"

namespace grainlab::packing {
using detail::checkAgglomerate;
using detail::joinPath;
using detail::kindFromName;
void writeAgglomerateH5(const std::string& dir, const Agglomerate& agg) {
  ensureDirectory(dir);
  io::H5File f(joinPath(dir, "agglomerate.h5"), io::H5File::Mode::Create);
  f.createGroup("/agglomerate");
  Table s({"x", "y", "z", "radius"});
  for (std::size_t i = 0; i < agg.size(); ++i) s.addRow({agg.centers[i].x(), agg.centers[i].y(), agg.centers[i].z(), agg.radii[i]});
  f.writeTable("/agglomerate/spheres", s, {"m", "m", "m", "m"});
  Table b({"i", "j", "radius_multiplier"});
  for (const Bond& bd : agg.bonds) b.addRow({double(bd.i), double(bd.j), bd.radiusMultiplier});
  f.writeTable("/agglomerate/bonds", b, {"", "", ""});
  const Fidelity& fd = agg.fidelity;
  std::vector<double> hist(fd.coordinationHistogram.begin(), fd.coordinationHistogram.end());
  f.writeArray("/agglomerate/coordination_histogram", hist, {hist.size()});
  const std::string g = "/agglomerate";
  f.setAttribute(g, "kind", std::string(packingKindName(agg.kind)));
  f.setAttribute(g, "grain_id", double(agg.grainId));
  f.setAttribute(g, "grain_volume", fd.grainVolume);
  f.setAttribute(g, "lattice_volume", fd.latticeVolume);
  f.setAttribute(g, "sphere_volume", fd.sphereVolume);
  f.setAttribute(g, "volume_error", fd.volumeError);
  f.setAttribute(g, "hausdorff_distance", fd.hausdorffDistance);
  f.setAttribute(g, "mean_surface_distance", fd.meanSurfaceDistance);
  f.setAttribute(g, "density_factor", fd.densityFactor);
  f.setAttribute(g, "mean_coordination", fd.meanCoordination);
  f.setAttribute(g, "components_before", double(fd.componentsBefore));
  f.setAttribute(g, "spheres_dropped", double(fd.spheresDropped));
  f.setAttribute(g, "bonds_added", double(fd.bondsAdded));
  f.setAttribute(g, "units", std::string("SI (m, m^3)"));
  f.writeProvenance();
  f.commit();
}

void writeAgglomerateVtp(const std::string& dir, const Agglomerate& agg) {
  ensureDirectory(dir);
  std::vector<std::pair<int, int>> lines;
  lines.reserve(agg.bonds.size());
  std::vector<double> mult;
  for (const Bond& b : agg.bonds) {
    lines.emplace_back(b.i, b.j);
    mult.push_back(b.radiusMultiplier);
  }
  std::vector<int> coord(agg.size(), 0);
  for (const Bond& b : agg.bonds) {
    coord[b.i]++;
    coord[b.j]++;
  }
  io::FieldData fdata;
  fdata.strings.push_back({"packing", packingKindName(agg.kind)});
  fdata.numbers.push_back({"grain_id", double(agg.grainId)});
  fdata.numbers.push_back({"volume_error", agg.fidelity.volumeError});
  fdata.numbers.push_back({"density_factor", agg.fidelity.densityFactor});
  io::writeLinesVtp(joinPath(dir, "agglomerate.vtp"), agg.centers, lines,
                    {io::DataArray::scalars("radius_multiplier", mult)},
                    {io::DataArray::scalars("radius", agg.radii, "m"), io::DataArray::ints("coordination", coord)}, fdata);
}

void writeAgglomerate(const std::string& dir, const Agglomerate& agg) {
  writeAgglomerateCsv(dir, agg);
  writeAgglomerateH5(dir, agg);
  writeAgglomerateVtp(dir, agg);
}

Agglomerate readAgglomerateH5(const std::string& path) {
  io::H5File f(path, io::H5File::Mode::Read);
  Agglomerate a;
  Table s = f.readTable("/agglomerate/spheres");
  s.requireColumns({"x", "y", "z", "radius"}, path);
  for (std::size_t r = 0; r < s.rows(); ++r) {
    a.centers.emplace_back(s.at(r, "x"), s.at(r, "y"), s.at(r, "z"));
    a.radii.push_back(s.at(r, "radius"));
  }
  Table b = f.readTable("/agglomerate/bonds");
  b.requireColumns({"i", "j"}, path);
  for (std::size_t r = 0; r < b.rows(); ++r) {
    a.bonds.push_back({static_cast<std::int32_t>(b.at(r, "i")), static_cast<std::int32_t>(b.at(r, "j")),
                       b.has("radius_multiplier") ? b.at(r, "radius_multiplier") : 1.0});
  }
  a.kind = kindFromName(f.stringAttribute("/agglomerate", "kind"), path);
  a.grainId = static_cast<std::int32_t>(f.numberAttribute("/agglomerate", "grain_id"));
  checkAgglomerate(a, path);
  return a;
}

}  // namespace grainlab::packing
