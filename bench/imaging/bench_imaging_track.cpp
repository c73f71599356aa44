// Tracking validation on the issue-3 "Done when" phantom: >= 200 non-spherical grains at 10-20
// voxels per radius, SNR 5, two scans with known rigid motions and a split grain, both scans
// segmented by the default pipeline, then tracked. Prints translation / rotation error statistics.
// Usage: bench_imaging_track [SHAPE=ellipsoid] [GRAINS=210] [RMIN=10] [RMAX=14] [SEED=5] [MODE=default] [SNR=5]
//   MODE: comma-separated list, each tracked on the same phantom: default (both-way neighbour pass) |
//         nojoint (first pass only) | joint (session-2 one-way neighbour pass) | jointN (N one-way passes) |
//         shareX (one-way, neighbourShareMin = X) | sym (both ways, = default) | icX / symX (inverse-
//         compositional joint pass, samples with |template gradient| >= X contrast) | icmX / symmX (IC with
//         the Jacobian of the noise-free model) | modelN (model-based pass, N sweeps) | axes (no registration);
//         suffixes :tol=X (Gauss-Newton step tolerance, rad; translation 10 X voxel), :norobust, :passes=N.
//   Env: GRAINLAB_TRACK_CACHE=PREFIX (keep the segmentations), GRAINLAB_TRACK_VERBOSE (per triaxial grain),
//        GRAINLAB_TRACK_DENOISE=SIGMA_S,SIGMA_R (bilateral filter before tracking), GRAINLAB_TRACK_SIGMA /
//        _PSIGMA / _JDATA / _MSIGMA / _MDATA / _MGRAD (registrationSigma, partitionSigma, jointDataSigma,
//        modelSigma, modelDataSigma, modelGradientMin). Ellipsoids: also the Cramer-Rao bound per grain.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "grainlab/imaging/filters.h"
#include "grainlab/imaging/grain_table.h"
#include "grainlab/imaging/motion_bound.h"
#include "grainlab/imaging/segment.h"
#include "grainlab/imaging/synth.h"
#include "grainlab/imaging/track.h"

using namespace grainlab;
using namespace grainlab::imaging;

namespace {
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))];
}
}  // namespace

