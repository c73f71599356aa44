// grainlab xrd fit|stress|simulate|misorientation|predict — far-field 3DXRD strain, stress, simulation.
#include <cmath>
#include <cstdio>
#include <fmt/format.h>
#include <set>
#include <sstream>

#include "commands.h"
#include "outputs.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/xrd/crystal.h"
#include "grainlab/xrd/dem_bridge.h"
#include "grainlab/xrd/formats.h"
#include "grainlab/xrd/geometry.h"
#include "grainlab/xrd/hdf5_formats.h"
#include "grainlab/xrd/orientation.h"
#include "grainlab/xrd/simulate.h"
#include "grainlab/xrd/stiffness.h"
#include "grainlab/xrd/strain_fit.h"

namespace grainlab::cli {
namespace {
using namespace grainlab::xrd;
constexpr double kDeg = M_PI / 180;

std::vector<double> parseList(const std::string& text, std::size_t n, const std::string& field, const std::string& expect) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t pos = 0;
      v.push_back(std::stod(item, &pos));
      if (pos != item.size()) throw std::invalid_argument("x");
    } catch (const std::exception&) {
      throwValue({}, field, text, "not a number: '" + item + "'", expect);
    }
    requireFinite(v.back(), field);
  }
  if (v.size() != n) throwValue({}, field, text, "expected " + std::to_string(n) + " comma-separated numbers", expect);
  return v;
}
Mat3 eulerDeg(const std::string& text, const std::string& field = "euler") {
  const auto e = parseList(text, 3, field, "phi1,Phi,phi2 in degrees (Bunge)");
  return eulerToU(Euler{e[0] * kDeg, e[1] * kDeg, e[2] * kDeg});
}
Json mat6(const Matrix6& m) {
  Json j = Json::array();
  for (int r = 0; r < 6; ++r) {
    Json row = Json::array();
    for (int c = 0; c < 6; ++c) row.push_back(m(r, c));
    j.push_back(row);
  }
  return j;
}
Json vec6(const Vector6& v) { return Json(std::vector<double>(v.data(), v.data() + 6)); }
Json mat3(const Mat3& m) {
  Json j = Json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}
SpaceGroup parseGroup(const std::string& s) {
  if (s == "P3221" || s == "P3121" || s == "quartz") return SpaceGroup::P3221;
  if (s == "Fm3m" || s == "fcc") return SpaceGroup::Fm3m;
  if (s == "Im3m" || s == "bcc") return SpaceGroup::Im3m;
  if (s == "P1") return SpaceGroup::P1;
  throwValue({}, "space-group", s, "unknown space group", "P3221, Fm3m, Im3m or P1");
}
Stiffness parseConstants(const std::string& s) {
  if (s == "heyliger" || s == "quartz") return quartzHeyliger2003();
  if (s == "mcskimin") return quartzMcSkimin();
  throwValue({}, "constants", s, "unknown elastic constants", "heyliger or mcskimin (alpha-quartz)");
}
const char* kStrainOrder = "[exx, eyy, ezz, exy, exz, eyz] tensor components (not engineering shear)";

