#include <grainlab/xrd/simulate.h>

#include <grainlab/core/error.h>
#include <grainlab/xrd/orientation.h>

#include <cmath>
#include <random>

namespace grainlab::xrd {

std::vector<Spot> simulateScan(const std::vector<SimGrain>& grains, const Lattice& lattice, SpaceGroup group,
                               const ScanOptions& o) {
  lattice.validate();
  o.detector.validate();
  requireInRange(o.wavelength, 1e-4, 10, "wavelength");
  if (!(o.omegaMax > o.omegaMin)) throwValue({}, "omega_range", std::to_string(o.omegaMin), "omega_max <= omega_min");
  if (o.sigmaPixel < 0 || o.sigmaOmega < 0) throwValue({}, "noise", "negative", "noise sigma must be >= 0");
  const Mat3 B0 = bMatrix(lattice);
  std::vector<Vec3> hkls;
  for (const auto& f : reflectionFamilies(lattice, group, o.wavelength, o.tthMax * 180 / M_PI))
    for (const auto& m : f.members) hkls.push_back(m);
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> nd(0, 1);
  std::vector<Spot> out;
  for (const auto& gr : grains) {
    if (!gr.U.allFinite() || !gr.position.allFinite() || !gr.strain.allFinite())
      throwValue({}, "grain " + std::to_string(gr.id), "NaN/Inf", "grain has non-finite U, position or strain");
    const Mat3 Finv_T = (Mat3::Identity() + gr.strain).inverse().transpose();
    const Mat3 UBs = Finv_T * gr.U * B0;
    for (const Vec3& h : hkls) {
      const Vec3 g = UBs * h;
      for (const SpotAngles& a : anglesFromG(g, o.wavelength, o.S)) {
        double w = a.omega;
        // bring omega into the scan range if a 2pi shift does
        while (w < o.omegaMin) w += 2 * M_PI;
        while (w > o.omegaMax) w -= 2 * M_PI;
        if (w < o.omegaMin || w > o.omegaMax) continue;
        const Vec3 t = omegaMatrix(w) * o.S * gr.position;
        const auto px = o.detector.pixel(a.tth, a.eta, t);
        if (!px) continue;
        Spot s;
        s.grain = gr.id;
        s.hkl = h;
        s.gTrue = g;
        s.dety = (*px)[0] + o.sigmaPixel * nd(rng);
        s.detz = (*px)[1] + o.sigmaPixel * nd(rng);
        s.omega = w + o.sigmaOmega * nd(rng);
        if (o.requireOnDetector && !o.detector.onDetector(s.dety, s.detz)) continue;
        const auto ang = o.detector.angles(s.dety, s.detz, Vec3::Zero());
        s.tth = ang[0];
        s.eta = ang[1];
        out.push_back(s);
      }
    }
  }
  return out;
}

std::vector<GObservation> spotsToObservations(const std::vector<Spot>& spots, int grain, const Vec3& position,
                                              const ScanOptions& o) {
  std::vector<GObservation> obs;
  for (const Spot& s : spots) {
    if (s.grain != grain) continue;
    const SpotAngles c = correctPositionOffset(SpotAngles{s.tth, s.eta, s.omega}, o.detector, position, o.S);
    GObservation g;
    g.hkl = s.hkl;
    g.g = gSample(c, o.wavelength, o.S);
    obs.push_back(g);
  }
  return obs;
}

}  // namespace grainlab::xrd
