/// @file observables.h
/// @brief Everything comparable in a recording, as named 1-D series: load-curve observables vs
/// axial strain and grain-field observables (displacement by height and radius, rotations) per scan.
///
/// Names (also the keys of diagnosis.json "per_observable"):
///   axial_stress        top-platen force / area (Pa) vs strain
///   bottom_stress       bottom-platen force / area (Pa) vs strain
///   force_ratio         bottom / top force vs strain (only where top stress > 5 % of its maximum)
///   lateral_stress, deviator_stress, volumetric_strain, fractured_fraction   (columns as recorded)
///   uz_by_height        mean vertical grain displacement / platen displacement, per scan, in
///                       `heightBins` bins of initial height z0/H  (region "scan k, z/H a–b")
///   uz_by_radius        same in `radiusBins` bins of initial radius r0/R
///   rotation_mean       mean grain rotation angle (rad) per scan
///   rotation_by_height  mean rotation angle per scan and height bin
///   fractured_by_height fraction of fractured grains per scan and height bin
///   <curve>_loop        a non-monotonic strain path (unload–reload loops): the curve's rows off the
///                       virgin loading curve (strain not above every earlier row), regions per branch;
///                       the curve itself keeps the virgin rows (all rows of a monotonic recording)
///   loop_modulus        ln of each loop's unloading secant modulus (axial stress, reversal row to the
///                       loop's lowest strain), one point per loop (region "loop k ...")
#pragma once
#include <map>
#include <string>
#include <vector>

#include "grainlab/diagnose/recording.h"

namespace grainlab::diagnose {

struct Observable {
  std::string name;
  std::string xLabel, yLabel;
  std::vector<double> x;             ///< abscissa (strain, or bin centre)
  std::vector<double> y;             ///< value
  std::vector<double> strain;        ///< axial strain each point belongs to (for windows / hold-out)
  std::vector<std::string> region;   ///< where the point is ("top platen", "scan 2, z/H 0.00-0.17", ...)
  bool isProfile = false;            ///< grain-field observable (x = bin centre)
  /// Unload–reload observable ("<name>_loop"): each region is one branch of the loading path; its
  /// noise level comes from second differences within a branch.
  bool branches = false;
  /// Values are natural logarithms (loop_modulus): the 3 % relative floor of the misfit scale is 0.03
  /// in absolute terms (3 % of the modulus), not 3 % of the logarithm's size.
  bool logValued = false;
};
using ObservableSet = std::map<std::string, Observable>;

struct ObservableOptions {
  int heightBins = 6;
  int radiusBins = 4;
  double ratioMinFraction = 0.05;  ///< force_ratio only where top stress > this × max
  int minGrainsPerBin = 3;
};

/// Extracts every observable `rec` has. `maskFrom` (the recording) fixes which samples/bins are
/// used so that a simulation's observables align point by point with the recording's; pass
/// nullptr when extracting from the recording itself.
ObservableSet extractObservables(const Recording& rec, const ObservableOptions& opt = {},
                                 const Recording* maskFrom = nullptr);

/// Rotation angle (rad) of a unit quaternion, 2 acos(|qw|).
double rotationAngle(double qw, double qx, double qy, double qz);

}  // namespace grainlab::diagnose