// ---------------------------------------------------------------- fit
struct FitArgs {
  std::string peaks, lattice, euler, json, sign = "compression-positive", position, constants;
  double wavelength = 0, distance = 1593;
  bool friedel = false, noOutliers = false;
};
void runFit(const FitArgs& a) {
  requireInRange(a.wavelength, 1e-4, 10, "wavelength");
  const Lattice lat = Lattice::parse(a.lattice);
  const Mat3 U = eulerDeg(a.euler);
  const SignConvention sign = parseSignConvention(a.sign);
  const auto peaks = readPeaksCsv(a.peaks);
  Detector det = seedDetector();
  Vec3 pos = Vec3::Zero();
  if (!a.position.empty()) {
    const auto p = parseList(a.position, 3, "position", "x,y,z in mm (sample frame)");
    pos = Vec3(p[0], p[1], p[2]) * 1e-3;
    requireInRange(a.distance, 1e-3, 1e5, "distance");
    det.distance = a.distance * 1e-3;
  }
  std::vector<GObservation> obs;
  for (const auto& p : peaks) {
    SpotAngles s{p.tth, p.eta, p.omega};
    if (!a.position.empty()) s = correctPositionOffset(s, det, pos);
    obs.push_back({p.hkl, gSample(s, a.wavelength), 1.0});
  }
  StrainFitOptions fo;
  fo.sign = sign;
  fo.friedelAverage = a.friedel;
  if (a.noOutliers) fo.outlierSigma = 0;
  const Mat3 B0 = bMatrix(lat);
  const StrainFitResult r = fitStrain(obs, U, B0, fo);
  Json j;
  j["sign_convention"] = signConventionName(sign);
  j["sign_definition"] = sign == SignConvention::CompressionPositive
                             ? "compression positive (geotechnical, seed Eq. 3.3): eps_i = (|g_i| - |g_i0|) / |g_i0|"
                             : "tension positive (materials science, ImageD11): eps_i = (d_i - d_0) / d_0";
  j["strain_order"] = kStrainOrder;
  j["strain_sample"] = vec6(r.strainSampleVoigt);
  j["strain_covariance"] = mat6(r.covariance);
  j["strain_sigma"] = vec6(r.covariance.diagonal().cwiseMax(0).cwiseSqrt());
  j["strain_crystal"] = vec6(toVoigt(r.strainCrystal));
  j["strain_crystal_frame"] = "Fable crystal Cartesian: x || a*, z || c (U^T eps U)";
  j["sample_frame"] = "x along the beam, z up (omega axis); eta from +z towards -y (seed Eq. 2.15)";
  j["n_input"] = r.nInput;
  j["n_used"] = r.nUsed;
  j["n_rejected"] = r.nInput - r.nUsed;
  j["rms_residual"] = r.rmsResidual;
  j["covariance_estimated"] = r.covarianceEstimated;
  j["friedel_averaged"] = a.friedel;
  j["position_offset_mm"] = {pos.x() * 1e3, pos.y() * 1e3, pos.z() * 1e3};
  j["wavelength_angstrom"] = a.wavelength;
  j["lattice"] = {lat.a, lat.b, lat.c, lat.alpha, lat.beta, lat.gamma};
  j["U"] = mat3(U);
  if (!a.constants.empty()) {
    const Stiffness C = parseConstants(a.constants);
    const auto s = stressFromStrain(r.strainSampleVoigt, r.covariance, C, U, realToReciprocalFrame(lat));
    j["stress_sample_Pa"] = vec6(s.stress);
    j["stress_covariance_Pa2"] = mat6(s.covariance);
    j["stress_sign_convention"] = signConventionName(sign);
    j["stiffness"] = C.name;
  }
  writeJsonAtomic(a.json, j);
  if (!globals().quiet)
    std::printf("strain (%s, sample frame) exx %.6g eyy %.6g ezz %.6g exy %.6g exz %.6g eyz %.6g; n_used %d of %d -> %s\n",
                signConventionName(sign), r.strainSampleVoigt[0], r.strainSampleVoigt[1], r.strainSampleVoigt[2],
                r.strainSampleVoigt[3], r.strainSampleVoigt[4], r.strainSampleVoigt[5], r.nUsed, r.nInput,
                a.json.c_str());
}

