/// @file bond_law.h
/// @brief Bond-law plug-in interface and the parallel-bond law (Potyondy & Cundall 2004).
///
/// Parallel bond increments per step (DESIGN.md), with n from i to j, contact point at the bond
/// centre, Δun = −(vrel·n) dt (approach > 0), Δus = vrel,t dt, Δθ = (ωj − ωi) dt:
///   ΔFn = k̄n A Δun, ΔFs = −k̄s A Δus, ΔMn = −k̄s J Δθn, ΔMs = −k̄n I Δθs,
///   σmax = −Fn/A + β̄|Ms| R̄/I, τmax = |Fs|/A + β̄|Mn| R̄/J;
/// breaks in tension when σmax ≥ σ̄c, else in shear when τmax ≥ τ̄c. Contact bonds carry force only
/// (kn, ks in N/m) and break when the tensile normal force ≥ tensileStrength (N) or |Fs| ≥
/// shearStrength (N). Shear force and bending moment are rotated with the bond normal each step.
#pragma once
#include <vector>

#include "grainlab/core/params.h"
#include "grainlab/dem/bonds.h"
#include "grainlab/dem/particles.h"

namespace grainlab::dem {

/// Per-thread force sink of the engine (SoA, size = number of particles).
struct ForceBuffer {
  std::vector<double> fx, fy, fz, tx, ty, tz;
  void resize(std::size_t n);
  void clear();
};

class BondLaw {
 public:
  virtual ~BondLaw() = default;
  virtual const char* name() const = 0;
  virtual const ParamSet& params() const = 0;
  /// Updates bonds [begin, end): state, forces into `out`, breakage (sets broken, appends events
  /// with time/step filled by the engine). Must only write bond state of its own range.
  virtual void compute(const Particles& p, Bonds& b, Index begin, Index end, double dt, ForceBuffer& out,
                       std::vector<BondBreakEvent>& breaks) const = 0;
  /// Normal and rotational stiffness a bond adds to each of its particles (for the time step).
  virtual void stiffness(const Bonds& b, Index bond, double& kTranslational, double& kRotational) const = 0;
  /// Elastic energy stored in bond `bond` (J).
  virtual double strainEnergy(const Bonds& b, Index bond) const = 0;
};

/// "parallel_bond": the Potyondy–Cundall parallel bond (and force-only contact bonds).
/// Parameter: moment_factor β̄ (Itasca's moment-contribution factor, default 1).
class ParallelBondLaw final : public BondLaw {
 public:
  explicit ParallelBondLaw(const ParamSet& p);
  static ParamSet declare();
  const char* name() const override { return "parallel_bond"; }
  const ParamSet& params() const override { return mParams; }
  void compute(const Particles& p, Bonds& b, Index begin, Index end, double dt, ForceBuffer& out,
               std::vector<BondBreakEvent>& breaks) const override;
  void stiffness(const Bonds& b, Index bond, double& kTranslational, double& kRotational) const override;
  double strainEnergy(const Bonds& b, Index bond) const override;

 private:
  ParamSet mParams;
  double mBeta;
};

/// Seed Eq. 7.1: parallel-bond normal stiffness k̄n ≈ Ē/(Ra+Rb) (Pa/m).
inline double bondStiffnessFromModulus(double modulus, double ra, double rb) { return modulus / (ra + rb); }

}  // namespace grainlab::dem
