#include <grainlab/xrd/dem_bridge.h>

#include <grainlab/core/error.h>

#include <map>
#include <random>

namespace grainlab::xrd {

Mat3 currentOrientation(const Mat3& U0, const Quat& q) {
  if (!q.coeffs().allFinite() || q.norm() < 1e-12) throwValue({}, "rotation", "invalid", "DEM rotation is not a unit quaternion");
  return q.normalized().toRotationMatrix() * U0;
}

std::vector<Mat3> randomOrientations(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0, 1);
  std::vector<Mat3> out;
  out.reserve(n);
  while (out.size() < n) {
    Quat q(nd(rng), nd(rng), nd(rng), nd(rng));
    if (q.norm() < 1e-9) continue;
    q.normalize();
    out.push_back(q.toRotationMatrix());
  }
  return out;
}

Mat3 predictLatticeStrain(const DemGrainStress& g, const Stiffness& s, const Mat3& R, SignConvention sign) {
  if (!g.stress.allFinite()) throwValue({}, "grain " + std::to_string(g.id) + " stress", "NaN/Inf", "non-finite stress");
  if ((g.stress - g.stress.transpose()).cwiseAbs().maxCoeff() > 1e-6 * std::max(1.0, g.stress.cwiseAbs().maxCoeff()))
    throwValue({}, "grain " + std::to_string(g.id) + " stress", "asymmetric", "Love-Weber stress must be symmetrised");
  const Mat3 sym = 0.5 * (g.stress + g.stress.transpose());
  // eps = S sigma holds in either convention as long as both carry the same sign
  Vector6 e = strainFromStress(toVoigt(sym), s, g.U, R);
  const bool inComp = g.compressionPositive;
  const bool outComp = sign == SignConvention::CompressionPositive;
  if (inComp != outComp) e = -e;
  return fromVoigt(e);
}

std::vector<SimGrain> demToSimGrains(const std::vector<DemGrainStress>& grains, const Stiffness& s, const Mat3& R) {
  std::vector<SimGrain> out;
  for (const auto& g : grains) {
    SimGrain sg;
    sg.id = g.id;
    sg.U = g.U;
    sg.position = g.position;
    sg.volume = g.volume;
    sg.strain = predictLatticeStrain(g, s, R, SignConvention::TensionPositive);
    out.push_back(sg);
  }
  return out;
}

ComparisonSummary compareStrains(const std::vector<DemGrainStress>& dem, const std::vector<MeasuredStrain>& measured,
                                 const Stiffness& s, const Mat3& R, SignConvention sign) {
  std::map<int, const MeasuredStrain*> byId;
  for (const auto& m : measured) byId[m.id] = &m;
  std::map<int, bool> seen;
  ComparisonSummary out;
  double z2 = 0;
  int nz = 0;
  for (const auto& g : dem) {
    auto it = byId.find(g.id);
    if (it == byId.end()) {
      out.missingMeasured.push_back(g.id);
      continue;
    }
    seen[g.id] = true;
    StrainComparison c;
    c.id = g.id;
    c.predicted = toVoigt(predictLatticeStrain(g, s, R, sign));
    c.measured = it->second->sign == sign ? it->second->strain : Vector6(-it->second->strain);
    c.difference = c.predicted - c.measured;
    for (int k = 0; k < 6; ++k) {
      const double sd = std::sqrt(std::max(0.0, it->second->covariance(k, k)));
      c.z[k] = sd > 0 ? c.difference[k] / sd : 0;
      if (sd > 0) {
        z2 += c.z[k] * c.z[k];
        ++nz;
      }
    }
    out.rmsDifference += c.difference.cwiseAbs2();
    out.grains.push_back(c);
  }
  for (const auto& m : measured)
    if (!seen.count(m.id)) out.missingPredicted.push_back(m.id);
  if (!out.grains.empty()) out.rmsDifference = (out.rmsDifference / static_cast<double>(out.grains.size())).cwiseSqrt();
  out.rmsZ = nz ? std::sqrt(z2 / nz) : 0;
  return out;
}

}  // namespace grainlab::xrd
