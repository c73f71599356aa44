// The thin end-to-end pipeline of `grainlab demo`. Every stage computes its result:
//   synthetic CT stack -> filter + threshold + watershed labels -> grain table + contacts ->
//   HCP agglomerate per grain -> bonded DEM oedometer (cylindrical mould, top platen driven) ->
//   VTK (ParaView), HDF5, CSV, gnuplot PNG/SVG, summary.json, report.html.
#include "demo.h"
#include "outputs.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/csv.h"
#include "grainlab/core/error.h"
#include "grainlab/core/json.h"
#include "grainlab/core/plot.h"
#include "grainlab/core/progress.h"
#include "grainlab/core/provenance.h"
#include "grainlab/core/report.h"
#include "grainlab/core/units.h"
#include "grainlab/dem/experiment.h"
#include "grainlab/dem/model.h"
#include "grainlab/dem/scenario.h"
#include "grainlab/dem/specimen.h"
#include "grainlab/imaging/contacts.h"
#include "grainlab/imaging/grain_table.h"
#include "grainlab/imaging/segment.h"
#include "grainlab/imaging/synth.h"
#include "grainlab/io/hdf5.h"
#include "grainlab/io/volume_io.h"
#include "grainlab/io/vtk.h"
#include "grainlab/packing/specimen.h"

namespace grainlab::cli {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct StageTimer {
  Json& timings;
  std::string name;
  Clock::time_point start = Clock::now();
  ~StageTimer() { timings[name] = std::round(secondsSince(start) * 1000.0) / 1000.0; }
};

/// One-to-one recovery of the synthetic truth: label whose centroid is nearest a true grain's centroid,
/// within half its radius, and not claimed twice.
int countRecovered(const std::vector<imaging::SynthGrain>& truth, const std::vector<imaging::GrainRecord>& found,
                   double* meanCentroidError, double* meanVolumeError) {
  std::vector<bool> used(found.size(), false);
  int ok = 0;
  double ce = 0, ve = 0;
  for (const auto& t : truth) {
    double best = 1e300;
    std::size_t bi = found.size();
    for (std::size_t k = 0; k < found.size(); ++k) {
      double d = (found[k].centroid - t.centroid).norm();
      if (d < best) { best = d; bi = k; }
    }
    if (bi < found.size() && !used[bi] && best < 0.5 * t.equivalentRadius) {
      used[bi] = true;
      ++ok;
      ce += best;
      ve += std::abs(found[bi].volume - t.voxelVolume) / t.voxelVolume;
    }
  }
  *meanCentroidError = ok ? ce / ok : 0.0;
  *meanVolumeError = ok ? ve / ok : 0.0;
  return ok;
}

}  // namespace

