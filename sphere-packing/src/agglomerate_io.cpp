// Agglomerate files: CSV, HDF5 (grainlab::io) and VTK polydata.
#include "grainlab/packing/agglomerate_io.h"

#include <cmath>
#include <filesystem>

#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/io/hdf5.h"
#include "grainlab/io/vtk.h"

namespace grainlab::packing {
namespace {

std::string joinPath(const std::string& dir, const char* name) { return (std::filesystem::path(dir) / name).string(); }

[[maybe_unused]] void ensureDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) throwIo(dir, "cannot create output directory: " + ec.message());
}

PackingKind kindFromName(const std::string& s, const std::string& file) {
  if (s == "cubic") return PackingKind::Cubic;
  if (s == "hcp") return PackingKind::Hcp;
  if (s == "random") return PackingKind::Random;
  throwFormat(file, "kind", s, "unknown packing kind", "cubic, hcp or random");
}

[[maybe_unused]] void checkAgglomerate(Agglomerate& a, const std::string& file) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a.centers[i].allFinite()) throwValue(file, "x,y,z", "row " + std::to_string(i), "non-finite sphere centre", "finite numbers");
    if (!(a.radii[i] > 0) || !std::isfinite(a.radii[i])) {
      throwValue(file, "radius", std::to_string(a.radii[i]) + " (row " + std::to_string(i) + ")", "sphere radius must be positive", "> 0");
    }
  }
  for (std::size_t b = 0; b < a.bonds.size(); ++b) {
    const Bond& bd = a.bonds[b];
    if (bd.i < 0 || bd.j < 0 || bd.i >= std::int32_t(a.size()) || bd.j >= std::int32_t(a.size()) || bd.i == bd.j) {
      throwValue(file, "i,j", std::to_string(bd.i) + "," + std::to_string(bd.j) + " (row " + std::to_string(b) + ")",
                 "bond index out of range", "0 <= i != j < " + std::to_string(a.size()));
    }
  }
}

}  // namespace

void writeAgglomerateH5(const std::string& dir, const Agglomerate& agg) {
  ensureDir(dir);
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
  ensureDir(dir);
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