// ---------------------------------------------------------------- stress
struct StressArgs {
  std::string strain, fit, euler, lattice = "4.916,4.916,5.4054,90,90,120", json, constants = "heyliger";
  std::string sign = "compression-positive";
};
void runStress(const StressArgs& a) {
  Vector6 e = Vector6::Zero();
  Matrix6 cov = Matrix6::Zero();
  std::string sign = a.sign;
  if (!a.fit.empty()) {
    const Json f = readJsonFile(a.fit);
    if (!f.contains("strain_sample") || !f["strain_sample"].is_array() || f["strain_sample"].size() != 6)
      throwFormat(a.fit, "strain_sample", "", "missing or not 6 numbers", "the JSON of grainlab xrd fit");
    for (int k = 0; k < 6; ++k) e[k] = f["strain_sample"][k].get<double>();
    if (f.contains("strain_covariance"))
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 6; ++c) cov(r, c) = f["strain_covariance"][r][c].get<double>();
    sign = jsonString(f, "sign_convention", a.fit);
  } else if (!a.strain.empty()) {
    const auto v = parseList(a.strain, 6, "strain", kStrainOrder);
    for (int k = 0; k < 6; ++k) e[k] = v[k];
  } else {
    throwValue({}, "strain", "", "give --strain or --fit");
  }
  const SignConvention sc = parseSignConvention(sign);
  const Lattice lat = Lattice::parse(a.lattice);
  const Mat3 U = eulerDeg(a.euler);
  const Stiffness C = parseConstants(a.constants);
  const auto s = stressFromStrain(e, cov, C, U, realToReciprocalFrame(lat));
  Json j;
  j["stress_sample_Pa"] = vec6(s.stress);
  j["stress_sigma_Pa"] = vec6(s.sigma());
  j["stress_covariance_Pa2"] = mat6(s.covariance);
  j["stress_order"] = "[sxx, syy, szz, sxy, sxz, syz] sample frame";
  j["sign_convention"] = signConventionName(sc);
  j["stiffness"] = C.name;
  j["frames"] = "sigma = C(U R) eps, R = 30 deg about c from x || a (elastic constants) to x || a* (Fable U)";
  if (!a.json.empty()) writeJsonAtomic(a.json, j);
  if (!globals().quiet || a.json.empty())
    std::printf("stress (%s, MPa) sxx %.4f syy %.4f szz %.4f sxy %.4f sxz %.4f syz %.4f\n", signConventionName(sc),
                s.stress[0] / 1e6, s.stress[1] / 1e6, s.stress[2] / 1e6, s.stress[3] / 1e6, s.stress[4] / 1e6,
                s.stress[5] / 1e6);
}

