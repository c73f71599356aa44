#include "grainlab/fusion/fusion_io.h"

#include <cmath>
#include <string>

#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/io/data_array.h"
#include "grainlab/io/hdf5.h"
#include "grainlab/io/vtk.h"

namespace grainlab::fusion {
namespace {
const char* kS[6] = {"s_xx", "s_yy", "s_zz", "s_xy", "s_xz", "s_yz"};
const char* kSd[6] = {"sd_xx", "sd_yy", "sd_zz", "sd_xy", "sd_xz", "sd_yz"};

int asInt(double v, const std::string& file, const std::string& col, std::size_t row) {
  if (std::abs(v - std::round(v)) > 1e-9)
    throwFormat(file, col, std::to_string(v), "row " + std::to_string(row + 1) + " is not an integer", "an integer");
  return static_cast<int>(std::lround(v));
}
bool isHdf5(const std::string& path) {
  auto ends = [&](const std::string& e) { return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0; };
  return ends(".h5") || ends(".hdf5");
}

/// CSV, or an HDF5 file with the table as group /<group> (one dataset per column), written atomically.
void writeTableAuto(const std::string& path, const Table& t, const std::string& group) {
  if (!isHdf5(path)) {
    writeCsv(path, t);
    return;
  }
  io::H5File f(path, io::H5File::Mode::Create);
  f.writeTable("/" + group, t);
  f.setAttribute("/" + group, "producer", "grainlab fusion");
  f.commit();
}
}  // namespace

std::vector<CtGrain> readCtGrainsCsv(const std::string& path) {
  const Table t = readCsv(path);
  t.requireColumns({"id", "x", "y", "z", "volume"}, path);
  std::vector<CtGrain> out(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    out[r].id = asInt(t.at(r, "id"), path, "id", r);
    out[r].centroid = Vec3(t.at(r, "x"), t.at(r, "y"), t.at(r, "z"));
    out[r].volume = t.at(r, "volume");
    if (!(out[r].volume > 0))
      throwValue(path, "volume", std::to_string(out[r].volume), "row " + std::to_string(r + 1) + ": volume must be positive", "> 0");
  }
  return out;
}

std::vector<XrdGrain> readXrdGrainsCsv(const std::string& path) {
  const Table t = readCsv(path);
  t.requireColumns({"id", "x", "y", "z"}, path);
  std::vector<std::string> rings;
  for (const std::string& c : t.columns())
    if (c.rfind("ring_", 0) == 0) rings.push_back(c);
  if (!t.has("intensity") && rings.empty())
    throwFormat(path, "intensity", "", "neither an intensity column nor ring_* columns", "intensity or ring_0..ring_k");
  const bool hasU = t.has("u11");
  std::vector<XrdGrain> out(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    XrdGrain& g = out[r];
    g.id = asInt(t.at(r, "id"), path, "id", r);
    g.centroid = Vec3(t.at(r, "x"), t.at(r, "y"), t.at(r, "z"));
    for (const std::string& c : rings) g.ringIntensity.push_back(t.at(r, c));
    if (t.has("intensity")) g.intensity = t.at(r, "intensity");
    if (t.has("completeness")) g.completeness = t.at(r, "completeness");
    if (t.has("layer")) g.layer = asInt(t.at(r, "layer"), path, "layer", r);
    if (hasU) {
      t.requireColumns({"u11", "u12", "u13", "u21", "u22", "u23", "u31", "u32", "u33"}, path);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) g.U(a, b) = t.at(r, "u" + std::to_string(a + 1) + std::to_string(b + 1));
    }
    if (!(g.totalIntensity() > 0))
      throwValue(path, "intensity", std::to_string(g.totalIntensity()), "row " + std::to_string(r + 1) + ": no positive intensity", "> 0");
  }
  return out;
}

void writeMatchCsv(const std::string& path, const std::vector<CtGrain>& ct, const std::vector<XrdGrain>& xrd,
                   const MatchResult& r) {
  Table t({"ct_id", "xrd_id", "cost", "distance", "log_ratio", "margin", "confidence"});
  for (const MatchPair& p : r.pairs)
    t.addRow({double(ct[p.ct].id), double(xrd[p.xrd].id), p.cost, p.distance, p.logRatio, p.margin, p.confidence});
  writeTableAuto(path, t, "matches");
}

