// The whole fusion chain on one synthetic specimen with DEM truth (see synthetic_chain.h).
#include "grainlab/fusion/synthetic_chain.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include "grainlab/core/error.h"
#include "grainlab/imaging/contacts.h"
#include "grainlab/imaging/filters.h"
#include "grainlab/imaging/grain_table.h"
#include "grainlab/imaging/segment.h"
#include "grainlab/xrd/crystal.h"
#include "grainlab/xrd/dem_bridge.h"
#include "grainlab/xrd/simulate.h"
#include "grainlab/xrd/stiffness.h"
#include "grainlab/xrd/strain_fit.h"

namespace grainlab::fusion {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  return v[h];
}

/// Grey volume of the spheres: partial volume by supersampling of boundary voxels, values clamped
/// to [0, 1] where DEM spheres overlap.
Volume<float> rasterise(const std::vector<ForceGrain>& spheres, const Vec3& lo, const Vec3& hi, double h, int margin,
                        int ss) {
  const Vec3 ext = hi - lo;
  const int nx = static_cast<int>(std::ceil(ext.x() / h)) + 2 * margin;
  const int ny = static_cast<int>(std::ceil(ext.y() / h)) + 2 * margin;
  const int nz = static_cast<int>(std::ceil(ext.z() / h)) + 2 * margin;
  const Vec3 origin = lo - Vec3::Constant((margin - 0.5) * h);
  Volume<float> v(nx, ny, nz, h, origin, 0.0f);
  const double diag = 0.8660254 * h;
  for (const ForceGrain& s : spheres) {
    const double r = s.radius;
    const Vec3 c = s.centroid;
    const Vec3 a = (c - origin - Vec3::Constant(r + h)) / h, b = (c - origin + Vec3::Constant(r + h)) / h;
    for (int k = std::max(0, static_cast<int>(std::floor(a.z()))); k <= std::min(nz - 1, static_cast<int>(std::ceil(b.z()))); ++k)
      for (int j = std::max(0, static_cast<int>(std::floor(a.y()))); j <= std::min(ny - 1, static_cast<int>(std::ceil(b.y()))); ++j)
        for (int i = std::max(0, static_cast<int>(std::floor(a.x()))); i <= std::min(nx - 1, static_cast<int>(std::ceil(b.x()))); ++i) {
          const Vec3 p = v.position(i, j, k);
          const double d = (p - c).norm();
          double frac;
          if (d <= r - diag) frac = 1;
          else if (d >= r + diag) continue;
          else {
            int in = 0;
            for (int u = 0; u < ss; ++u)
              for (int w = 0; w < ss; ++w)
                for (int t = 0; t < ss; ++t) {
                  const Vec3 q = p + h * Vec3((u + 0.5) / ss - 0.5, (w + 0.5) / ss - 0.5, (t + 0.5) / ss - 0.5);
                  in += (q - c).squaredNorm() <= r * r;
                }
            frac = static_cast<double>(in) / (ss * ss * ss);
          }
          float& x = v(i, j, k);
          x = static_cast<float>(std::min(1.0, x + frac));
        }
  }
  return v;
}

double angleDeg(const Vec3& a, const Vec3& b) {
  const double na = a.norm(), nb = b.norm();
  if (!(na > 0) || !(nb > 0)) return 180;
  return std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0)) * 180 / std::numbers::pi;
}

}  // namespace

