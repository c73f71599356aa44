#include <grainlab/xrd/hdf5_formats.h>

#include <grainlab/core/csv.h>
#include <grainlab/core/error.h>
#include <grainlab/io/hdf5.h>

#include <cmath>

namespace grainlab::xrd {
namespace {
constexpr double kDeg = M_PI / 180;
}

void writeSpotsH5(const std::string& path, const std::vector<Spot>& spots, double wavelength) {
  Table t({"grain", "h", "k", "l", "tth", "eta", "omega", "dety", "detz"});
  for (const auto& s : spots)
    t.addRow({double(s.grain), s.hkl.x(), s.hkl.y(), s.hkl.z(), s.tth / kDeg, s.eta / kDeg, s.omega / kDeg, s.dety,
              s.detz});
  io::H5File f(path, io::H5File::Mode::Create);
  f.writeTable("/spots", t, {"1", "1", "1", "1", "deg", "deg", "deg", "px", "px"});
  f.setAttribute("/spots", "wavelength_angstrom", wavelength);
  f.writeProvenance();
  f.commit();
}

std::vector<Spot> readSpotsH5(const std::string& path, double* wavelength) {
  io::H5File f(path, io::H5File::Mode::Read);
  const Table t = f.readTable("/spots");
  t.requireColumns({"grain", "h", "k", "l", "tth", "eta", "omega", "dety", "detz"}, path);
  t.requireFinite(path);
  if (wavelength) *wavelength = f.numberAttribute("/spots", "wavelength_angstrom");
  std::vector<Spot> out;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    Spot s;
    s.grain = static_cast<int>(t.at(r, "grain"));
    s.hkl = Vec3(t.at(r, "h"), t.at(r, "k"), t.at(r, "l"));
    s.tth = t.at(r, "tth") * kDeg;
    s.eta = t.at(r, "eta") * kDeg;
    s.omega = t.at(r, "omega") * kDeg;
    s.dety = t.at(r, "dety");
    s.detz = t.at(r, "detz");
    out.push_back(s);
  }
  return out;
}

void writeGrainStrainsH5(const std::string& path, const std::vector<GrainStrainRecord>& grains) {
  Table t({"id", "exx", "eyy", "ezz", "exy", "exz", "eyz", "sd_exx", "sd_eyy", "sd_ezz", "sd_exy", "sd_exz", "sd_eyz",
           "n_used"});
  for (const auto& g : grains) {
    if (g.fit.sign != grains.front().fit.sign)
      throwValue(path, "sign_convention", std::to_string(g.id), "grains with different sign conventions in one file");
    std::vector<double> row{double(g.id)};
    for (int k = 0; k < 6; ++k) row.push_back(g.fit.strainSampleVoigt[k]);
    for (int k = 0; k < 6; ++k) row.push_back(std::sqrt(std::max(0.0, g.fit.covariance(k, k))));
    row.push_back(g.fit.nUsed);
    t.addRow(row);
  }
  io::H5File f(path, io::H5File::Mode::Create);
  f.writeTable("/grains", t);
  f.setAttribute("/grains", "sign_convention",
                 grains.empty() ? "compression-positive" : signConventionName(grains.front().fit.sign));
  f.setAttribute("/grains", "frame", "sample (x beam, z up = omega axis); tensor components, not engineering shear");
  f.writeProvenance();
  f.commit();
}

}  // namespace grainlab::xrd