void writeUnmatchedCsv(const std::string& path, const std::vector<CtGrain>& ct, const std::vector<XrdGrain>& xrd,
                       const MatchResult& r) {
  Table t({"side", "id"});
  for (int i : r.unmatchedCt) t.addRow({0.0, double(ct[i].id)});
  for (int j : r.unmatchedXrd) t.addRow({1.0, double(xrd[j].id)});
  writeCsv(path, t);
}

std::vector<ForceGrain> readForceGrainsCsv(const std::string& path) {
  const Table t = readCsv(path);
  t.requireColumns({"x", "y", "z", "volume", "s_xx", "s_yy", "s_zz", "s_xy", "s_xz", "s_yz"}, path);
  const bool sd = t.has("sd_xx");
  if (sd) t.requireColumns({"sd_xx", "sd_yy", "sd_zz", "sd_xy", "sd_xz", "sd_yz"}, path);
  std::vector<ForceGrain> out(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    ForceGrain& g = out[r];
    g.centroid = Vec3(t.at(r, "x"), t.at(r, "y"), t.at(r, "z"));
    g.volume = t.at(r, "volume");
    if (t.has("radius")) g.radius = t.at(r, "radius");
    for (int k = 0; k < 6; ++k) g.stress[k] = t.at(r, kS[k]);
    if (sd)
      for (int k = 0; k < 6; ++k) {
        const double s = t.at(r, kSd[k]);
        if (!(s >= 0)) throwValue(path, kSd[k], std::to_string(s), "row " + std::to_string(r + 1) + ": negative sigma", ">= 0");
        g.covariance(k, k) = s * s;
      }
    if (sd && g.covariance.isZero(0)) g.covariance.setZero();
    if (sd && !g.covariance.isZero(0) && g.covariance.diagonal().minCoeff() <= 0)
      throwValue(path, "sd", "0", "row " + std::to_string(r + 1) + ": some stress sigmas are zero and others not",
                 "all > 0, or all 0 (floor)");
  }
  return out;
}

std::vector<ForceContact> readContactsCsv(const std::string& path, std::size_t grainCount) {
  const Table t = readCsv(path);
  t.requireColumns({"a", "b", "boundary", "px", "py", "pz", "nx", "ny", "nz"}, path);
  std::vector<ForceContact> out(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    ForceContact& c = out[r];
    c.a = asInt(t.at(r, "a"), path, "a", r);
    c.b = asInt(t.at(r, "b"), path, "b", r);
    c.boundary = asInt(t.at(r, "boundary"), path, "boundary", r);
    c.point = Vec3(t.at(r, "px"), t.at(r, "py"), t.at(r, "pz"));
    c.normal = Vec3(t.at(r, "nx"), t.at(r, "ny"), t.at(r, "nz"));
    if (c.a < 0 || c.a >= static_cast<int>(grainCount))
      throwValue(path, "a", std::to_string(c.a), "row " + std::to_string(r + 1) + " names no grain",
                 "0.." + std::to_string(grainCount - 1));
    if (c.b < -1 || c.b >= static_cast<int>(grainCount))
      throwValue(path, "b", std::to_string(c.b), "row " + std::to_string(r + 1) + " names no grain",
                 "-1 or 0.." + std::to_string(grainCount - 1));
  }
  return out;
}

std::vector<BoundaryLoad> readLoadsCsv(const std::string& path) {
  const Table t = readCsv(path);
  t.requireColumns({"boundary", "fx", "fy", "fz"}, path);
  std::vector<BoundaryLoad> out(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    out[r].boundary = asInt(t.at(r, "boundary"), path, "boundary", r);
    out[r].force = Vec3(t.at(r, "fx"), t.at(r, "fy"), t.at(r, "fz"));
    if (t.has("sx")) {
      t.requireColumns({"sx", "sy", "sz"}, path);
      out[r].sigma = Vec3(t.at(r, "sx"), t.at(r, "sy"), t.at(r, "sz"));
    } else {
      out[r].sigma = Vec3::Constant(std::max(1e-3 * out[r].force.norm(), 1e-9));
    }
  }
  return out;
}