ChainResult runSyntheticChain(const OedometerState& st, const Vec3& boxMin, const Vec3& boxMaxIn, const ChainOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const SyntheticForceCase& truth = st.truth;
  const int nd = static_cast<int>(truth.grains.size());
  if (nd == 0) throwValue("synthetic chain", "grains", "0", "the DEM state has no grains", "> 0");
  ChainResult r;
  r.demGrains = nd;
  double rmin = 1e300;
  for (const ForceGrain& g : truth.grains) rmin = std::min(rmin, g.radius);
  const double h = o.voxelSize > 0 ? o.voxelSize : rmin / 7;
  Vec3 boxMax = boxMaxIn;
  boxMax.z() = boxMaxIn.z() * (1.0 - st.axialStrain) + boxMin.z() * st.axialStrain;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> nd01(0, 1);

  // 1. CT: rasterise, blur, noise; segment; grains; contacts.
  Volume<float> grey = rasterise(truth.grains, boxMin, boxMax, h, 3, std::max(1, o.supersample));
  if (o.blurSigma > 0) grey = imaging::gaussianFilter(grey, o.blurSigma);
  if (o.snr > 0)
    for (float& x : grey.values()) x += static_cast<float>(nd01(rng) / o.snr);
  imaging::SegmentOptions so;
  const imaging::SegmentResult seg = imaging::segmentGrains(grey, so);
  r.threshold = seg.threshold;
  imaging::GrainTableOptions go;
  go.inscribed = false;
  const std::vector<imaging::GrainRecord> recs = imaging::measureGrains(seg.labels, go, &grey);
  r.ctGrains = static_cast<int>(recs.size());
  std::map<int, int> labelIndex;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    labelIndex[recs[i].id] = static_cast<int>(i);
    CtGrain c;
    c.id = recs[i].id;
    c.centroid = recs[i].centroid;
    c.volume = recs[i].volume > 0 ? recs[i].volume : recs[i].voxelVolume;
    r.ct.push_back(c);
  }
  // truth assignment of labels to DEM spheres (evaluation only)
  r.ctToDem.assign(recs.size(), -1);
  std::vector<int> demToCt(nd, -1);
  for (std::size_t i = 0; i < recs.size(); ++i) {
    double best = 1e300;
    int arg = -1;
    for (int g = 0; g < nd; ++g) {
      const double d = (truth.grains[g].centroid - recs[i].centroid).norm();
      if (d < best) { best = d; arg = g; }
    }
    if (arg >= 0 && best < 0.5 * truth.grains[arg].radius && demToCt[arg] < 0) {
      r.ctToDem[i] = arg;
      demToCt[arg] = static_cast<int>(i);
      ++r.ctGrainsMapped;
    }
  }
  imaging::ContactOptions co;
  const std::vector<imaging::Contact> ctc = imaging::findContacts(seg.labels, co, &grey);
  for (const imaging::Contact& c : ctc) {
    auto ia = labelIndex.find(c.a), ib = labelIndex.find(c.b);
    if (ia == labelIndex.end() || ib == labelIndex.end()) continue;
    ForceContact k;
    k.a = ia->second;
    k.b = ib->second;
    k.point = c.point;
    k.normal = -c.normal;  // imaging: a -> b; fusion: into grain a
    r.contacts.push_back(k);
  }
  // grain–wall contacts from the label extents (voxel faces) and the known wall planes
  const Vec3 origin = grey.origin();
  const double tolW = o.wallContactVoxels * h;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const Vec3 lo = origin + (recs[i].bboxMin.cast<double>() - Vec3::Constant(0.5)) * h;
    const Vec3 hi = origin + (recs[i].bboxMax.cast<double>() + Vec3::Constant(0.5)) * h;
    const Vec3& c = recs[i].centroid;
    auto add = [&](int wall, const Vec3& point, const Vec3& normal) {
      ForceContact k;
      k.a = static_cast<int>(i);
      k.b = -1;
      k.boundary = wall;
      k.point = point;
      k.normal = normal;
      r.contacts.push_back(k);
    };
    if (lo.x() - boxMin.x() <= tolW) add(0, Vec3(boxMin.x(), c.y(), c.z()), Vec3::UnitX());
    if (boxMax.x() - hi.x() <= tolW) add(1, Vec3(boxMax.x(), c.y(), c.z()), -Vec3::UnitX());
    if (lo.y() - boxMin.y() <= tolW) add(2, Vec3(c.x(), boxMin.y(), c.z()), Vec3::UnitY());
    if (boxMax.y() - hi.y() <= tolW) add(3, Vec3(c.x(), boxMax.y(), c.z()), -Vec3::UnitY());
    if (lo.z() - boxMin.z() <= tolW) add(4, Vec3(c.x(), c.y(), boxMin.z()), Vec3::UnitZ());
    if (boxMax.z() - hi.z() <= tolW) add(5, Vec3(c.x(), c.y(), boxMax.z()), -Vec3::UnitZ());
  }
  // truth correspondence of the contacts
  std::map<std::pair<int, int>, int> demPair;  // (min, max) or (grain, -1 - wall)
  double meanTrue = 0;
  for (std::size_t k = 0; k < truth.contacts.size(); ++k) {
    const ForceContact& c = truth.contacts[k];
    if (c.b >= 0) demPair[{std::min(c.a, c.b), std::max(c.a, c.b)}] = static_cast<int>(k);
    else demPair[{c.a, -1 - c.boundary}] = static_cast<int>(k);
    meanTrue += truth.trueForce[k].norm();
  }
  meanTrue /= std::max<std::size_t>(1, truth.contacts.size());
  for (std::size_t k = 0; k < truth.contacts.size(); ++k)
    if (truth.trueForce[k].norm() > 1e-6 * meanTrue) ++r.contactsTrue;
  r.contactToDem.assign(r.contacts.size(), -1);
  r.demSign.assign(r.contacts.size(), 0.0);
  r.trueForce.assign(r.contacts.size(), Vec3::Zero());
  std::vector<double> nAng;
  for (std::size_t k = 0; k < r.contacts.size(); ++k) {
    const ForceContact& c = r.contacts[k];
    const int da = r.ctToDem[c.a];
    const int db = c.b >= 0 ? r.ctToDem[c.b] : -1;
    if (da < 0 || (c.b >= 0 && db < 0)) { ++r.contactsFalse; continue; }
    const auto key = c.b >= 0 ? std::make_pair(std::min(da, db), std::max(da, db)) : std::make_pair(da, -1 - c.boundary);
    auto it = demPair.find(key);
    if (it == demPair.end() || truth.trueForce[it->second].norm() <= 1e-6 * meanTrue) { ++r.contactsFalse; continue; }
    const int dk = it->second;
    r.contactToDem[k] = dk;
    r.demSign[k] = truth.contacts[dk].a == da ? 1.0 : -1.0;
    r.trueForce[k] = r.demSign[k] * truth.trueForce[dk];
    ++r.contactsFound;
    nAng.push_back(angleDeg(c.normal, r.demSign[k] * truth.contacts[dk].normal));
  }
  r.normalAngleMedianDeg = median(nAng);

  // 2. 3DXRD of the DEM grain stresses.
  const xrd::Stiffness stiff = xrd::quartzHeyliger2003();
  const xrd::Lattice lat = xrd::quartzLattice();
  const Mat3 R = xrd::realToReciprocalFrame(lat);
  const Mat3 B0 = xrd::bMatrix(lat);
  const std::vector<Mat3> Us = xrd::randomOrientations(nd, o.seed + 17);
  std::vector<xrd::DemGrainStress> dg(nd);
  std::vector<Vec3> xrdPos(nd);
  for (int g = 0; g < nd; ++g) {
    dg[g].id = g;
    dg[g].stress = fromVoigt(truth.grains[g].stress);
    dg[g].compressionPositive = true;
    dg[g].volume = truth.grains[g].volume;
    dg[g].position = truth.grains[g].centroid;
    dg[g].U = Us[g];
    xrdPos[g] = truth.grains[g].centroid + o.xrdPositionNoise * Vec3(nd01(rng), nd01(rng), nd01(rng));
  }
  // the scan frame: sample centred on the rotation axis
  const Vec3 centre = 0.5 * (boxMin + boxMax);
  std::vector<xrd::SimGrain> sim = xrd::demToSimGrains(dg, stiff, R);
  for (xrd::SimGrain& s : sim) s.position -= centre;
  xrd::ScanOptions sco;
  sco.sigmaPixel = o.sigmaPixel;
  sco.sigmaOmega = o.sigmaOmega;
  sco.seed = o.seed + 29;
  const std::vector<xrd::Spot> spots = xrd::simulateScan(sim, lat, xrd::SpaceGroup::P3221, sco);
  std::vector<std::vector<xrd::Spot>> byGrain(nd);
  for (const xrd::Spot& s : spots)
    if (s.grain >= 0 && s.grain < nd) byGrain[s.grain].push_back(s);
  std::vector<XrdGrain> xg;
  std::vector<Vector6d> xStress;
  std::vector<Matrix6d> xCov;
  double se2 = 0;
  int seN = 0;
  std::vector<double> sds;
  xrd::StrainFitOptions fo;
  fo.sign = xrd::SignConvention::TensionPositive;
  for (int g = 0; g < nd; ++g) {
    const Vec3 pos = xrdPos[g] - centre;
    const std::vector<xrd::GObservation> obs = xrd::spotsToObservations(byGrain[g], g, pos, sco);
    if (obs.size() < 12) continue;
    xrd::StrainFitResult fit;
    try {
      fit = xrd::fitStrain(obs, Us[g], B0, fo);
    } catch (const Error&) {
      continue;  // not enough independent g-vectors: the grain is not seen by diffraction
    }
    const Mat3 eTrue = xrd::predictLatticeStrain(dg[g], stiff, R, xrd::SignConvention::TensionPositive);
    const xrd::Vector6 d = fit.strainSampleVoigt - xrd::toVoigt(eTrue);
    se2 += d.squaredNorm();
    seN += 6;
    const xrd::StressResult sr = xrd::stressFromStrain(fit.strainSampleVoigt, fit.covariance, stiff, Us[g], R);
    for (int q = 0; q < 6; ++q) sds.push_back(std::sqrt(std::max(0.0, sr.covariance(q, q))));
    XrdGrain x;
    x.id = g;
    x.centroid = xrdPos[g];
    x.U = Us[g];
    x.intensity = std::max(1e-3, 1.0 + o.intensityNoise * nd01(rng)) * truth.grains[g].volume * 1e12;
    x.completeness = 1;
    xg.push_back(x);
    xStress.push_back(-sr.stress);  // compression positive
    xCov.push_back(sr.covariance);
  }
  r.xrdGrains = static_cast<int>(xg.size());
  r.strainErrorRms = seN > 0 ? std::sqrt(se2 / seN) : 0;
  r.stressSigmaMedian = median(sds);

  // 3. Matching.
  r.match = matchGrains(r.ct, xg);
  for (const MatchPair& p : r.match.pairs) {
    if (r.ctToDem[p.ct] >= 0 && r.ctToDem[p.ct] == xg[p.xrd].id) ++r.matchedCorrect;
    else ++r.matchedWrong;
  }

  // 4. Forces.
  r.grains.resize(recs.size());
  for (std::size_t i = 0; i < recs.size(); ++i) {
    ForceGrain& g = r.grains[i];
    g.centroid = recs[i].centroid;
    g.volume = r.ct[i].volume;
    g.radius = std::cbrt(3 * g.volume / (4 * std::numbers::pi));
    const int x = r.match.ctToXrd.empty() ? -1 : r.match.ctToXrd[i];
    g.hasStress = x >= 0;
    if (x >= 0) {
      g.stress = xStress[x];
      g.covariance = xCov[x];
    }
  }
  for (int w : {4, 5}) {
    const bool any = std::any_of(r.contacts.begin(), r.contacts.end(),
                                 [&](const ForceContact& c) { return c.b < 0 && c.boundary == w; });
    if (!any || w >= static_cast<int>(truth.loads.size())) continue;
    BoundaryLoad l = truth.loads[w];
    l.sigma = Vec3::Constant(std::max(o.loadSigma * l.force.norm(), 1e-9));
    r.loads.push_back(l);
  }
  if (r.contacts.empty()) throwValue("synthetic chain", "contacts", "0", "the CT found no contacts", "> 0");
  r.solution = solveContactForces(r.grains, r.contacts, r.loads, o.forces);

  // 5. Comparison over the found contacts.
  std::vector<double> rel, ang, falseF, trueF;
  std::vector<Vec3> tf, ef;
  for (std::size_t k = 0; k < r.contacts.size(); ++k) {
    const Vec3& e = r.solution.force[k];
    if (r.contactToDem[k] < 0) { falseF.push_back(e.norm()); continue; }
    const Vec3& t = r.trueForce[k];
    rel.push_back(std::abs(e.norm() - t.norm()) / t.norm());
    ang.push_back(angleDeg(e, t));
    trueF.push_back(t.norm());
    tf.push_back(t);
    ef.push_back(e);
  }
  r.medianRelativeError = median(rel);
  r.medianDirectionErrorDeg = median(ang);
  r.strongChainOverlap = tf.empty() ? 0 : fusion::strongChainOverlap(tf, ef, 0.1);
  r.falseContactForceRatio = falseF.empty() ? 0 : median(falseF) / std::max(median(trueF), 1e-300);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace grainlab::fusion
