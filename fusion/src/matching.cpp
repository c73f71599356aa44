#include "grainlab/fusion/matching.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>

#include "grainlab/core/error.h"
#include "grainlab/fusion/assignment.h"
#include "grainlab/xrd/orientation.h"

namespace grainlab::fusion {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  double m = v[h];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + h));
  return m;
}

double mad(const std::vector<double>& v, double med) {
  std::vector<double> d(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) d[i] = std::abs(v[i] - med);
  return 1.4826 * median(d);
}

double equivalentRadius(double volume) { return std::cbrt(3.0 * volume / (4.0 * std::numbers::pi)); }

void checkCt(const std::vector<CtGrain>& ct, const char* what) {
  for (const CtGrain& g : ct) {
    if (!g.centroid.allFinite())
      throwValue(what, "centroid", "grain " + std::to_string(g.id), "non-finite centroid", "finite coordinates");
    if (!(g.volume > 0) || !std::isfinite(g.volume))
      throwValue(what, "volume", std::to_string(g.volume), "grain " + std::to_string(g.id) + " has a non-positive volume",
                 "> 0");
  }
}

/// Second-best-based margins for each assigned pair.
void computeMargins(const std::vector<double>& cost, int n, int m, double unassigned, MatchResult& r) {
  for (MatchPair& p : r.pairs) {
    double bestRow = 2 * unassigned;  // staying unmatched costs the pair's two unassigned penalties
    for (int j = 0; j < m; ++j)
      if (j != p.xrd) bestRow = std::min(bestRow, cost[static_cast<std::size_t>(p.ct) * m + j]);
    double bestCol = 2 * unassigned;
    for (int i = 0; i < n; ++i)
      if (i != p.ct) bestCol = std::min(bestCol, cost[static_cast<std::size_t>(i) * m + p.xrd]);
    p.margin = std::min(bestRow, bestCol) - p.cost;
    p.confidence = 1.0 / (1.0 + std::exp(-p.margin / 2.0));
  }
}

}  // namespace

double XrdGrain::totalIntensity() const {
  if (intensity > 0) return intensity;
  return std::accumulate(ringIntensity.begin(), ringIntensity.end(), 0.0);
}

MatchResult matchGrains(const std::vector<CtGrain>& ct, const std::vector<XrdGrain>& xrd, const MatchOptions& o) {
  checkCt(ct, "CT grain table");
  requireInRange(o.gateChi2, 1e-6, 1e9, "gateChi2");
  const int n = static_cast<int>(ct.size()), m = static_cast<int>(xrd.size());
  std::vector<double> logI(m), logV(n);
  std::vector<char> usable(m, 1);
  for (int j = 0; j < m; ++j) {
    const double I = xrd[j].totalIntensity();
    if (!xrd[j].centroid.allFinite())
      throwValue("diffraction grain list", "centroid", "grain " + std::to_string(xrd[j].id), "non-finite centroid",
                 "finite coordinates");
    if (!(I > 0) || !std::isfinite(I))
      throwValue("diffraction grain list", "intensity", std::to_string(I),
                 "grain " + std::to_string(xrd[j].id) + " has no positive intensity", "> 0");
    logI[j] = std::log(I);
    if (xrd[j].completeness < o.minCompleteness) usable[j] = 0;
  }
  for (int i = 0; i < n; ++i) logV[i] = std::log(ct[i].volume);

  MatchResult r;
  r.ctToXrd.assign(n, -1);
  r.xrdToCt.assign(m, -1);
  if (n == 0 || m == 0) {
    for (int i = 0; i < n; ++i) r.unmatchedCt.push_back(i);
    for (int j = 0; j < m; ++j) r.unmatchedXrd.push_back(j);
    return r;
  }
  double logk = median(logI) - median(logV);
  double sx = o.positionSigma;
  if (!(sx > 0)) {
    std::vector<double> rad(n);
    for (int i = 0; i < n; ++i) rad[i] = equivalentRadius(ct[i].volume);
    sx = 0.25 * median(rad);
  }
  double sI = o.logIntensitySigma > 0 ? o.logIntensitySigma : 0.2;
  Vec3 t = Vec3::Zero();
  const double unassigned = o.gateChi2 / 2.0;
  std::vector<double> cost(static_cast<std::size_t>(n) * m);
  AssignmentResult a;
  const int iters = std::max(1, o.iterations);
  for (int it = 0; it < iters; ++it) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) {
        if (!usable[j]) { cost[static_cast<std::size_t>(i) * m + j] = kForbidden; continue; }
        const double d2 = (xrd[j].centroid - ct[i].centroid - t).squaredNorm();
        const double li = logI[j] - logV[i] - logk;
        cost[static_cast<std::size_t>(i) * m + j] = d2 / (sx * sx) + li * li / (sI * sI);
      }
    a = solveGatedAssignment(cost, n, m, unassigned);
    r.iterations = it + 1;
    if (it + 1 == iters) break;
    // Refit from the current pairs.
    std::vector<double> dx, dy, dz, lr;
    for (int i = 0; i < n; ++i) {
      const int j = a.rowToCol[i];
      if (j < 0) continue;
      const Vec3 d = xrd[j].centroid - ct[i].centroid;
      dx.push_back(d.x()); dy.push_back(d.y()); dz.push_back(d.z());
      lr.push_back(logI[j] - logV[i]);
    }
    if (lr.size() < 3) break;
    if (o.fitTranslation) t = Vec3(median(dx), median(dy), median(dz));
    logk = median(lr);
    std::vector<double> d2;
    for (int i = 0; i < n; ++i) {
      const int j = a.rowToCol[i];
      if (j >= 0) d2.push_back((xrd[j].centroid - ct[i].centroid - t).squaredNorm());
    }
    // median of chi^2_3 = 2.366; floor against degenerate zero-noise data.
    const double sxNew = std::sqrt(median(d2) / 2.366);
    const double sINew = mad(lr, logk);
    const double rad0 = equivalentRadius(std::exp(median(logV)));
    sx = std::max(sxNew, 1e-6 * rad0);
    sI = std::max(sINew, 1e-4);
  }
  r.translation = t;
  r.intensityPerVolume = std::exp(logk);
  r.positionSigma = sx;
  r.logIntensitySigma = sI;
  for (int i = 0; i < n; ++i) {
    const int j = a.rowToCol[i];
    if (j < 0) { r.unmatchedCt.push_back(i); continue; }
    MatchPair p;
    p.ct = i;
    p.xrd = j;
    p.cost = cost[static_cast<std::size_t>(i) * m + j];
    p.distance = (xrd[j].centroid - ct[i].centroid - t).norm();
    p.logRatio = logI[j] - logV[i] - logk;
    r.pairs.push_back(p);
    r.ctToXrd[i] = j;
    r.xrdToCt[j] = i;
  }
  for (int j = 0; j < m; ++j)
    if (r.xrdToCt[j] < 0) r.unmatchedXrd.push_back(j);
  computeMargins(cost, n, m, unassigned, r);
  return r;
}