int main(int argc, char** argv) {
  using clk = std::chrono::steady_clock;
  auto secs = [](clk::time_point a) { return std::chrono::duration<double>(clk::now() - a).count(); };
  SynthOptions so;
  so.shape = parseGrainShape(argc > 1 ? argv[1] : "ellipsoid");
  so.grainCount = argc > 2 ? std::atoi(argv[2]) : 210;
  so.radiusMin = argc > 3 ? std::atof(argv[3]) : 10;
  so.radiusMax = argc > 4 ? std::atof(argv[4]) : 14;
  so.seed = argc > 5 ? std::strtoull(argv[5], nullptr, 10) : 5;
  const std::string mode = argc > 6 ? argv[6] : "default";
  so.aspectMax = 1.7;
  so.snr = argc > 7 ? std::atof(argv[7]) : 5.0;
  so.fragments = 2;
  if (const char* e = std::getenv("GRAINLAB_SYNTH_GAP")) so.contactGap = std::atof(e);
  auto t = clk::now();
  SynthResult s = synthesizePacking(so);
  const double tSynth = secs(t);
  const double h = so.voxelSize;
  SegmentOptions sg;
  sg.watershed.mergeRatio = 0;
  t = clk::now();
  // GRAINLAB_TRACK_CACHE=PREFIX: keep the two segmentations in PREFIX_labels{0,1}.bin (int32 raw)
  // so that repeated runs on the same phantom only re-track
  SegmentResult a, b;
  const char* cache = std::getenv("GRAINLAB_TRACK_CACHE");
  auto load = [&](const std::string& f, LabelVolume& L) {
    std::FILE* fp = std::fopen(f.c_str(), "rb");
    if (!fp) return false;
    L = s.scan0.labels.like<std::int32_t>(0);
    L.setVoxelSize(s.scan0.labels.voxelSize3());
    const bool ok = std::fread(L.data(), sizeof(std::int32_t), L.size(), fp) == L.size();
    std::fclose(fp);
    return ok;
  };
  auto save = [&](const std::string& f, const LabelVolume& L) {
    std::FILE* fp = std::fopen(f.c_str(), "wb");
    if (!fp) return;
    std::fwrite(L.data(), sizeof(std::int32_t), L.size(), fp);
    std::fclose(fp);
  };
  if (!(cache && load(std::string(cache) + "_labels0.bin", a.labels) && load(std::string(cache) + "_labels1.bin", b.labels))) {
    a = segmentGrains(s.scan0.grey, sg);
    b = segmentGrains(s.scan1.grey, sg);
    if (cache) { save(std::string(cache) + "_labels0.bin", a.labels); save(std::string(cache) + "_labels1.bin", b.labels); }
  }
  const double tSeg = secs(t);
  auto m0 = matchLabelsByOverlap(s.scan0.labels, a.labels), m1 = matchLabelsByOverlap(s.scan1.labels, b.labels);
  // truth inertia of every scan-0 grain (shape-agnostic "non-spherical" criterion)
  GrainTableOptions go;
  go.inscribed = false;
  std::map<int, Vec3> truthAxes;
  for (const auto& g : measureGrains(s.scan0.labels, go)) truthAxes[g.id] = g.axisLengths;
  std::printf("phantom %s %zu grains r %.0f-%.0f seed %llu SNR %.1f dims %dx%dx%d (synth %.1f s, segment %.1f s)\n",
              grainShapeName(so.shape), s.scan0.grains.size(), so.radiusMin, so.radiusMax,
              static_cast<unsigned long long>(so.seed), so.snr, s.scan0.grey.nx(), s.scan0.grey.ny(), s.scan0.grey.nz(), tSynth, tSeg);
  // GRAINLAB_TRACK_DENOISE=SIGMA_S,SIGMA_R: the pipeline's bilateral filter on both grey scans
  // before tracking (the segmentation above used the unfiltered scans)
  Volume<float> grey0 = s.scan0.grey, grey1 = s.scan1.grey;
  if (const char* e = std::getenv("GRAINLAB_TRACK_DENOISE")) {
    double ss = 1, sr = 0.3;
    std::sscanf(e, "%lf,%lf", &ss, &sr);
    t = clk::now();
    grey0 = bilateralFilter(grey0, ss, sr);
    grey1 = bilateralFilter(grey1, ss, sr);
    std::printf("bilateral denoise sigma_s %.2f sigma_r %.2f (%.1f s)\n", ss, sr, secs(t));
  }
  std::string modes = mode + ",";
  for (std::size_t pos = 0, next; (next = modes.find(',', pos)) != std::string::npos; pos = next + 1) {
  std::string md = modes.substr(pos, next - pos);
  TrackOptions to;
  // suffixes ":tol=X" (Gauss-Newton convergence: rotation step X rad, translation step 10 X voxel)
  // and ":norobust" modify the mode
  const std::string label = md;
  for (std::size_t c; (c = md.rfind(':')) != std::string::npos; md.resize(c)) {
    const std::string suf = md.substr(c + 1);
    if (suf.rfind("tol=", 0) == 0) { to.convergenceRotation = std::atof(suf.c_str() + 4); to.convergenceTranslation = 10 * to.convergenceRotation; }
    else if (suf == "norobust") to.robust = false;
    else if (suf.rfind("passes=", 0) == 0) to.jointIterations = std::atoi(suf.c_str() + 7);
    else { std::fprintf(stderr, "unknown suffix %s\n", suf.c_str()); return 2; }
  }
  // every mode but "default" and "sym..." is the one-way (session-2) neighbour pass
  if (md != "default") to.symmetric = false;
  if (md == "nojoint") { to.jointIterations = 0; to.modelSweeps = 0; }
  else if (md == "axes") to.refine = false;
  else if (md == "joint") to.modelSweeps = 0;
  else if (md.rfind("share", 0) == 0) { to.modelSweeps = 0; to.neighbourShareMin = std::atof(md.c_str() + 5); }
  else if (md.rfind("joint", 0) == 0 && md.size() > 5) { to.modelSweeps = 0; to.jointIterations = std::atoi(md.c_str() + 5); }
  else if (md.rfind("model", 0) == 0 && md.size() > 5) to.modelSweeps = std::atoi(md.c_str() + 5);
  else if (md != "default" && md.rfind("ic", 0) != 0 && md.rfind("sym", 0) != 0) { std::fprintf(stderr, "unknown mode %s\n", md.c_str()); return 2; }
  if (std::getenv("GRAINLAB_TRACK_SYMMETRIC")) to.symmetric = true;
  if (md.rfind("icm", 0) == 0 || md.rfind("symm", 0) == 0) {
    to.modelSweeps = 0;
    to.jointInverseCompositional = to.jointModelJacobian = true;
    to.symmetric = md[0] == 's';
    to.jointGradientMin = std::atof(md.c_str() + (to.symmetric ? 4 : 3));
  } else if (md.rfind("ic", 0) == 0) { to.modelSweeps = 0; to.jointInverseCompositional = true; to.jointGradientMin = md.size() > 2 ? std::atof(md.c_str() + 2) : 0.0; }
  else if (md.rfind("sym", 0) == 0) { to.modelSweeps = 0; to.symmetric = true; to.jointInverseCompositional = md.size() > 3; to.jointGradientMin = md.size() > 3 ? std::atof(md.c_str() + 3) : 0.0; }
  if (const char* e = std::getenv("GRAINLAB_TRACK_JDATA")) to.jointDataSigma = std::atof(e);
  if (const char* e = std::getenv("GRAINLAB_TRACK_MSIGMA")) to.modelSigma = std::atof(e);
  if (const char* e = std::getenv("GRAINLAB_TRACK_MDATA")) to.modelDataSigma = std::atof(e);
  if (const char* e = std::getenv("GRAINLAB_TRACK_MGRAD")) to.modelGradientMin = std::atof(e);
  if (const char* e = std::getenv("GRAINLAB_TRACK_SIGMA")) to.registrationSigma = std::atof(e);
  if (const char* e = std::getenv("GRAINLAB_TRACK_PSIGMA")) to.partitionSigma = std::atof(e);
  if (std::getenv("GRAINLAB_TRACK_NOROBUST")) to.robust = false;
  t = clk::now();
  const std::clock_t cpu0 = std::clock();
  TrackResult tr = trackGrains(a.labels, b.labels, to, &grey0, &grey1);
  const double tTrack = secs(t), cpuTrack = double(std::clock() - cpu0) / CLOCKS_PER_SEC;
  std::map<int, const GrainTrack*> byId0;
  for (const auto& x : tr.tracks) byId0[x.id0] = &x;
  std::vector<double> et, er, erAll, binned[4], zr, zt, crbRms, pOver, errOverCrb;
  int fracturedTruth = 0, fracturedOk = 0, unsegmented = 0, wrongMatch = 0;
  for (std::size_t n = 0; n < s.motions.size(); ++n) {
    const SynthMotion& mo = s.motions[n];
    const SynthGrain& g = s.scan0.grains[n];
    if (!m0.count(mo.id)) { ++unsegmented; continue; }
    const GrainTrack& x = *byId0.at(m0.at(mo.id));
    if (mo.fractured) {
      ++fracturedTruth;
      bool ok = x.fractured && x.fragments.size() == mo.fragmentIds.size();
      for (int f : mo.fragmentIds)
        ok = ok && m1.count(f) && std::find(x.fragments.begin(), x.fragments.end(), m1.at(f)) != x.fragments.end();
      fracturedOk += ok;
      continue;
    }
    if (g.touchesBoundary) continue;
    if (!m1.count(mo.id)) { ++unsegmented; continue; }
    if (x.id1 != m1.at(mo.id)) { ++wrongMatch; continue; }
    Vec3 truthT = mo.translation + (mo.rotation.toRotationMatrix() - Mat3::Identity()) * (g.centroid - g.centre);
    et.push_back((x.translation - truthT).norm() / h);
    double e = Eigen::AngleAxisd(x.rotation * mo.rotation.inverse()).angle() * 180.0 / 3.14159265358979323846;
    erAll.push_back(e);
    if (x.rotationSigmaDeg > 0) zr.push_back(e / x.rotationSigmaDeg);
    if (x.translationSigma > 0) zt.push_back(et.back() * h / x.translationSigma);
    Vec3 ax = truthAxes[mo.id];
    const double aniso = std::min(ax[0] / ax[1], ax[1] / ax[2]);
    binned[aniso < 1.15 ? 0 : aniso < 1.25 ? 1 : aniso < 1.4 ? 2 : 3].push_back(e);
    if (ax[0] / ax[1] > 1.15 && ax[1] / ax[2] > 1.15) {
      er.push_back(e);
      if (so.shape == GrainShape::Ellipsoid && so.snr > 0) {
        // lower bound of an unbiased estimator: RMS error sqrt(tr C) and P(|error| > 1 deg) by Monte Carlo
        const Mat3 Cr = ellipsoidMotionBound(g.radii / h, so.grainValue - so.backgroundValue,
                                             std::abs(so.grainValue - so.backgroundValue) / so.snr,
                                             std::sqrt(so.blurSigma * so.blurSigma + 1.0 / 12))
                            .topLeftCorner<3, 3>();
        crbRms.push_back(std::sqrt(Cr.trace()) * 180.0 / 3.14159265358979323846);
        Eigen::LLT<Mat3> llt(Cr);
        std::mt19937_64 rng(1234 + mo.id);
        std::normal_distribution<double> nd;
        int over = 0;
        const int trials = 4000;
        for (int q = 0; q < trials; ++q) over += (llt.matrixL() * Vec3(nd(rng), nd(rng), nd(rng))).norm() * 180.0 / 3.14159265358979323846 > 1.0;
        pOver.push_back(double(over) / trials);
        errOverCrb.push_back(e / crbRms.back());
      }
      if (std::getenv("GRAINLAB_TRACK_VERBOSE"))
        std::printf("  grain %d rot %.2f deg err %.3f deg (sigma %.3f) trans err %.3f vox residual %.4f crb_rms %.3f\n", mo.id,
                    mo.rotationDeg, e, x.rotationSigmaDeg, et.back(), x.residual, crbRms.empty() ? 0.0 : crbRms.back());
    }
  }
  std::printf("mode %s (track %.1f s wall, %.1f s CPU)\n", label.c_str(), tTrack, cpuTrack);
  std::printf("translation (vox, %zu grains): median %.3f p95 %.3f max %.3f\n", et.size(), quantile(et, 0.5), quantile(et, 0.95),
              et.empty() ? 0.0 : *std::max_element(et.begin(), et.end()));
  std::printf("rotation, triaxial grains (deg, %zu): median %.3f p95 %.3f max %.3f | all grains (%zu): median %.3f max %.3f\n",
              er.size(), quantile(er, 0.5), quantile(er, 0.95), er.empty() ? 0.0 : *std::max_element(er.begin(), er.end()),
              erAll.size(), quantile(erAll, 0.5), erAll.empty() ? 0.0 : *std::max_element(erAll.begin(), erAll.end()));
  if (!crbRms.empty()) {
    double expected = 0, pAll = 1;
    for (double p : pOver) { expected += p; pAll *= 1 - p; }
    std::printf("Cramer-Rao bound (isolated ellipsoid, unbiased estimator), triaxial: RMS error median %.3f max %.3f deg | "
                "error / bound median %.2f | expected grains > 1 deg %.2f, P(all < 1 deg) %.3f\n",
                quantile(crbRms, 0.5), *std::max_element(crbRms.begin(), crbRms.end()), quantile(errOverCrb, 0.5), expected, pAll);
  }
  const char* binName[4] = {"< 1.15", "1.15-1.25", "1.25-1.4", ">= 1.4"};
  std::printf("rotation by min axis ratio:");
  for (int q = 0; q < 4; ++q)
    std::printf(" [%s] n %zu median %.2f max %.2f |", binName[q], binned[q].size(), quantile(binned[q], 0.5),
                binned[q].empty() ? 0.0 : *std::max_element(binned[q].begin(), binned[q].end()));
  std::printf("\n");
  std::printf("error / reported sigma (largest axis): rotation median %.2f p95 %.2f | translation median %.2f p95 %.2f\n",
              quantile(zr, 0.5), quantile(zr, 0.95), quantile(zt, 0.5), quantile(zt, 0.95));
  std::printf("fractured %d/%d right | unsegmented %d wrong match %d | lost %zu appeared %zu\n", fracturedOk, fracturedTruth,
              unsegmented, wrongMatch, tr.lost.size(), tr.appeared.size());
  }
  return 0;
}
