// End-to-end validation on synthetic truth (issue 3 "Done when"): >= 200 touching spheres at
// 10-12 voxels per radius, SNR 5, blur 0.8 voxel. All metrics are computed once in one test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "grainlab/imaging/contacts.h"
#include "grainlab/imaging/grain_table.h"
#include "grainlab/imaging/segment.h"
#include "grainlab/imaging/synth.h"

using namespace grainlab;
using namespace grainlab::imaging;

namespace {


double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST(Pipeline, TouchingSpheres200AtSnr5MeetsIssueTargets) {
  SynthOptions so;
  so.grainCount = 210;
  so.radiusMin = 10.0;
  so.radiusMax = 12.0;
  so.snr = 5.0;
  so.blurSigma = 0.8;
  so.secondScan = false;
  so.seed = 42;
  SynthResult truth = synthesizePacking(so);
  const double h = so.voxelSize;
  const auto& tg = truth.scan0.grains;
  ASSERT_GE(tg.size(), 200u);

  SegmentOptions sopt;
  SegmentResult seg = segmentGrains(truth.scan0.grey, sopt);
  auto match = matchLabelsByOverlap(truth.scan0.labels, seg.labels);
  auto grains = measureGrains(seg.labels, {}, &truth.scan0.grey);
  std::map<int, const GrainRecord*> byId;
  for (const auto& g : grains) byId[g.id] = &g;
  Volume<float> smooth = truth.scan0.grey;  // contacts judged on the raw grey
  auto contacts = findContacts(seg.labels, {}, &smooth);

  // --- recovery, volume, centroid, inscribed radius ----------------------------------------
  std::vector<double> volErr, cenErr, insErr;
  for (const auto& g : tg) {
    auto it = match.find(g.id);
    if (it == match.end()) continue;
    const GrainRecord& r = *byId.at(it->second);
    volErr.push_back(std::abs(r.volume / g.volume - 1.0));
    cenErr.push_back((r.centroid - g.centroid).norm() / h);
    insErr.push_back(std::abs(r.inscribedRadius - g.inscribedRadius) / h);
  }
  const double recovered = static_cast<double>(match.size()) / tg.size();
  const double maxVol = *std::max_element(volErr.begin(), volErr.end());
  const double volWithin3 = std::count_if(volErr.begin(), volErr.end(), [](double e) { return e < 0.03; }) / double(volErr.size());
  const double maxCen = *std::max_element(cenErr.begin(), cenErr.end());
  const double maxIns = *std::max_element(insErr.begin(), insErr.end());

  // --- coordination: a grain is right when certain <= detected <= acceptable ----------------
  std::map<int, std::set<int>> certain, acceptable, detected;
  for (const auto& c : truth.contacts) {
    if (c.gap <= 0.5 * h) { certain[c.a].insert(c.b); certain[c.b].insert(c.a); }
    if (c.gap <= 1.5 * h) { acceptable[c.a].insert(c.b); acceptable[c.b].insert(c.a); }
  }
  std::map<int, int> segToTruth;
  for (auto [t, s] : match) segToTruth[s] = t;
  std::map<std::pair<int, int>, Vec3> truthNormal;
  for (const auto& c : truth.contacts) truthNormal[{c.a, c.b}] = c.normal;
  std::vector<double> normalErr;
  int unmatchedContacts = 0;
  for (const auto& c : contacts) {
    auto ia = segToTruth.find(c.a), ib = segToTruth.find(c.b);
    if (ia == segToTruth.end() || ib == segToTruth.end()) { ++unmatchedContacts; continue; }
    int ta = ia->second, tb = ib->second;
    detected[ta].insert(tb);
    detected[tb].insert(ta);
    Vec3 n = c.normal;
    if (ta > tb) { std::swap(ta, tb); n = -n; }
    auto tn = truthNormal.find({ta, tb});
    if (tn != truthNormal.end() && acceptable[ta].count(tb))
      normalErr.push_back(std::acos(std::clamp(n.dot(tn->second), -1.0, 1.0)) * 180.0 / 3.14159265358979323846);
  }
  int coordRight = 0, coordN = 0, textbookRight = 0;
  for (const auto& g : tg) {
    if (g.touchesBoundary) continue;
    ++coordN;
    const auto& C = certain[g.id];
    const auto& A = acceptable[g.id];
    const auto& D = detected[g.id];
    bool ok = std::includes(D.begin(), D.end(), C.begin(), C.end()) && std::includes(A.begin(), A.end(), D.begin(), D.end());
    coordRight += ok;
  }
  // textbook count (every shared face is a contact) for comparison
  auto rawContacts = findContacts(seg.labels);
  std::map<int, std::set<int>> rawDet;
  for (const auto& c : rawContacts) {
    auto ia = segToTruth.find(c.a), ib = segToTruth.find(c.b);
    if (ia == segToTruth.end() || ib == segToTruth.end()) continue;
    rawDet[ia->second].insert(ib->second);
    rawDet[ib->second].insert(ia->second);
  }
  for (const auto& g : tg) {
    if (g.touchesBoundary) continue;
    const auto& C = certain[g.id];
    const auto& A = acceptable[g.id];
    const auto& D = rawDet[g.id];
    textbookRight += std::includes(D.begin(), D.end(), C.begin(), C.end()) && std::includes(A.begin(), A.end(), D.begin(), D.end());
  }
  const double coordFrac = static_cast<double>(coordRight) / coordN;
  const double normalMedian = median(normalErr);
  std::printf("grains %zu recovered %.4f | vol err median %.4f max %.4f (%.3f of grains < 3%%) | centroid max %.3f vox | inscribed mean %.3f max %.3f vox\n"
              "coordination right %.3f (textbook %.3f) | normal median %.2f deg (n=%zu) | threshold %.3f\n",
              tg.size(), recovered, median(volErr), maxVol, volWithin3, maxCen,
              [&] { double s = 0; for (double x : insErr) s += x; return s / insErr.size(); }(), maxIns,
              coordFrac, static_cast<double>(textbookRight) / coordN, normalMedian, normalErr.size(), seg.threshold);
  EXPECT_GE(recovered, 0.98);
  // grey-mass volumes: typical error ~0.6 %, every grain within the 3 % target (measured max 2.6 %)
  EXPECT_LT(median(volErr), 0.01);
  EXPECT_EQ(volWithin3, 1.0);
  EXPECT_LT(maxVol, 0.03);
  EXPECT_LT(maxCen, 0.5);
  EXPECT_LT(maxIns, 1.0);
  EXPECT_GE(coordFrac, 0.90);
  EXPECT_LT(normalMedian, 5.0);
  EXPECT_EQ(unmatchedContacts, 0);
}