std::vector<XrdGrain> mergeLayers(const std::vector<XrdGrain>& grains, const std::vector<Mat3>& sym,
                                  const LayerMergeOptions& o, std::vector<std::vector<int>>* mergedFrom) {
  if (!(o.distanceTolerance > 0))
    throwValue("layer merge", "distanceTolerance", std::to_string(o.distanceTolerance), "must be positive", "> 0 (length)");
  const std::vector<Mat3> ops = sym.empty() ? std::vector<Mat3>{Mat3::Identity()} : sym;
  // Groups of merged grains, built layer by layer: a group's "front" is its part in the last layer.
  std::vector<int> layers;
  for (const XrdGrain& g : grains) layers.push_back(g.layer);
  std::sort(layers.begin(), layers.end());
  layers.erase(std::unique(layers.begin(), layers.end()), layers.end());
  std::vector<std::vector<int>> groups;
  std::vector<int> front;  // index of the group's grain in the previous layer (or -1)
  int prevLayer = 0;
  for (std::size_t li = 0; li < layers.size(); ++li) {
    const int L = layers[li];
    std::vector<int> cur;
    for (int k = 0; k < static_cast<int>(grains.size()); ++k)
      if (grains[k].layer == L) cur.push_back(k);
    std::vector<int> open;  // groups whose front is in the adjacent previous layer
    if (li > 0 && L == prevLayer + 1)
      for (int gI = 0; gI < static_cast<int>(groups.size()); ++gI)
        if (front[gI] >= 0 && grains[front[gI]].layer == prevLayer) open.push_back(gI);
    const int n = static_cast<int>(open.size()), m = static_cast<int>(cur.size());
    std::vector<double> cost(static_cast<std::size_t>(n) * m, kForbidden);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < m; ++b) {
        const XrdGrain& ga = grains[front[open[a]]];
        const XrdGrain& gb = grains[cur[b]];
        const double d = (ga.centroid - gb.centroid).norm();
        if (d >= o.distanceTolerance) continue;
        const double mis = xrd::misorientation(ga.U, gb.U, ops);
        if (mis >= o.misorientationTolerance) continue;
        const double u = d / o.distanceTolerance, w = mis / o.misorientationTolerance;
        cost[static_cast<std::size_t>(a) * m + b] = u * u + w * w;  // < 2 when both within tolerance
      }
    const AssignmentResult as = solveGatedAssignment(cost, n, m, 1.0);
    for (int b = 0; b < m; ++b) {
      const int a = as.colToRow[b];
      if (a >= 0) {
        groups[open[a]].push_back(cur[b]);
        front[open[a]] = cur[b];
      } else {
        groups.push_back({cur[b]});
        front.push_back(cur[b]);
      }
    }
    prevLayer = L;
  }
  std::vector<XrdGrain> out;
  if (mergedFrom) mergedFrom->clear();
  for (const std::vector<int>& g : groups) {
    XrdGrain merged = grains[g.front()];
    double Isum = 0, Imax = -1, compW = 0;
    Vec3 c = Vec3::Zero();
    std::vector<double> rings;
    for (int k : g) {
      const XrdGrain& x = grains[k];
      const double I = x.totalIntensity();
      Isum += I;
      c += I * x.centroid;
      compW += I * x.completeness;
      if (rings.size() < x.ringIntensity.size()) rings.resize(x.ringIntensity.size(), 0.0);
      for (std::size_t q = 0; q < x.ringIntensity.size(); ++q) rings[q] += x.ringIntensity[q];
      if (I > Imax) { Imax = I; merged.U = x.U; merged.layer = x.layer; merged.id = x.id; }
    }
    if (Isum > 0) {
      merged.centroid = c / Isum;
      merged.completeness = compW / Isum;
    }
    merged.ringIntensity = rings;
    merged.intensity = Isum;
    out.push_back(merged);
    if (mergedFrom) mergedFrom->push_back(g);
  }
  return out;
}

