/// @file matching.h
/// @brief CT grains <-> diffraction (3DXRD) grains: one-to-one matching by a gated Hungarian
/// assignment on a cost mixing position distance and log(intensity / volume), with the scale and the
/// noise levels fitted robustly (iterated); merge of multi-layer (beam height) diffraction scans;
/// tracking of CT grains through load steps including fracture (largest fragment keeps the identity).
///
/// Cost of pair (i CT, j XRD), a chi-square with 4 degrees of freedom when the pair is right:
///   c_ij = |x_j − x_i − t|² / σ_x² + (ln I_j − ln V_i − ln k)² / σ_I²
/// with t a translation between the frames, k the intensity per unit volume, σ_x the per-axis position
/// noise, σ_I the log-intensity noise. Starting from t = 0, k = exp(median ln I − median ln V), σ_x and
/// σ_I from the options, the match and t (median offset), ln k (median), σ_x (from the median squared
/// distance: χ²₃ median 2.366), σ_I (1.4826 MAD) are iterated. A pair is only accepted when
/// c_ij < gateChi2 (unmatched grains cost gateChi2/2 each). Confidence per pair: with margin m = the
/// smaller of (second-best cost of the row, incl. staying unmatched) − c_ij and the same for the
/// column, confidence = 1 / (1 + exp(−m/2)) (the likelihood ratio of the pair vs its best rival).
#pragma once
#include <cstdint>
#include <vector>

#include "grainlab/core/types.h"

namespace grainlab::fusion {

/// A CT grain (from imaging::GrainRecord or a grain-table CSV).
struct CtGrain {
  std::int64_t id = 0;
  Vec3 centroid = Vec3::Zero();  ///< m (or any length unit shared with XrdGrain)
  double volume = 0;             ///< > 0
};

/// A diffraction grain (centre of mass, orientation, summed intensity of its spots per ring).
struct XrdGrain {
  std::int64_t id = 0;
  Vec3 centroid = Vec3::Zero();
  Mat3 U = Mat3::Identity();               ///< orientation matrix (crystal -> sample)
  std::vector<double> ringIntensity;       ///< summed spot intensity per ring (>= 0)
  double intensity = 0;                    ///< total; 0 => sum of ringIntensity
  double completeness = 1;                 ///< observed / predicted spots
  int layer = 0;                           ///< beam height index (multi-layer scans)
  double totalIntensity() const;
};

struct MatchOptions {
  double positionSigma = 0;   ///< initial σ_x per axis (length unit); 0 => 0.25 × median CT equivalent radius
  double logIntensitySigma = 0.2;  ///< initial σ_I
  double gateChi2 = 20.0;     ///< pairs with cost >= gate are not matched (χ²₄: p ≈ 5e-4)
  int iterations = 6;         ///< refits of t, k, σ_x, σ_I
  bool fitTranslation = true; ///< fit a frame translation t
  double minCompleteness = 0; ///< diffraction grains below this completeness are ignored (reported unmatched)
};

struct MatchPair {
  int ct = -1, xrd = -1;      ///< indices into the inputs
  double cost = 0;            ///< χ² cost
  double distance = 0;        ///< |x_j − x_i − t|
  double logRatio = 0;        ///< ln I − ln V − ln k
  double margin = 0;          ///< χ² gap to the best rival
  double confidence = 0;      ///< 1 / (1 + exp(−margin/2))
};

struct MatchResult {
  std::vector<MatchPair> pairs;
  std::vector<int> unmatchedCt, unmatchedXrd;
  std::vector<int> ctToXrd, xrdToCt;   ///< -1 when unmatched
  Vec3 translation = Vec3::Zero();     ///< fitted t
  double intensityPerVolume = 0;       ///< fitted k
  double positionSigma = 0, logIntensitySigma = 0;
  int iterations = 0;
};

/// Matches CT grains to diffraction grains. Value error for non-positive volumes / intensities or
/// non-finite centroids (naming the grain id).
MatchResult matchGrains(const std::vector<CtGrain>& ct, const std::vector<XrdGrain>& xrd, const MatchOptions& options = {});

struct LayerMergeOptions {
  double distanceTolerance = 0;     ///< centroid distance for the same grain in two layers; 0 => required
  double misorientationTolerance = 0.01;  ///< rad (needs the point-group symmetry; empty => identity only)
};

/// Merges the grains of a multi-layer scan (XrdGrain::layer): grains of adjacent layers within the
/// distance and misorientation tolerances are paired one-to-one (Hungarian) and merged into one grain
/// (intensities and ring intensities summed, centroid intensity-weighted, orientation and layer of the
/// stronger part, completeness intensity-weighted). `sym` are the symmetry operators (xrd crystal).
/// Returns the merged list; mergedFrom[k] lists the input indices of output k.
std::vector<XrdGrain> mergeLayers(const std::vector<XrdGrain>& grains, const std::vector<Mat3>& sym,
                                  const LayerMergeOptions& options, std::vector<std::vector<int>>* mergedFrom = nullptr);

/// A CT grain table at one load step; parent is unused on input.
struct TrackOptions {
  double positionSigma = 0;   ///< per-axis σ of the step displacement after the median shift; 0 => 0.25 × median radius
  double logVolumeSigma = 0.1;
  double gateChi2 = 20.0;
  double fragmentRadiusFactor = 1.5;  ///< a fragment lies within factor × parent equivalent radius
};

struct TrackResult {
  std::vector<std::int64_t> identity;  ///< identity of each grain of the next step (prev id, or a new id)
  std::vector<int> parent;             ///< index of the previous-step grain it descends from, -1 = new
  std::vector<std::uint8_t> fragment;  ///< 1 when it is a fragment of a fractured grain
  std::vector<int> lost;               ///< previous-step grains with no descendant
  Vec3 shift = Vec3::Zero();           ///< median displacement
};

/// Follows grains from `prev` to `next`: one-to-one gated matching on position (after the median
/// shift) and log volume; each unmatched next grain within fragmentRadiusFactor × the equivalent
/// radius of a previous grain is a fragment of it; among a parent's descendants the largest keeps the
/// parent's id, the others get new ids (max id + 1, ...).
TrackResult trackGrains(const std::vector<CtGrain>& prev, const std::vector<CtGrain>& next, const TrackOptions& options = {});

}  // namespace grainlab::fusion
