/// @file segment.cpp
/// @brief Connected components, exact EDT, h-maxima watershed by union-find flooding (see segment.h).
#include "grainlab/imaging/segment.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <unordered_map>

#include "grainlab/core/error.h"
#include "grainlab/imaging/filters.h"

namespace grainlab::imaging {

namespace {

struct Offsets {
  std::vector<std::array<int, 3>> d;
  std::vector<std::ptrdiff_t> lin;
};

Offsets neighbourOffsets(int connectivity, int nx, int ny, bool backwardOnly) {
  Offsets o;
  for (int c = -1; c <= 1; ++c)
    for (int b = -1; b <= 1; ++b)
      for (int a = -1; a <= 1; ++a) {
        int l1 = std::abs(a) + std::abs(b) + std::abs(c);
        if (l1 == 0) continue;
        if (connectivity == 6 && l1 > 1) continue;
        if (connectivity == 18 && l1 > 2) continue;
        bool backward = c < 0 || (c == 0 && b < 0) || (c == 0 && b == 0 && a < 0);
        if (backwardOnly && !backward) continue;
        o.d.push_back({a, b, c});
        o.lin.push_back(a + static_cast<std::ptrdiff_t>(nx) * (b + static_cast<std::ptrdiff_t>(ny) * c));
      }
  return o;
}

inline std::int32_t findRoot(std::vector<std::int32_t>& p, std::int32_t x) {
  std::int32_t r = x;
  while (p[r] != r) r = p[r];
  while (p[x] != r) { std::int32_t n = p[x]; p[x] = r; x = n; }
  return r;
}

/// 1-D squared distance transform (Felzenszwalb & Huttenlocher) of f with spacing weight w2.
void edt1d(const float* f, float* d, int n, double w2, std::vector<int>& v, std::vector<double>& z) {
  int k = 0;
  v[0] = 0;
  z[0] = -1e300;
  z[1] = 1e300;
  for (int q = 1; q < n; ++q) {
    if (f[q] >= 1e19f) continue;
    if (f[v[k]] >= 1e19f) {  // only "infinite" so far: replace
      v[k] = q;
      continue;
    }
    double s;
    while (true) {
      int p = v[k];
      s = ((f[q] + w2 * q * q) - (f[p] + w2 * static_cast<double>(p) * p)) / (2.0 * w2 * (q - p));
      if (s <= z[k] && k > 0) --k;
      else break;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = 1e300;
  }
  if (f[v[0]] >= 1e19f && k == 0) {  // no finite sample on the line
    for (int q = 0; q < n; ++q) d[q] = 1e20f;
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    double dq = q - v[k];
    d[q] = static_cast<float>(w2 * dq * dq + f[v[k]]);
  }
}

}  // namespace

int labelComponents(const Mask& m, int connectivity, LabelVolume& labels, std::vector<std::int64_t>* sizes) {
  if (connectivity != 6 && connectivity != 18 && connectivity != 26)
    throwValue({}, "connectivity", std::to_string(connectivity), "unsupported connectivity", "6, 18 or 26");
  const int nx = m.nx(), ny = m.ny(), nz = m.nz();
  labels = m.like<std::int32_t>(0);
  Offsets off = neighbourOffsets(connectivity, nx, ny, true);
  std::vector<std::int32_t> parent{0};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        std::size_t n = m.index(i, j, k);
        if (!m[n]) continue;
        std::int32_t lab = 0;
        for (std::size_t t = 0; t < off.d.size(); ++t) {
          int a = i + off.d[t][0], b = j + off.d[t][1], c = k + off.d[t][2];
          if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny) continue;
          std::int32_t l = labels[n + off.lin[t]];
          if (!l) continue;
          if (!lab) lab = findRoot(parent, l);
          else {
            std::int32_t r1 = findRoot(parent, l);
            if (r1 != lab) { if (r1 < lab) std::swap(r1, lab); parent[r1] = lab; }
          }
        }
        if (!lab) {
          lab = static_cast<std::int32_t>(parent.size());
          parent.push_back(lab);
        }
        labels[n] = lab;
      }
  std::vector<std::int32_t> finalId(parent.size(), 0);
  int count = 0;
  for (std::size_t l = 1; l < parent.size(); ++l) {
    std::int32_t r = findRoot(parent, static_cast<std::int32_t>(l));
    if (r == static_cast<std::int32_t>(l)) finalId[l] = ++count;
  }
  for (std::size_t l = 1; l < parent.size(); ++l) finalId[l] = finalId[findRoot(parent, static_cast<std::int32_t>(l))];
  if (sizes) sizes->assign(count + 1, 0);
  for (std::size_t n = 0; n < labels.size(); ++n) {
    labels[n] = finalId[labels[n]];
    if (sizes) (*sizes)[labels[n]]++;
  }
  return count;
}

