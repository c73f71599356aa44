/// @file segment.h
/// @brief Separation of touching grains: threshold -> mask -> Euclidean distance transform ->
/// marker-controlled watershed with h-maxima markers -> labels, with over-/under-segmentation
/// control (h, minimum volume, merge of regions sharing a large interface) and a report of
/// merged / split candidates.
///
/// Algorithms (own implementations, see docs/imaging.md for the choice):
/// - exact EDT by the separable lower-envelope algorithm of Felzenszwalb & Huttenlocher (2012),
///   O(N), OpenMP over lines;
/// - watershed by union-find flooding of the distance map from its maxima downwards (voxels
///   bucket-sorted on the integer squared distance); when two basins meet at level d, the one whose
///   peak exceeds d by less than h (its dynamic) is absorbed: this is exactly watershed from the
///   h-maxima markers (regional maxima of the h-reconstruction), computed in one pass.
#pragma once
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "grainlab/core/volume.h"

namespace grainlab::imaging {

/// Connected components of the foreground (connectivity 6, 18 or 26). Labels 1..count, count
/// returned; sizes (optional) gets voxel counts indexed by label (sizes[0] = background count).
int labelComponents(const Mask& m, int connectivity, LabelVolume& labels, std::vector<std::int64_t>* sizes = nullptr);

/// Squared Euclidean distance (voxel units, anisotropic voxel sizes honoured through the ratios
/// to the x voxel size) from each foreground voxel to the nearest background voxel centre;
/// background voxels get 0. borderIsBackground: voxels outside the volume count as background
/// (false = the volume continues as foreground, so grains cut by the border are not eroded).
Volume<float> squaredDistanceTransform(const Mask& m, bool borderIsBackground = false);
/// sqrt of the above.
Volume<float> distanceTransform(const Mask& m, bool borderIsBackground = false);

struct WatershedOptions {
  double h = 1.0;               ///< voxels: minimum dynamic of a distance maximum to seed a grain (> 0)
  std::int64_t minVolume = 20;  ///< voxels: smaller regions are merged into their largest-interface neighbour
  /// Merge two regions when their shared interface area (voxel faces) exceeds
  /// mergeRatio * min(Va, Vb)^(2/3) (0 disables, the default). A sphere cut in halves has ratio
  /// ~1.9; blurred touching spheres reach 0.3-0.9, and grains pressed together or fresh fragments
  /// more, so automatic merging is opt-in; the candidates are always reported.
  double mergeRatio = 0.0;
  /// Adjacent pairs with an interface ratio >= reportRatio are listed as merge candidates.
  double reportRatio = 0.9;
  /// Report (not change) regions larger than splitFactor * median volume as under-segmentation candidates.
  double splitFactor = 2.2;
  int connectivity = 6;         ///< 6 or 26: neighbourhood of the flooding
  bool borderIsBackground = false;
};

struct WatershedReport {
  int markers = 0;                 ///< basins seeded by h-maxima
  int regions = 0;                 ///< final labels
  int mergedSmall = 0;             ///< regions merged because below minVolume
  std::vector<std::pair<int, int>> merged;  ///< (kept, absorbed) final ids after interface merges (absorbed = pre-merge id)
  std::vector<int> splitCandidates;         ///< final ids of unusually large regions
  std::vector<std::pair<int, int>> mergeCandidates;  ///< adjacent final pairs with interface ratio >= reportRatio
};

/// Watershed of the mask's distance map. Labels are 1..regions, ordered by first voxel (z, y, x).
/// Throws a Value error for h <= 0 or a connectivity other than 6 / 26.
LabelVolume watershedSeparate(const Mask& mask, const WatershedOptions& options = {}, WatershedReport* report = nullptr);

/// Full grey -> labels pipeline.
struct SegmentOptions {
  enum class Filter { None, Gaussian, Median, Bilateral };
  Filter filter = Filter::Gaussian;
  double sigma = 1.0;           ///< voxels: Gaussian sigma / bilateral spatial sigma
  int medianRadius = 1;
  double rangeSigma = 0.0;      ///< bilateral range sigma (grey units; 0 = 0.25 * (p99 - p1))
  enum class Threshold { Otsu, Intermeans };
  /// Automatic threshold: Otsu, or intermeans started from Otsu (default: unbiased volumes).
  Threshold thresholdMethod = Threshold::Intermeans;
  double thresholdValue = std::numeric_limits<double>::quiet_NaN();  ///< fixed threshold; NaN = automatic
  bool grainsBright = true;     ///< grains are brighter than pores
  bool fillHoles = true;
  std::int64_t minSpeckVoxels = 30;  ///< foreground components smaller than this are dropped
  WatershedOptions watershed;
};
SegmentOptions::Filter parseFilter(const std::string& s);  ///< "none", "gaussian", "median", "bilateral"

struct SegmentResult {
  LabelVolume labels;
  double threshold = 0.0;
  std::int64_t foregroundVoxels = 0;
  WatershedReport report;
};
/// Grey -> filter -> threshold -> holes/specks -> EDT watershed. NaN voxels: Value error.
/// An all-background volume gives an empty label volume (all 0, regions = 0), not an error.
SegmentResult segmentGrains(const Volume<float>& grey, const SegmentOptions& options = {});

}  // namespace grainlab::imaging
