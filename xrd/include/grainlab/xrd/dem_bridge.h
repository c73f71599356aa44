/// @file dem_bridge.h
/// @brief DEM <-> XRD: a grain's Love-Weber stress -> lattice strain through the single-crystal compliance
/// in its crystal orientation (random or given U) -> predicted g-vectors and spots; and the grain-by-grain,
/// step-by-step comparison of predicted with measured strains (what diagnose/ needs).
///
/// Deliberately independent of the dem/ API: it takes a plain per-grain record. To feed it from a DEM run
/// (dem/tracking.h): for grain i at a load step, id = i, stress = GrainState::stress[i] (Pa, compression
/// positive, set compressionPositive = true), position = GrainState::position[i], volume = the grain volume,
/// U = currentOrientation(U0[i], GrainState::rotation[i]) with U0 the grain's crystal orientation at the start
/// (randomOrientations() when unknown, or the measured U of the matched grain).
#pragma once
#include <grainlab/core/types.h>
#include <grainlab/xrd/simulate.h>
#include <grainlab/xrd/stiffness.h>
#include <grainlab/xrd/strain_fit.h>

#include <cstdint>
#include <vector>

namespace grainlab::xrd {

/// One grain of a DEM state, as the bridge needs it.
struct DemGrainStress {
  int id = 0;
  Mat3 stress = Mat3::Zero();     ///< Love-Weber grain-averaged stress, Pa, sample frame
  bool compressionPositive = true;  ///< dem/ reports compression positive
  double volume = 0;              ///< m^3
  Vec3 position = Vec3::Zero();   ///< m, sample frame
  Mat3 U = Mat3::Identity();      ///< crystal orientation (Fable crystal frame -> sample)
};

/// U at a later step: the DEM rigid rotation since the start applied to the initial crystal orientation.
Mat3 currentOrientation(const Mat3& U0, const Quat& demRotationSinceStart);
/// n uniformly distributed random orientations (Haar measure), reproducible from seed.
std::vector<Mat3> randomOrientations(std::size_t n, std::uint64_t seed);

/// Lattice strain tensor (sample frame) of a grain under its DEM stress: eps = C(U R)^-1 sigma, returned in
/// the `sign` convention requested (the stress's own convention is taken from the record).
Mat3 predictLatticeStrain(const DemGrainStress& g, const Stiffness& stiffness, const Mat3& R,
                          SignConvention sign = SignConvention::CompressionPositive);

/// SimGrains (tension-positive strain, as simulate.h wants) for a forward simulation of the DEM state.
std::vector<SimGrain> demToSimGrains(const std::vector<DemGrainStress>& grains, const Stiffness& stiffness,
                                     const Mat3& R);

/// Measured strain of one grain (e.g. a StrainFitResult) to compare with.
struct MeasuredStrain {
  int id = 0;
  Vector6 strain = Vector6::Zero();  ///< [xx,yy,zz,xy,xz,yz], sample frame
  Matrix6 covariance = Matrix6::Zero();
  SignConvention sign = SignConvention::CompressionPositive;
};
struct StrainComparison {
  int id = 0;
  Vector6 predicted = Vector6::Zero(), measured = Vector6::Zero(), difference = Vector6::Zero();  ///< sign as asked
  Vector6 z = Vector6::Zero();  ///< difference / measured sigma (0 where the sigma is 0)
};
struct ComparisonSummary {
  std::vector<StrainComparison> grains;  ///< grains present in both, by id
  std::vector<int> missingMeasured, missingPredicted;
  Vector6 rmsDifference = Vector6::Zero();
  double rmsZ = 0;
};
/// Grain-by-grain comparison (one load step) in convention `sign`.
ComparisonSummary compareStrains(const std::vector<DemGrainStress>& dem, const std::vector<MeasuredStrain>& measured,
                                 const Stiffness& stiffness, const Mat3& R,
                                 SignConvention sign = SignConvention::CompressionPositive);

}  // namespace grainlab::xrd