void writeForceGrainsCsv(const std::string& path, const std::vector<ForceGrain>& grains) {
  Table t({"x", "y", "z", "volume", "radius", "s_xx", "s_yy", "s_zz", "s_xy", "s_xz", "s_yz", "sd_xx", "sd_yy", "sd_zz",
           "sd_xy", "sd_xz", "sd_yz"});
  for (const ForceGrain& g : grains) {
    std::vector<double> row{g.centroid.x(), g.centroid.y(), g.centroid.z(), g.volume, g.radius};
    for (int k = 0; k < 6; ++k) row.push_back(g.stress[k]);
    for (int k = 0; k < 6; ++k) row.push_back(std::sqrt(std::max(0.0, g.covariance(k, k))));
    t.addRow(row);
  }
  writeCsv(path, t);
}

void writeContactsCsv(const std::string& path, const std::vector<ForceContact>& contacts) {
  Table t({"a", "b", "boundary", "px", "py", "pz", "nx", "ny", "nz"});
  for (const ForceContact& c : contacts)
    t.addRow({double(c.a), double(c.b), double(c.boundary), c.point.x(), c.point.y(), c.point.z(), c.normal.x(),
              c.normal.y(), c.normal.z()});
  writeCsv(path, t);
}

void writeLoadsCsv(const std::string& path, const std::vector<BoundaryLoad>& loads) {
  Table t({"boundary", "fx", "fy", "fz", "sx", "sy", "sz"});
  for (const BoundaryLoad& l : loads)
    t.addRow({double(l.boundary), l.force.x(), l.force.y(), l.force.z(), l.sigma.x(), l.sigma.y(), l.sigma.z()});
  writeCsv(path, t);
}

void writeForcesCsv(const std::string& path, const std::vector<ForceContact>& contacts, const ForceSolution& s) {
  std::vector<std::string> cols{"a", "b", "fx", "fy", "fz", "fn", "ft", "f", "sd_fn", "identifiable", "null_fraction"};
  const bool boot = !s.bootstrapNormalSigma.empty();
  if (boot) cols.push_back("boot_sd_fn");
  Table t(cols);
  for (std::size_t c = 0; c < contacts.size(); ++c) {
    std::vector<double> row{double(contacts[c].a), double(contacts[c].b), s.force[c].x(), s.force[c].y(), s.force[c].z(),
                            s.normalForce[c], s.tangentialForce[c], s.force[c].norm(), s.normalForceSigma[c],
                            double(s.identifiable[c]), s.nullFraction[c]};
    if (boot) row.push_back(s.bootstrapNormalSigma[c]);
    t.addRow(row);
  }
  writeTableAuto(path, t, "contact_forces");
}

void writeForceNetworkVtp(const std::string& path, const std::vector<ForceGrain>& grains,
                          const std::vector<ForceContact>& contacts, const std::vector<Vec3>& forces,
                          const std::vector<std::uint8_t>& identifiable) {
  std::vector<Vec3> pts;
  for (const ForceGrain& g : grains) pts.push_back(g.centroid);
  std::vector<std::pair<int, int>> lines;
  std::vector<Vec3> f;
  std::vector<double> mag, fn;
  std::vector<int> ident;
  for (std::size_t c = 0; c < contacts.size(); ++c) {
    const ForceContact& k = contacts[c];
    int other = k.b;
    if (other < 0) {
      other = static_cast<int>(pts.size());
      pts.push_back(k.point);
    }
    lines.push_back({k.a, other});
    f.push_back(forces[c]);
    mag.push_back(forces[c].norm());
    fn.push_back(forces[c].dot(k.normal.normalized()));
    ident.push_back(identifiable.empty() ? 1 : identifiable[c]);
  }
  io::FieldData fd;
  fd.strings.push_back({"convention", "force on grain a; line a->b (or a->contact point for boundaries)"});
  io::writeLinesVtp(path, pts, lines,
                    {io::DataArray::vectors("force", f, "N"), io::DataArray::scalars("force_magnitude", mag, "N"),
                     io::DataArray::scalars("normal_force", fn, "N"), io::DataArray::ints("identifiable", ident)},
                    {}, fd);
}

}  // namespace grainlab::fusion
