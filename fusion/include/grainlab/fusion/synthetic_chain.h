/// @file synthetic_chain.h
/// @brief The whole fusion chain on one synthetic specimen with DEM truth: CT volume -> grains +
/// contacts; simulated 3DXRD of the DEM grain stresses -> fitted strains -> stresses; CT <-> XRD
/// matching; contact-force inversion; comparison with the DEM's own contact forces.
///
/// Steps (runSyntheticChain), for one relaxed DEM state (OedometerState):
///  1. CT: the DEM spheres are rasterised into a grey volume (voxel size h; partial volume by
///     `supersample`³ sub-samples in boundary voxels; Gaussian PSF imaging::gaussianFilter; Gaussian
///     noise at `snr`); imaging::segmentGrains (filter, threshold, EDT watershed) -> labels;
///     imaging::measureGrains -> centroids, volumes; imaging::findContacts -> contact points and
///     normals. Grain–wall contacts: a label whose voxels reach within `wallContactVoxels` of a wall
///     plane (positions known from the apparatus) gets a boundary contact at the centroid's foot
///     point on that wall, normal = the wall normal.
///  2. 3DXRD: every DEM grain gets a random crystal orientation (xrd::randomOrientations); its
///     Love–Weber stress -> lattice strain through the α-quartz stiffness (xrd::demToSimGrains) ->
///     spots of an ω scan (xrd::simulateScan, detector pixel and ω noise) -> g-vectors
///     (xrd::spotsToObservations) -> grain strain with covariance (xrd::fitStrain) -> stress with
///     covariance (xrd::stressFromStrain). The diffraction grain list carries the centre of mass
///     (DEM position + Gaussian noise `xrdPositionNoise`) and an integrated intensity ∝ volume ×
///     (1 + `intensityNoise` N(0,1)).
///  3. fusion::matchGrains(CT grains, diffraction grains): each matched CT grain gets the stress and
///     covariance of its diffraction grain; unmatched ones carry no stress rows.
///  4. fusion::solveContactForces with the CT contacts, the measured stresses and the platen loads
///     (top and bottom platen force from the DEM with `loadSigma` relative uncertainty: a load cell).
///  5. Evaluation against the truth: each CT label is assigned to the DEM sphere nearest to its
///     centroid (within half the sphere radius); a CT contact corresponds to the DEM contact of the same
///     pair (or sphere + wall). Reported: segmentation, contact detection (found / missed / false),
///     matching accuracy, fitted-strain error, force errors over the contacts found in both.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "grainlab/fusion/contact_forces.h"
#include "grainlab/fusion/matching.h"
#include "grainlab/fusion/synthetic_case.h"

namespace grainlab::fusion {

struct ChainOptions {
  // CT
  double voxelSize = 0;          ///< m; 0 => smallest DEM radius / 7
  int supersample = 3;           ///< partial-volume sub-samples per axis in boundary voxels
  double blurSigma = 0.7;        ///< voxels (Gaussian PSF)
  double snr = 10;               ///< contrast / noise sigma (<= 0: no noise)
  double wallContactVoxels = 1.5;  ///< boundary contact when a label comes this close to a wall plane
  // 3DXRD
  double sigmaPixel = 0.7;       ///< detector spot-position noise (pixels); 0.7 px -> ~1e-4 strain RMS (seed detector)
  double sigmaOmega = 0;         ///< radians
  double xrdPositionNoise = 10e-6;  ///< m, per axis, diffraction centre-of-mass error
  double intensityNoise = 0.15;  ///< relative, integrated intensity
  // loads and forces
  double loadSigma = 0.01;       ///< relative uncertainty of the platen load cells
  ForceOptions forces;
  std::uint64_t seed = 1;
};

struct ChainResult {
  // CT
  int ctGrains = 0;              ///< labels
  int ctGrainsMapped = 0;        ///< labels assigned to a DEM sphere (truth)
  int demGrains = 0;
  double threshold = 0;
  std::vector<CtGrain> ct;       ///< CT grain table (centroid, volume), label order
  std::vector<int> ctToDem;      ///< DEM sphere of each CT grain (-1: none)
  std::vector<ForceGrain> grains;        ///< the force problem (CT geometry + XRD stresses)
  std::vector<ForceContact> contacts;    ///< CT contacts (grain pairs and walls)
  std::vector<BoundaryLoad> loads;
  int contactsTrue = 0;          ///< DEM contacts with non-zero force among the DEM spheres
  int contactsFound = 0;         ///< CT contacts matched to a DEM contact
  int contactsFalse = 0;         ///< CT contacts with no DEM contact (gaps smaller than the resolution)
  double normalAngleMedianDeg = 0;  ///< CT vs DEM contact normals (found contacts)
  // XRD
  int xrdGrains = 0;
  double strainErrorRms = 0;     ///< fitted − true lattice strain, RMS over components and grains
  double stressSigmaMedian = 0;  ///< Pa, median of the per-component stress sd from the fit
  MatchResult match;
  int matchedCorrect = 0, matchedWrong = 0;
  // forces (over the found contacts)
  ForceSolution solution;
  std::vector<int> contactToDem;  ///< DEM contact index of each CT contact (-1: false contact)
  std::vector<double> demSign;    ///< +1 / −1: DEM force on CT grain a = demSign × DEM force
  std::vector<Vec3> trueForce;    ///< per CT contact: the DEM force on grain a (zero for false contacts)
  double medianRelativeError = 0; ///< | |f| − |f_true| | / |f_true| over found contacts
  double medianDirectionErrorDeg = 0;
  double strongChainOverlap = 0;  ///< top 10 % of the found contacts
  double falseContactForceRatio = 0;  ///< median |f| of false contacts / median |f_true| of found ones
  double seconds = 0;
};

/// Runs the chain on one DEM state (its grains are spheres: centroid = centre, radius). `boxMin` /
/// `boxMax`: the apparatus box (walls) of the state; the top wall sits at boxMax.z·(1 − strain).
ChainResult runSyntheticChain(const OedometerState& state, const Vec3& boxMin, const Vec3& boxMax,
                              const ChainOptions& options = {});

/// Writes DIR/report.html with PNGs (gnuplot): inferred vs true force magnitudes, direction-error
/// histogram, force networks (x–z projection) of the truth and of the inversion, and the key numbers;
/// plus DIR/forces.csv (per CT contact: estimate and truth) and DIR/network_{true,inferred}.vtp.
/// Returns the report path. Io error when gnuplot is missing.
std::string writeChainReport(const std::string& dir, const ChainResult& r, const std::string& title);

}  // namespace grainlab::fusion