// ---------------------------------------------------------------- simulate
struct SimArgs {
  std::string grains, out, lattice = "4.916,4.916,5.4054,90,90,120", group = "P3221", omega = "-90,90", gve, h5;
  double wavelength = 0.15358, tthMax = 9, noisePx = 0, noiseOmega = 0, distance = 1593;
  std::uint64_t seed = 1;
};
ScanOptions scanFrom(const SimArgs& a) {
  ScanOptions o;
  o.wavelength = a.wavelength;
  o.tthMax = a.tthMax * kDeg;
  const auto w = parseList(a.omega, 2, "omega-range", "min,max in degrees");
  o.omegaMin = w[0] * kDeg;
  o.omegaMax = w[1] * kDeg;
  o.sigmaPixel = a.noisePx;
  o.sigmaOmega = a.noiseOmega * kDeg;
  o.seed = a.seed;
  o.detector.distance = a.distance * 1e-3;
  return o;
}
void writeSpots(const std::string& path, const std::vector<Spot>& spots) {
  Table t({"grain", "h", "k", "l", "tth", "eta", "omega", "dety", "detz"});
  for (const auto& s : spots)
    t.addRow({double(s.grain), s.hkl.x(), s.hkl.y(), s.hkl.z(), s.tth / kDeg, s.eta / kDeg, s.omega / kDeg, s.dety, s.detz});
  writeCsv(path, t);
}
/// The 'id' column as distinct integers (a duplicated or fractional id would silently merge grains).
std::vector<int> grainIds(const Table& t, const std::string& file) {
  std::vector<int> ids;
  std::set<int> seen;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const double v = t.at(r, "id");
    if (!(std::abs(v) < 2e9) || v != std::floor(v))
      throwFormat(file, fmt::format("id (line {})", r + 2), fmt::format("{}", v), "grain id is not an integer", "an integer id");
    if (!seen.insert(static_cast<int>(v)).second)
      throwValue(file, fmt::format("id (line {})", r + 2), fmt::format("{}", v), "duplicate grain id", "unique ids");
    ids.push_back(static_cast<int>(v));
  }
  return ids;
}
void runSimulate(const SimArgs& a) {
  const Table g = readCsv(a.grains);
  g.requireColumns({"id", "phi1", "Phi", "phi2"}, a.grains);
  const Lattice lat = Lattice::parse(a.lattice);
  const std::vector<int> ids = grainIds(g, a.grains);
  std::vector<SimGrain> grains;
  for (std::size_t r = 0; r < g.rows(); ++r) {
    SimGrain s;
    s.id = ids[r];
    s.U = eulerToU({g.at(r, "phi1") * kDeg, g.at(r, "Phi") * kDeg, g.at(r, "phi2") * kDeg});
    if (g.has("x")) s.position = Vec3(g.at(r, "x"), g.at(r, "y"), g.at(r, "z")) * 1e-3;
    Vector6 e = Vector6::Zero();
    const char* names[6] = {"exx", "eyy", "ezz", "exy", "exz", "eyz"};
    for (int k = 0; k < 6; ++k)
      if (g.has(names[k])) e[k] = g.at(r, names[k]);
    s.strain = fromVoigt(e);
    grains.push_back(s);
  }
  const ScanOptions o = scanFrom(a);
  const auto spots = simulateScan(grains, lat, parseGroup(a.group), o);
  writeSpots(a.out, spots);
  if (!a.h5.empty()) writeSpotsH5(a.h5, spots, a.wavelength);
  if (!a.gve.empty()) {
    GveFile gv;
    gv.cell = lat;
    gv.wavelength = a.wavelength;
    gv.peaks = Table({"xr", "yr", "zr", "xc", "yc", "ds", "eta", "omega"});
    for (const auto& s : spots) {
      const Vec3 gs = gSample({s.tth, s.eta, s.omega}, a.wavelength);
      gv.peaks.addRow({gs.x(), gs.y(), gs.z(), s.dety, s.detz, gs.norm(), s.eta / kDeg, s.omega / kDeg});
    }
    writeGve(a.gve, gv);
  }
  if (!globals().quiet)
    std::printf("%zu spots of %zu grains -> %s (strain input tension-positive; angles in degrees)\n", spots.size(),
                grains.size(), a.out.c_str());
}

