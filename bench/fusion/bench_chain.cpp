// The whole fusion chain on one synthetic DEM specimen (fusion::runSyntheticChain) + HTML report.
// usage: bench_chain [grains=250] [axial strain=2e-2] [out dir=fusion_chain_report] [sigmaPixel=0.7]
#include <cstdio>
#include <cstdlib>
#include <string>

#include "grainlab/fusion/synthetic_chain.h"

using namespace grainlab;
using namespace grainlab::fusion;

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  OedometerCaseOptions oo;
  if (argc > 1) oo.grains = std::atoi(argv[1]);
  oo.axialStrains = {argc > 2 ? std::atof(argv[2]) : 2e-2};
  const std::string out = argc > 3 ? argv[3] : "fusion_chain_report";
  ChainOptions co;
  if (argc > 4) co.sigmaPixel = std::atof(argv[4]);  // default 0.7 px (~1e-4 strain)
  const OedometerCase oc = makeOedometerCase(oo);
  const OedometerState& st = oc.states.back();
  std::printf("DEM: %zu grains, %zu contacts, axial strain %.3g, axial stress %.2f MPa, %d rattlers\n",
              st.truth.grains.size(), st.truth.contacts.size(), st.axialStrain, st.axialStress / 1e6, oc.rattlers);
  const ChainResult r = runSyntheticChain(st, oc.boxMin, oc.boxMax, co);
  int ident = 0;
  for (auto v : r.solution.identifiable) ident += v;
  std::printf("CT: %d labels (%d mapped to DEM grains), threshold %.3f; contacts: %d DEM, %d found, %d false; median normal err %.2f deg\n",
              r.ctGrains, r.ctGrainsMapped, r.threshold, r.contactsTrue, r.contactsFound, r.contactsFalse, r.normalAngleMedianDeg);
  std::printf("XRD: %d grains fitted, strain error RMS %.3g, median stress sd %.2f MPa; matched %zu (%d correct, %d wrong)\n",
              r.xrdGrains, r.strainErrorRms, r.stressSigmaMedian / 1e6, r.match.pairs.size(), r.matchedCorrect, r.matchedWrong);
  std::printf("forces: %d unknowns, nullity %d, %d identifiable, ADMM %d (%s); median |f| rel err %.4f, median dir err %.2f deg, "
              "top-10%% overlap %.2f, false-contact |f| / true %.3f; %.1f s\n",
              r.solution.unknowns, r.solution.nullity, ident, r.solution.iterations, r.solution.converged ? "converged" : "not converged",
              r.medianRelativeError, r.medianDirectionErrorDeg, r.strongChainOverlap, r.falseContactForceRatio, r.seconds);
  std::printf("report: %s\n", writeChainReport(out, r, "grainlab fusion chain: CT + 3DXRD -> contact forces vs DEM truth").c_str());
  return 0;
}