Volume<float> squaredDistanceTransform(const Mask& m, bool borderIsBackground) {
  Volume<float> d = m.like<float>(0.f);
  if (m.empty()) return d;
  const int n[3] = {m.nx(), m.ny(), m.nz()};
  const std::size_t stride[3] = {1, static_cast<std::size_t>(n[0]), static_cast<std::size_t>(n[0]) * n[1]};
  const Vec3 hs = m.voxelSize3() / m.voxelSize3().x();
  for (std::size_t i = 0; i < m.size(); ++i) d[i] = m[i] ? 1e20f : 0.f;
  for (int ax = 0; ax < 3; ++ax) {
    const int len = n[ax];
    const int o1 = (ax + 1) % 3, o2 = (ax + 2) % 3;
    const long lines = static_cast<long>(n[o1]) * n[o2];
    const double w2 = hs[ax] * hs[ax];
#pragma omp parallel
    {
      std::vector<float> f(len), out(len);
      std::vector<int> v(len + 1);
      std::vector<double> z(len + 2);
#pragma omp for schedule(static)
      for (long L = 0; L < lines; ++L) {
        int p = static_cast<int>(L % n[o1]), q = static_cast<int>(L / n[o1]);
        std::size_t base = p * stride[o1] + q * stride[o2];
        bool any = false;
        for (int t = 0; t < len; ++t) { f[t] = d[base + t * stride[ax]]; any |= f[t] > 0; }
        if (!any) continue;
        edt1d(f.data(), out.data(), len, w2, v, z);
        if (borderIsBackground)
          for (int t = 0; t < len; ++t) {
            double e = std::min(t + 1, len - t);
            out[t] = std::min<float>(out[t], static_cast<float>(w2 * e * e));
          }
        for (int t = 0; t < len; ++t) d[base + t * stride[ax]] = out[t];
      }
    }
  }
  return d;
}

Volume<float> distanceTransform(const Mask& m, bool borderIsBackground) {
  Volume<float> d = squaredDistanceTransform(m, borderIsBackground);
  for (auto& x : d.values()) x = x >= 1e19f ? std::numeric_limits<float>::infinity() : std::sqrt(x);
  return d;
}