// ---------------------------------------------------------------- predict (DEM -> XRD)
struct PredictArgs {
  std::string stress, out, spots, lattice = "4.916,4.916,5.4054,90,90,120", constants = "heyliger";
  std::string sign = "compression-positive";
  std::uint64_t seed = 1;
  double wavelength = 0.15358, tthMax = 9;
};
void runPredict(const PredictArgs& a) {
  const Table t = readCsv(a.stress);
  t.requireColumns({"id", "sxx", "syy", "szz", "sxy", "sxz", "syz"}, a.stress);
  const Lattice lat = Lattice::parse(a.lattice);
  const Stiffness C = parseConstants(a.constants);
  const Mat3 R = realToReciprocalFrame(lat);
  const SignConvention sign = parseSignConvention(a.sign);
  const auto rnd = randomOrientations(t.rows(), a.seed);
  const std::vector<int> ids = grainIds(t, a.stress);
  std::vector<DemGrainStress> dem;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    DemGrainStress g;
    g.id = ids[r];
    Vector6 s;
    s << t.at(r, "sxx"), t.at(r, "syy"), t.at(r, "szz"), t.at(r, "sxy"), t.at(r, "sxz"), t.at(r, "syz");
    g.stress = fromVoigt(s);
    g.compressionPositive = true;
    g.U = t.has("phi1") ? eulerToU({t.at(r, "phi1") * kDeg, t.at(r, "Phi") * kDeg, t.at(r, "phi2") * kDeg}) : rnd[r];
    if (t.has("x")) g.position = Vec3(t.at(r, "x"), t.at(r, "y"), t.at(r, "z")) * 1e-3;
    dem.push_back(g);
  }
  Table o({"id", "phi1", "Phi", "phi2", "exx", "eyy", "ezz", "exy", "exz", "eyz"});
  for (const auto& g : dem) {
    const Vector6 e = toVoigt(predictLatticeStrain(g, C, R, sign));
    const Euler eu = uToEuler(g.U);
    o.addRow({double(g.id), eu.phi1 / kDeg, eu.Phi / kDeg, eu.phi2 / kDeg, e[0], e[1], e[2], e[3], e[4], e[5]});
  }
  writeCsv(a.out, o);
  if (!a.spots.empty()) {
    SimArgs sa;
    sa.wavelength = a.wavelength;
    sa.tthMax = a.tthMax;
    writeSpots(a.spots, simulateScan(demToSimGrains(dem, C, R), lat, SpaceGroup::P3221, scanFrom(sa)));
  }
  if (!globals().quiet)
    std::printf("lattice strains (%s) of %zu grains -> %s (stress input: Pa, compression positive)\n",
                signConventionName(sign), dem.size(), a.out.c_str());
}
// ---------------------------------------------------------------- inspect (ImageD11 files)
struct InspectArgs {
  std::string file, type, detector;
};
void runInspect(const InspectArgs& a) {
  std::string t = a.type;
  if (t.empty()) {
    const auto dot = a.file.find_last_of('.');
    t = dot == std::string::npos ? std::string() : a.file.substr(dot + 1);
  }
  for (auto& c : t) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool quiet = globals().quiet;
  if (t == "par") {
    const ParFile par = readPar(a.file);
    if (!quiet) std::printf("%s: ImageD11 parameter file, %zu keys\n", a.file.c_str(), par.values.size());
    if (!a.detector.empty()) {
      const auto n = parseList(a.detector, 2, "detector", "NY,NZ pixels");
      if (!(n[0] >= 1 && n[1] >= 1 && n[0] <= 1e6 && n[1] <= 1e6 && n[0] == std::floor(n[0]) && n[1] == std::floor(n[1])))
        throwValue({}, "detector", a.detector, "pixel counts must be positive integers", "NY,NZ in 1..1e6");
      const Detector d = detectorFromImageD11Par(par, static_cast<int>(n[0]), static_cast<int>(n[1]));
      if (!quiet) std::printf("detector: distance %.6g m, pixel %.6g x %.6g m\n", d.distance, d.ySize, d.zSize);
    }
  } else if (t == "flt") {
    const Table f = readFlt(a.file);
    if (!quiet) std::printf("%s: ImageD11 peak table, %zu peaks x %zu columns\n", a.file.c_str(), f.rows(), f.cols());
  } else if (t == "gve") {
    const GveFile g = readGve(a.file);
    if (!quiet)
      std::printf("%s: ImageD11 g-vectors, %zu peaks, cell %.6g %.6g %.6g %.6g %.6g %.6g %s, wavelength %.6g A\n", a.file.c_str(),
                  g.peaks.rows(), g.cell.a, g.cell.b, g.cell.c, g.cell.alpha, g.cell.beta, g.cell.gamma,
                  g.latticeType.c_str(), g.wavelength);
  } else if (t == "ubi" || t == "map") {
    const std::vector<Mat3> u = readUbi(a.file);
    for (std::size_t k = 0; k < u.size(); ++k) {
      const double det = u[k].determinant();
      if (!std::isfinite(det) || std::abs(det) < 1e-9)
        throwValue(a.file, fmt::format("UBI {}", k), fmt::format("det {}", det), "singular or non-finite UBI matrix",
                   "three independent real-space lattice vectors");
    }
    if (!quiet) std::printf("%s: %zu UBI matrices\n", a.file.c_str(), u.size());
  } else {
    throwValue(a.file, "type", t.empty() ? "(none)" : t, "unknown ImageD11 file type", "par, flt, gve, ubi or map (or --type)");
  }
}

}  // namespace