void runDemo(const DemoOptions& o) {
  const auto tStart = Clock::now();
  ensureDirectory(o.outDir);
  const fs::path out(o.outDir);
  Json timings = Json::object();
  Json outputs = Json::array();
  auto note = [&outputs](const std::string& file, const std::string& what) { outputs.push_back({{"file", file}, {"what", what}}); };

  // ---- 1. synthetic CT stack -------------------------------------------------------------------
  imaging::SynthOptions so;
  so.grainCount = o.grains;
  so.shape = imaging::GrainShape::Mixed;  // spheres, ellipsoids and irregular blobs
  so.radiusMin = 8.0;
  so.radiusMax = 11.0;
  so.voxelSize = 35e-6;                   // 35 um voxels: grains of ~0.6-0.8 mm diameter (seed sand)
  so.cylinder = true;
  so.blurSigma = 0.8;
  so.snr = 5.0;
  so.secondScan = false;
  so.seed = o.seed;
  imaging::SynthResult syn;
  {
    StageTimer t{timings, "synthesize"};
    logInfo(fmt::format("[1/6] synthesizing a CT stack of {} grains", o.grains));
    syn = imaging::synthesizePacking(so);
  }
  const auto& grey = syn.scan0.grey;
  io::writeVolume((out / "grey.h5").string(), grey);
  io::writeImageVti((out / "grey.vti").string(), grey, "grey");
  note("grey.h5", "synthetic grey volume (HDF5, voxel size and origin attributes)");
  note("grey.vti", "synthetic grey volume for ParaView (Slice / Volume)");

  // ---- 2. segmentation: filter, threshold, watershed, labels -------------------------------------
  imaging::SegmentOptions seg;
  seg.filter = imaging::SegmentOptions::Filter::Gaussian;
  seg.sigma = 1.0;
  imaging::SegmentResult segr;
  {
    StageTimer t{timings, "segment"};
    logInfo("[2/6] filtering, thresholding and separating grains (distance transform + watershed)");
    segr = imaging::segmentGrains(grey, seg);
  }
  if (segr.report.regions == 0) throw Error(ErrorKind::Numerical, "demo: segmentation found no grains");
  io::writeVolume((out / "labels.h5").string(), segr.labels);
  io::writeImageVti((out / "labels.vti").string(), segr.labels, "label");
  io::writeLabelSurfacesVtp((out / "grain_surfaces.vtp").string(), segr.labels);
  note("labels.h5", "label volume (int32)");
  note("labels.vti", "label volume for ParaView (colour by 'label')");
  note("grain_surfaces.vtp", "grain surface meshes (cell array grain_id)");
  writeImageView((out / "labels.vti").string(), "label", "demo: segmented labels (three slices)");
  writeSurfaceView((out / "grain_surfaces.vtp").string(), "demo: grain surfaces coloured by grain_id");
  note("labels_vti_view.py", "ParaView view of labels.vti (pvbatch labels_vti_view.py --screenshot x.png)");
  note("grain_surfaces_vtp_view.py", "ParaView view of grain_surfaces.vtp");

  // ---- 3. grain table and contacts ---------------------------------------------------------------
  std::vector<imaging::GrainRecord> grains;
  std::vector<imaging::Contact> contacts;
  double meanCoordination = 0;
  {
    StageTimer t{timings, "grain_table"};
    logInfo(fmt::format("[3/6] measuring {} grains and their contacts", segr.report.regions));
    grains = imaging::measureGrains(segr.labels, {}, &grey);
    contacts = imaging::findContacts(segr.labels, {}, &grey);
    meanCoordination = imaging::setCoordination(grains, contacts);
  }
  imaging::writeGrainCsv((out / "grains.csv").string(), grains, segr.labels);
  note("grains.csv", "grain table: id, volume, equivalent_radius, x, y, z, inscribed_radius, coordination_number, ...");
  writeCsv((out / "contacts.csv").string(), imaging::contactTable(contacts));
  note("contacts.csv", "contacts between grains: labels, area, point, normal");
  double centroidErr = 0, volumeErr = 0;
  const int recovered = countRecovered(syn.scan0.grains, grains, &centroidErr, &volumeErr);

  // ---- 4. HCP agglomerates -----------------------------------------------------------------------
  packing::SpecimenOptions po;
  po.kind = packing::PackingKind::Hcp;
  po.hcp.radius = 1.8 * so.voxelSize;   // ~80 sub-spheres per grain
  std::vector<packing::Agglomerate> aggs;
  packing::OverlapReport overlapRep;
  {
    StageTimer t{timings, "agglomerates"};
    logInfo("[4/6] building an HCP agglomerate of bonded sub-spheres for every grain");
    aggs = packing::packAllLabels(segr.labels, po);
    // neighbouring grains touch: remove boundary sub-spheres that overlap another agglomerate
    overlapRep = packing::resolveOverlaps(aggs, 0.02);
  }
  if (aggs.empty()) throw Error(ErrorKind::Numerical, "demo: no agglomerate could be built");
  std::size_t nSpheres = 0, nBonds = 0;
  double fidelitySum = 0;
  std::vector<Vec3> sc;
  std::vector<double> sr;
  std::vector<int> sagg;
  for (const auto& a : aggs) {
    nSpheres += a.size();
    nBonds += a.bonds.size();
    fidelitySum += std::abs(a.fidelity.volumeError);
    for (std::size_t k = 0; k < a.size(); ++k) {
      sc.push_back(a.centers[k]);
      sr.push_back(a.radii[k]);
      sagg.push_back(a.grainId);
    }
  }
  io::writeParticlesVtu((out / "agglomerates.vtu").string(), sc, sr, {io::DataArray::ints("agglomerate_id", sagg)});
  note("agglomerates.vtu", "sub-spheres of all agglomerates (Glyph: Sphere, scale by radius)");
  writeSpheresView((out / "agglomerates.vtu").string(), "agglomerate_id", "demo: HCP agglomerates coloured by agglomerate_id");
  note("agglomerates_vtu_view.py", "ParaView view of agglomerates.vtu");

  // ---- 5. bonded DEM oedometer ---------------------------------------------------------------------
  // The specimen: grain ids and positions from the grain table; mould radius from the synthetic
  // stack; platens at the extreme sub-sphere surfaces.
  double zmin = 1e300, zmax = -1e300;
  for (std::size_t k = 0; k < sc.size(); ++k) {
    zmin = std::min(zmin, sc[k].z() - sr[k]);
    zmax = std::max(zmax, sc[k].z() + sr[k]);
  }
  double rmax = 0;
  for (std::size_t k = 0; k < sc.size(); ++k)
    rmax = std::max(rmax, std::hypot(sc[k].x() - syn.cylinderAxisPoint.x(), sc[k].y() - syn.cylinderAxisPoint.y()) + sr[k]);
  // Recentre on the mould axis so the cylinder of the experiment bundle (axis = z through x=y=0) fits.
  const Vec3 shift(-syn.cylinderAxisPoint.x(), -syn.cylinderAxisPoint.y(), -zmin);
  for (auto& a : aggs)
    for (auto& c : a.centers) c += shift;

  dem::Experiment ex;
  ex.test = dem::TestKind::Oedometer;
  ex.description = "grainlab demo: synthetic CT grains as HCP agglomerates, 1D compression";
  ex.specimen.shape = dem::SpecimenShape::Cylinder;
  ex.specimen.radius = std::max(syn.cylinderRadius, rmax) * 1.001;
  ex.specimen.height = (zmax - zmin) * 1.001;
  ex.specimen.bottomZ = 0.0;
  ex.density = 2650.0;
  ex.movingPlaten = dem::MovingPlaten::Top;
  ex.axialStrainRate = 20.0;  // 1/s with density scaling 1000: inertial number ~1e-2 (see summary)
  ex.curves = Table({"axial_strain"});
  const int samples = 40;
  for (int i = 1; i <= samples; ++i) ex.curves.addRow({o.finalStrain * i / samples});
  dem::Scan s0;
  s0.file = "scan_000.csv";
  for (std::size_t g = 0; g < aggs.size(); ++g) {
    Vec3 c = Vec3::Zero();
    for (const auto& p : aggs[g].centers) c += p;
    c /= static_cast<double>(aggs[g].size());
    s0.ids.push_back(aggs[g].grainId);
    s0.positions.push_back(c);
    double v = aggs[g].fidelity.grainVolume > 0 ? aggs[g].fidelity.grainVolume : aggs[g].fidelity.sphereVolume;
    s0.radii.push_back(std::cbrt(3.0 * v / (4.0 * units::pi)));
  }
  dem::Scan s1 = s0;
  s1.file = "scan_001.csv";
  s1.axialStrain = o.finalStrain;
  ex.scans = {s0, s1};

  dem::Model model;  // grainlab baseline + bonded agglomerates with seed-like parallel bonds
  model.setGrains("agglomerates");
  model.set("contact.normal_stiffness", 2.0e5);
  model.set("contact.friction", 0.5);
  model.set("bond.tensile_strength_mean", 30e6);
  model.set("bond.tensile_strength_sd", 7.5e6);
  model.set("bond.shear_strength_mean", 30e6);
  model.set("bond.shear_strength_sd", 7.5e6);
  model.set("bond.normal_stiffness", 2.0e14);
  model.set("bond.shear_stiffness", 0.8e14);
  model.set("time.density_scaling", 1000.0);

  dem::SpecimenOptions dso = dem::makeSpecimenOptions(model, ex.density);
  std::vector<std::int64_t> ids;
  for (const auto& a : aggs) ids.push_back(a.grainId);
  dem::Specimen spec = dem::specimenFromAgglomerates(aggs, ids, dso);

  dem::RunOptions ro;
  ro.threads = o.threads;
  ro.outDir = (out / "dem").string();
  ro.vtkFrames = 10;
  ensureDirectory(ro.outDir);
  Progress progress("DEM compression", 1000, "permille");
  ro.progress = [&progress](double strain, double target) {
    progress.update(static_cast<std::uint64_t>(1000.0 * std::clamp(strain / target, 0.0, 1.0)));
  };
  dem::SimulationResult res;
  {
    StageTimer t{timings, "dem"};
    logInfo(fmt::format("[5/6] bonded DEM: {} agglomerates, {} spheres, {} bonds, oedometer to {:.1f} % strain",
                        aggs.size(), nSpheres, nBonds, 100.0 * o.finalStrain));
    res = dem::runExperiment(ex, model, std::move(spec), ro);
    progress.finish();
  }
  dem::writeSimulationResult(ro.outDir, res, ex);
  writeSimulationView(ro.outDir, "demo oedometer: spheres coloured by fracture, force chains, broken bonds by mode");
  dem::writeExperiment((out / "specimen_bundle").string(), ex);
  note("dem/load.csv", "DEM curves: axial_strain, axial_displacement, top_force, bottom_force, axial_stress, ...");
  note("dem/history.h5", "DEM history (HDF5)");
  note("specimen_bundle/experiment.json", "the demo specimen as a grainlab-experiment/1 bundle (grainlab simulate --from-experiment)");

  // ---- 6. summary, plots, report -------------------------------------------------------------------
  logInfo("[6/6] plots and report");
  const Table& cv = res.curves;
  Table ss({"axial_strain", "axial_stress"});
  for (std::size_t r = 0; r < cv.rows(); ++r) ss.addRow({cv.at(r, "axial_strain"), cv.at(r, "axial_stress")});
  writeCsv((out / "stress_strain.csv").string(), ss);
  note("stress_strain.csv", "axial stress (Pa) vs axial strain of the DEM oedometer");

  Json figures = Json::array();
  if (gnuplotAvailable()) {
    std::vector<double> e = cv.col("axial_strain"), s = cv.col("axial_stress");
    for (auto& v : e) v *= 100.0;
    for (auto& v : s) v /= 1e6;
    Plot p1("1D compression of the demo specimen (bonded DEM)", "axial strain (%)", "axial stress (MPa)");
    p1.add({"top platen stress", e, s, "linespoints"});
    p1.render((out / "stress_strain").string());
    figures.push_back({{"file", "stress_strain.png"}, {"caption", "Axial stress vs strain (top platen)"}});
    std::vector<double> top = cv.col("top_force"), bottom = cv.col("bottom_force");
    Plot p2("Load cells: top vs bottom platen", "axial strain (%)", "force (N)");
    p2.add({"top", e, top, "lines"}).add({"bottom", e, bottom, "lines"});
    p2.render((out / "platen_forces").string());
    figures.push_back({{"file", "platen_forces.png"}, {"caption", "Force on the top and bottom platens"}});
    if (cv.has("fractured_fraction")) {
      std::vector<double> f = cv.col("fractured_fraction");
      for (auto& v : f) v *= 100.0;
      Plot p3("Fractured agglomerates (>= 5 % of initial bonds broken)", "axial strain (%)", "fractured (%)");
      p3.add({"fractured", e, f, "lines"});
      if (cv.has("broken_bond_fraction")) {
        std::vector<double> b = cv.col("broken_bond_fraction");
        for (auto& v : b) v *= 100.0;
        p3.add({"broken bonds", e, b, "lines"});
      }
      p3.render((out / "fracture").string());
      figures.push_back({{"file", "fracture.png"}, {"caption", "Fractured agglomerates and broken bonds vs strain"}});
    }
    std::vector<double> req;
    for (const auto& g : grains) req.push_back(g.equivalentRadius * 1e6);
    if (!req.empty()) {
      auto [lo, hi] = std::minmax_element(req.begin(), req.end());
      auto [c, n] = histogram(req, 10, *lo * 0.95, *hi * 1.05);
      Plot p4("Grain size distribution (segmented)", "equivalent radius (um)", "grains");
      p4.add({"grains", c, n, "boxes"});
      p4.render((out / "grain_sizes").string());
      figures.push_back({{"file", "grain_sizes.png"}, {"caption", "Equivalent radii of the segmented grains"}});
    }
  }

  double peak = 0;
  for (double v : cv.col("axial_stress")) peak = std::max(peak, v);
  const double ff = cv.has("fractured_fraction") && cv.rows() ? cv.col("fractured_fraction").back() : 0.0;
  Json summary;
  summary["title"] = "grainlab demo: CT grains to bonded DEM";
  summary["summary"] = fmt::format(
      "A synthetic CT stack of {} touching grains ({}x{}x{} voxels of {:.0f} um, blur and noise at SNR {}) was "
      "segmented into {} grains ({} of {} recovered one-to-one, mean centroid error {:.2f} voxels, mean volume "
      "error {:.1f} %). Each grain became an HCP agglomerate ({} sub-spheres, {} parallel bonds in all) and the "
      "specimen was compressed in a rigid cylindrical mould to {:.1f} % axial strain: peak axial stress {:.3g} MPa, "
      "{:.1f} % of agglomerates fractured.",
      syn.scan0.grains.size(), grey.nx(), grey.ny(), grey.nz(), so.voxelSize * 1e6, so.snr, grains.size(), recovered,
      syn.scan0.grains.size(), centroidErr / so.voxelSize, 100.0 * volumeErr, nSpheres, nBonds, 100.0 * o.finalStrain,
      peak / 1e6, 100.0 * ff);
  summary["key_numbers"] = {
      {"synthetic_grains", syn.scan0.grains.size()},
      {"segmented_grains", grains.size()},
      {"recovered_one_to_one", recovered},
      {"mean_centroid_error_voxels", centroidErr / so.voxelSize},
      {"mean_volume_error", volumeErr},
      {"otsu_or_intermeans_threshold", segr.threshold},
      {"contacts", contacts.size()},
      {"mean_coordination", meanCoordination},
      {"agglomerates", aggs.size()},
      {"sub_spheres", nSpheres},
      {"parallel_bonds", nBonds},
      {"mean_abs_hcp_volume_error", fidelitySum / static_cast<double>(aggs.size())},
      {"overlapping_sub_spheres_removed", overlapRep.spheresRemoved},
      {"max_inter_agglomerate_overlap_before", overlapRep.maxOverlapBefore},
      {"dem_steps", res.steps},
      {"dem_timestep_s", res.timestep},
      {"dem_critical_timestep_s", res.criticalTimestep},
      {"peak_axial_stress_Pa", peak},
      {"final_fractured_fraction", ff},
      {"bond_breaks", res.breaks.size()},
      {"max_inertial_number", res.maxInertialNumber},
      {"wall_seconds_total", secondsSince(tStart)},
  };
  summary["timings_s"] = timings;
  summary["figures"] = figures;
  summary["outputs"] = outputs;
  summary["provenance"] = Json::parse(Provenance::current().toJsonString());
  summary["paraview"] =
      "paraview --script=dem/view.py   # ready view: sphere glyphs by radius, fracture colours, force-chain tubes\n"
      "paraview dem/particles.pvd   # Glyph (Sphere, Scale Array radius, factor 2), colour by fractured\n"
      "paraview dem/contacts.pvd    # Tube, radius by force\n"
      "paraview grain_surfaces.vtp labels.vti grey.vti";
  writeJsonAtomic((out / "summary.json").string(), summary);
  std::string report = buildAnyRunReport(o.outDir);
  fmt::print("grainlab demo: {} grains segmented ({} recovered), {} agglomerates / {} spheres / {} bonds, peak stress "
             "{:.3g} MPa at {:.1f} % strain, {} bond breaks; report: {}\n",
             grains.size(), recovered, aggs.size(), nSpheres, nBonds, peak / 1e6, 100.0 * o.finalStrain,
             res.breaks.size(), report);
}

}  // namespace grainlab::cli