LabelVolume watershedSeparate(const Mask& mask, const WatershedOptions& o, WatershedReport* report) {
  if (!(o.h > 0)) throwValue({}, "h", std::to_string(o.h), "h-maxima height must be positive", "> 0 voxels");
  if (o.connectivity != 6 && o.connectivity != 26)
    throwValue({}, "connectivity", std::to_string(o.connectivity), "unsupported watershed connectivity", "6 or 26");
  if (mask.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw Error({ErrorKind::Resource, {}, "voxels", std::to_string(mask.size()), "volume too large for the watershed",
                 "< 2^31 voxels (crop or split the volume)"});
  WatershedReport rep;
  const int nx = mask.nx(), ny = mask.ny(), nz = mask.nz();
  LabelVolume labels = mask.like<std::int32_t>(0);
  if (mask.empty()) { if (report) *report = rep; return labels; }
  Volume<float> dist = distanceTransform(mask, o.borderIsBackground);
  for (auto& x : dist.values()) if (!std::isfinite(x)) x = 1e6f;  // mask with no background at all
  // bucket sort of foreground voxels by distance (1/64 voxel bins), descending
  const double q = 64.0;
  float dmax = 0.f;
  std::int64_t fg = 0;
  for (std::size_t n = 0; n < mask.size(); ++n)
    if (mask[n]) { dmax = std::max(dmax, dist[n]); ++fg; }
  const std::size_t nb = static_cast<std::size_t>(dmax * q) + 2;
  std::vector<std::uint32_t> start(nb + 1, 0);
  for (std::size_t n = 0; n < mask.size(); ++n)
    if (mask[n]) start[nb - 1 - static_cast<std::size_t>(dist[n] * q)]++;
  std::uint32_t acc = 0;
  for (std::size_t b = 0; b <= nb; ++b) { std::uint32_t c = start[b]; start[b] = acc; acc += c; }
  std::vector<std::int32_t> order(fg);
  for (std::size_t n = 0; n < mask.size(); ++n)
    if (mask[n]) order[start[nb - 1 - static_cast<std::size_t>(dist[n] * q)]++] = static_cast<std::int32_t>(n);
  // flooding with union-find; root of a basin = its highest voxel
  std::vector<std::int32_t> parent(mask.size(), -1);
  Offsets off = neighbourOffsets(o.connectivity, nx, ny, false);
  const float h = static_cast<float>(o.h);
  std::int32_t roots[32];
  for (std::int32_t p : order) {
    const int i = p % nx, j = (p / nx) % ny, k = p / (nx * ny);
    const float d = dist[p];
    int nr = 0;
    std::int32_t bestNb = -1;
    float bestVal = -1.f;
    for (std::size_t t = 0; t < off.d.size(); ++t) {
      int a = i + off.d[t][0], b = j + off.d[t][1], c = k + off.d[t][2];
      if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
      std::int32_t qn = static_cast<std::int32_t>(p + off.lin[t]);
      if (parent[qn] < 0) continue;
      std::int32_t r = findRoot(parent, qn);
      bool seen = false;
      for (int s = 0; s < nr; ++s) seen |= roots[s] == r;
      if (!seen) roots[nr++] = r;
      if (dist[qn] > bestVal) { bestVal = dist[qn]; bestNb = qn; }
    }
    if (nr == 0) { parent[p] = p; ++rep.markers; continue; }
    std::int32_t top = roots[0];
    for (int s = 1; s < nr; ++s)
      if (dist[roots[s]] > dist[top]) top = roots[s];
    for (int s = 0; s < nr; ++s)
      if (roots[s] != top && dist[roots[s]] - d < h) parent[roots[s]] = top;  // weak basin absorbed
    parent[p] = findRoot(parent, bestNb);
  }
  // provisional ids in raster order
  std::vector<std::int32_t> rid;
  std::unordered_map<std::int32_t, std::int32_t> rootId;
  std::vector<std::int64_t> vol{0};
  for (std::size_t n = 0; n < mask.size(); ++n) {
    if (parent[n] < 0) continue;
    std::int32_t r = findRoot(parent, static_cast<std::int32_t>(n));
    auto it = rootId.find(r);
    std::int32_t id;
    if (it == rootId.end()) { id = static_cast<std::int32_t>(vol.size()); rootId.emplace(r, id); vol.push_back(0); }
    else id = it->second;
    labels[n] = id;
    vol[id]++;
  }
  parent.clear();
  parent.shrink_to_fit();
  const int R0 = static_cast<int>(vol.size()) - 1;
  // adjacency: shared face counts
  std::vector<std::map<int, std::int64_t>> adj(R0 + 1);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        std::int32_t a = labels(i, j, k);
        if (!a) continue;
        const std::int32_t nbv[3] = {i + 1 < nx ? labels(i + 1, j, k) : 0, j + 1 < ny ? labels(i, j + 1, k) : 0,
                                     k + 1 < nz ? labels(i, j, k + 1) : 0};
        for (std::int32_t b : nbv)
          if (b && b != a) { adj[a][b]++; adj[b][a]++; }
      }
  std::vector<int> into(R0 + 1);
  std::iota(into.begin(), into.end(), 0);
  auto mergeInto = [&](int A, int B) {  // B absorbed by A
    for (auto [C, w] : adj[B]) {
      if (C == A) continue;
      adj[A][C] += w;
      adj[C][A] += w;
      adj[C].erase(B);
    }
    adj[A].erase(B);
    adj[B].clear();
    vol[A] += vol[B];
    vol[B] = 0;
    into[B] = A;
  };
  // 1) small regions
  std::vector<int> byVol(R0);
  std::iota(byVol.begin(), byVol.end(), 1);
  std::sort(byVol.begin(), byVol.end(), [&](int a, int b) { return vol[a] < vol[b]; });
  for (int r : byVol) {
    if (vol[r] == 0 || vol[r] >= o.minVolume) continue;
    int best = 0;
    std::int64_t bw = 0;
    for (auto [C, w] : adj[r])
      if (w > bw) { bw = w; best = C; }
    if (best) { mergeInto(best, r); ++rep.mergedSmall; }
  }
  // 2) interface merges (largest ratio first)
  auto ratio = [&](int a, int b, std::int64_t w) {
    return static_cast<double>(w) / std::pow(static_cast<double>(std::min(vol[a], vol[b])), 2.0 / 3.0);
  };
  if (o.mergeRatio > 0) {
    while (true) {
      double bestR = o.mergeRatio;
      int ba = 0, bb = 0;
      for (int a = 1; a <= R0; ++a)
        for (auto [b, w] : adj[a])
          if (b > a && vol[a] > 0 && vol[b] > 0) {
            double r = ratio(a, b, w);
            if (r > bestR) { bestR = r; ba = a; bb = b; }
          }
      if (!ba) break;
      if (vol[ba] < vol[bb]) std::swap(ba, bb);
      rep.merged.emplace_back(ba, bb);
      mergeInto(ba, bb);
    }
  }
  // final compact ids in raster order of first voxel
  auto resolve = [&](int r) { while (into[r] != r) r = into[r]; return r; };
  std::vector<std::int32_t> fin(R0 + 1, 0);
  std::int32_t next = 0;
  for (std::size_t n = 0; n < labels.size(); ++n) {
    std::int32_t l = labels[n];
    if (!l) continue;
    int r = resolve(l);
    if (!fin[r]) fin[r] = ++next;
    labels[n] = fin[r];
  }
  for (auto& [a, b] : rep.merged) { a = fin[resolve(a)]; }
  rep.regions = next;
  // candidates
  std::vector<std::int64_t> vols;
  for (int r = 1; r <= R0; ++r)
    if (vol[r] > 0) vols.push_back(vol[r]);
  if (!vols.empty()) {
    std::nth_element(vols.begin(), vols.begin() + vols.size() / 2, vols.end());
    double med = static_cast<double>(vols[vols.size() / 2]);
    for (int r = 1; r <= R0; ++r)
      if (vol[r] > 0 && vol[r] > o.splitFactor * med) rep.splitCandidates.push_back(fin[r]);
    for (int a = 1; a <= R0; ++a)
      for (auto [b, w] : adj[a])
        if (b > a && vol[a] > 0 && vol[b] > 0 && o.reportRatio > 0 && ratio(a, b, w) >= o.reportRatio)
          rep.mergeCandidates.emplace_back(fin[a], fin[b]);
  }
  std::sort(rep.splitCandidates.begin(), rep.splitCandidates.end());
  if (report) *report = rep;
  return labels;
}