TrackResult trackGrains(const std::vector<CtGrain>& prev, const std::vector<CtGrain>& next, const TrackOptions& o) {
  checkCt(prev, "previous grain table");
  checkCt(next, "next grain table");
  const int n = static_cast<int>(prev.size()), m = static_cast<int>(next.size());
  TrackResult r;
  r.identity.assign(m, -1);
  r.parent.assign(m, -1);
  r.fragment.assign(m, 0);
  std::vector<double> rad(n);
  for (int i = 0; i < n; ++i) rad[i] = equivalentRadius(prev[i].volume);
  double sx = o.positionSigma > 0 ? o.positionSigma : 0.25 * median(rad);
  const double sV = o.logVolumeSigma > 0 ? o.logVolumeSigma : 0.1;
  std::vector<double> cost(static_cast<std::size_t>(n) * m);
  Vec3 shift = Vec3::Zero();
  AssignmentResult a;
  for (int it = 0; it < 3; ++it) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) {
        const double d2 = (next[j].centroid - prev[i].centroid - shift).squaredNorm();
        const double lv = std::log(next[j].volume / prev[i].volume);
        cost[static_cast<std::size_t>(i) * m + j] = d2 / (sx * sx) + lv * lv / (sV * sV);
      }
    a = solveGatedAssignment(cost, n, m, o.gateChi2 / 2.0);
    std::vector<double> dx, dy, dz;
    for (int i = 0; i < n; ++i)
      if (a.rowToCol[i] >= 0) {
        const Vec3 d = next[a.rowToCol[i]].centroid - prev[i].centroid;
        dx.push_back(d.x()); dy.push_back(d.y()); dz.push_back(d.z());
      }
    if (dx.empty()) break;
    shift = Vec3(median(dx), median(dy), median(dz));
  }
  r.shift = shift;
  for (int j = 0; j < m; ++j) r.parent[j] = a.colToRow[j];
  // Fragments: unmatched next grains close to a previous grain.
  for (int j = 0; j < m; ++j) {
    if (r.parent[j] >= 0) continue;
    int best = -1;
    double bestD = 1e300;
    for (int i = 0; i < n; ++i) {
      const double d = (next[j].centroid - prev[i].centroid - shift).norm();
      if (d < o.fragmentRadiusFactor * rad[i] && d / rad[i] < bestD) { bestD = d / rad[i]; best = i; }
    }
    if (best >= 0) { r.parent[j] = best; r.fragment[j] = 1; }
  }
  std::int64_t nextId = 0;
  for (const CtGrain& g : prev) nextId = std::max(nextId, g.id + 1);
  for (const CtGrain& g : next) nextId = std::max(nextId, g.id + 1);
  std::vector<std::vector<int>> children(n);
  for (int j = 0; j < m; ++j)
    if (r.parent[j] >= 0) children[r.parent[j]].push_back(j);
  for (int i = 0; i < n; ++i) {
    if (children[i].empty()) { r.lost.push_back(i); continue; }
    int largest = children[i].front();
    for (int j : children[i])
      if (next[j].volume > next[largest].volume) largest = j;
    const bool split = children[i].size() > 1;
    for (int j : children[i]) {
      r.fragment[j] = split ? 1 : r.fragment[j];
      r.identity[j] = (j == largest) ? prev[i].id : nextId++;
    }
  }
  for (int j = 0; j < m; ++j)
    if (r.identity[j] < 0) r.identity[j] = nextId++;
  return r;
}

}  // namespace grainlab::fusion