void registerXrd(CLI::App& app) {
  auto* xrd = app.add_subcommand("xrd", "far-field 3DXRD: lattice strain fit, stress, spot simulation, misorientation, "
                                        "DEM -> XRD prediction");
  xrd->require_subcommand(1);

  auto fa = std::make_shared<FitArgs>();
  auto* fit = xrd->add_subcommand("fit", "grain-averaged lattice strain tensor by least squares from indexed peaks "
                                         "(seed Eqs. 3.2-3.8); writes strain_sample, strain_covariance, n_used");
  fit->add_option("--peaks", fa->peaks, "CSV with columns h,k,l,tth,eta,omega (degrees; eta from vertical)")->required();
  fit->add_option("--wavelength", fa->wavelength, "X-ray wavelength (angstrom)")->required();
  fit->add_option("--lattice", fa->lattice, "unstrained reference lattice a,b,c,alpha,beta,gamma (angstrom, deg)")->required();
  fit->add_option("--euler", fa->euler, "grain orientation phi1,Phi,phi2 (degrees, Bunge, seed Eq. 2.10)")->required();
  fit->add_option("--json", fa->json, "output JSON")->required();
  fit->add_option("--sign", fa->sign, "compression-positive (default, seed Eq. 3.3) or tension-positive (ImageD11)");
  fit->add_option("--position", fa->position, "grain position x,y,z (mm) for the position-offset correction");
  fit->add_option("--distance", fa->distance, "sample-detector distance (mm) used by --position (default 1593)");
  fit->add_flag("--friedel", fa->friedel, "average Friedel pairs (hkl)/(-h-k-l) before fitting");
  fit->add_flag("--no-outlier-rejection", fa->noOutliers, "keep every g-vector (mis-indexed ones still rejected by length)");
  fit->add_option("--stress", fa->constants, "also write the stress with these constants: heyliger or mcskimin");
  fit->callback([fa] { runFit(*fa); });

  auto sa = std::make_shared<StressArgs>();
  auto* st = xrd->add_subcommand("stress", "stress sigma = C(U R) eps from a strain (quartz, Heyliger 2003) with "
                                           "propagated uncertainty");
  st->add_option("--strain", sa->strain, "exx,eyy,ezz,exy,exz,eyz (tensor components, sample frame)");
  st->add_option("--fit", sa->fit, "JSON written by `grainlab xrd fit` (strain, covariance and sign)");
  st->add_option("--euler", sa->euler, "grain orientation phi1,Phi,phi2 (degrees, Bunge)")->required();
  st->add_option("--lattice", sa->lattice, "lattice a,b,c,alpha,beta,gamma (default alpha-quartz)");
  st->add_option("--constants", sa->constants, "heyliger (default) or mcskimin");
  st->add_option("--sign", sa->sign, "sign convention of --strain (compression-positive default)");
  st->add_option("--json", sa->json, "output JSON");
  st->callback([sa] { runStress(*sa); });

  auto ma = std::make_shared<SimArgs>();
  auto* sim = xrd->add_subcommand("simulate", "forward-simulate every spot of an omega scan for grains with known U, "
                                              "position and strain (optional noise)");
  sim->add_option("--grains", ma->grains, "CSV: id,phi1,Phi,phi2 (deg) [,x,y,z (mm)] [,exx..eyz tension-positive]")->required();
  sim->add_option("--out", ma->out, "output spots CSV: grain,h,k,l,tth,eta,omega (deg),dety,detz (px)")->required();
  sim->add_option("--gve", ma->gve, "also write an ImageD11 .gve file");
  sim->add_option("--h5", ma->h5, "also write the spots to HDF5 (table /spots)");
  sim->add_option("--lattice", ma->lattice, "unstrained lattice (default alpha-quartz)");
  sim->add_option("--space-group", ma->group, "P3221 (default), Fm3m, Im3m, P1");
  sim->add_option("--wavelength", ma->wavelength, "angstrom (default 0.15358, 80.725 keV)");
  sim->add_option("--tth-max", ma->tthMax, "largest 2theta (deg, default 9)");
  sim->add_option("--omega-range", ma->omega, "min,max (deg, default -90,90)");
  sim->add_option("--distance", ma->distance, "sample-detector distance (mm, default 1593; 2048^2 x 200 um detector)");
  sim->add_option("--noise-px", ma->noisePx, "Gaussian sigma of the spot centroid (pixels)");
  sim->add_option("--noise-omega", ma->noiseOmega, "Gaussian sigma of omega (deg)");
  sim->add_option("--seed", ma->seed, "random seed");
  sim->callback([ma] { runSimulate(*ma); });

  auto mo = std::make_shared<std::array<std::string, 3>>();
  (*mo)[2] = "P3221";
  auto* mis = xrd->add_subcommand("misorientation", "misorientation between two grains under the crystal symmetry "
                                                    "(6 proper rotations of 32 for quartz) and their Rodrigues vectors");
  mis->add_option("--euler1", (*mo)[0], "phi1,Phi,phi2 (degrees, Bunge)")->required();
  mis->add_option("--euler2", (*mo)[1], "phi1,Phi,phi2 (degrees, Bunge)")->required();
  mis->add_option("--space-group", (*mo)[2], "P3221 (default), Fm3m, Im3m, P1");
  mis->callback([mo] {
    const SpaceGroup g = parseGroup((*mo)[2]);
    const Lattice lat = g == SpaceGroup::P3221 ? quartzLattice() : Lattice{4, 4, 4, 90, 90, 90};
    const auto sym = properRotations(g, lat);
    const Mat3 U1 = eulerDeg((*mo)[0], "euler1"), U2 = eulerDeg((*mo)[1], "euler2");
    const Vec3 r1 = rodrigues(reduceToFundamentalZone(U1, sym)), r2 = rodrigues(reduceToFundamentalZone(U2, sym));
    std::printf("misorientation %.6f deg (%zu symmetry rotations)\nrodrigues_fz_1 %.6f %.6f %.6f\nrodrigues_fz_2 %.6f %.6f %.6f\n",
                misorientation(U1, U2, sym) / kDeg, sym.size(), r1.x(), r1.y(), r1.z(), r2.x(), r2.y(), r2.z());
  });

  auto pa = std::make_shared<PredictArgs>();
  auto* pr = xrd->add_subcommand("predict", "DEM -> XRD: grain Love-Weber stresses -> lattice strains through the "
                                            "quartz compliance in each grain's orientation (given or random) [-> spots]");
  pr->add_option("--stress", pa->stress, "CSV: id,sxx,syy,szz,sxy,sxz,syz (Pa, compression positive) [,phi1,Phi,phi2] [,x,y,z mm]")
      ->required();
  pr->add_option("--out", pa->out, "output CSV: id,phi1,Phi,phi2,exx..eyz")->required();
  pr->add_option("--spots", pa->spots, "also forward-simulate the spots to this CSV");
  pr->add_option("--sign", pa->sign, "sign convention of the output strain (compression-positive default)");
  pr->add_option("--constants", pa->constants, "heyliger (default) or mcskimin");
  pr->add_option("--seed", pa->seed, "seed of the random orientations (when no Euler columns)");
  pr->callback([pa] { runPredict(*pa); });

  auto ia = std::make_shared<InspectArgs>();
  auto* in = xrd->add_subcommand("inspect", "read and validate an ImageD11 file (.par, .flt, .gve, .ubi, .map) and print "
                                            "what it holds; malformed content is one error naming file, line and field");
  in->add_option("FILE", ia->file, "ImageD11 file")->required();
  in->add_option("--type", ia->type, "par | flt | gve | ubi | map (default: from the extension)");
  in->add_option("--detector", ia->detector, ".par: also build the detector for NY,NZ pixels (checks tilts/orientation)");
  in->callback([ia] { runInspect(*ia); });

  registerXrdLoadSeries(*xrd);  // outputs.h: load vs lattice strain fits (seed Table 3.1)
}

}  // namespace grainlab::cli