SegmentOptions::Filter parseFilter(const std::string& s) {
  if (s == "none") return SegmentOptions::Filter::None;
  if (s == "gaussian") return SegmentOptions::Filter::Gaussian;
  if (s == "median") return SegmentOptions::Filter::Median;
  if (s == "bilateral") return SegmentOptions::Filter::Bilateral;
  throwValue({}, "filter", s, "unknown filter", "none, gaussian, median or bilateral");
}

SegmentResult segmentGrains(const Volume<float>& grey, const SegmentOptions& o) {
  requireFiniteVolume(grey, "grey volume");
  SegmentResult res;
  Volume<float> f;
  switch (o.filter) {
    case SegmentOptions::Filter::None: f = grey; break;
    case SegmentOptions::Filter::Gaussian: f = gaussianFilter(grey, o.sigma); break;
    case SegmentOptions::Filter::Median: f = medianFilter(grey, o.medianRadius); break;
    case SegmentOptions::Filter::Bilateral: {
      double rs = o.rangeSigma;
      if (!(rs > 0)) {
        Histogram h = histogram(grey, 1024);
        std::uint64_t tot = 0, c = 0;
        for (auto x : h.counts) tot += x;
        double p1 = h.lo, p99 = h.hi;
        bool got1 = false;
        for (std::size_t b = 0; b < h.counts.size(); ++b) {
          c += h.counts[b];
          if (!got1 && c >= 0.01 * tot) { p1 = h.binCentre(b); got1 = true; }
          if (c >= 0.99 * tot) { p99 = h.binCentre(b); break; }
        }
        rs = std::max(1e-12, 0.25 * (p99 - p1));
      }
      f = bilateralFilter(grey, o.sigma, rs);
      break;
    }
  }
  if (std::isnan(o.thresholdValue)) {
    Histogram hist = histogram(f, 1024);
    res.threshold = otsuThreshold(hist);
    if (o.thresholdMethod == SegmentOptions::Threshold::Intermeans) res.threshold = intermeansThreshold(hist, res.threshold);
  } else {
    res.threshold = o.thresholdValue;
  }
  Mask m = threshold(f, res.threshold, o.grainsBright);
  f = Volume<float>();
  if (o.fillHoles) m = fillHoles(m);
  if (o.minSpeckVoxels > 1) m = removeSmallComponents(m, o.minSpeckVoxels);
  for (auto x : m.values()) res.foregroundVoxels += x;
  if (res.foregroundVoxels == 0) {
    res.labels = grey.like<std::int32_t>(0);
    return res;
  }
  res.labels = watershedSeparate(m, o.watershed, &res.report);
  return res;
}

}  // namespace grainlab::imaging
