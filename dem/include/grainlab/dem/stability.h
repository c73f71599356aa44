/// @file stability.h
/// @brief Instability detection beyond Simulation::stageCheck (which catches non-finite particle/bond
/// state, particles moving more than half a radius per step and pair overlaps above
/// SimulationOptions::maxOverlapRatio): initial-state checks of a specimen (grains overlapping each
/// other or crossing the specimen walls), particle–wall penetration, velocity-controlled walls moving
/// too far per step, and a kinetic-energy blow-up test from the energy balance.
///
/// Energy balance: the kinetic energy of the particles can never exceed the energy the system held at
/// the start (kinetic + contact and bond strain) plus the work the walls did on it plus the
/// gravitational energy released. The monitor integrates |F_w · v_w| dt over all walls every step
/// (an upper bound of the wall work) and stops the run when KE > energyFactor × that bound at
/// `blowupChecks` consecutive checks: energy created from nothing is the signature of a numerical
/// instability (time step too large for the stiffness, a broken force law), not of physics.
/// Non-finite kinetic energy stops the run at once. Forces the book-keeping does not see (a membrane
/// driven by hooks) need energyFactor = 0 (the test off).
///
/// Every check throws grainlab::Error of kind Unstable (exit code 7) naming the particle, wall or
/// bond and what to change; initial-state checks of input data throw Value errors naming the file.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "grainlab/core/types.h"
#include "grainlab/dem/simulation.h"

namespace grainlab::dem {

struct StabilityLimits {
  int interval = 100;                 ///< steps between the (O(n·walls)) checks; 0 = never
  double maxWallOverlapRatio = 0.5;   ///< particle–wall overlap / particle radius
  double maxWallStepFraction = 0.05;  ///< velocity-controlled wall travel per step / smallest radius
  double energyFactor = 10;           ///< KE may not exceed this × (initial energy + wall work + gravity); <= 0: off
  double energyFloor = 1e-300;        ///< J added to the bound (all-at-rest starts)
  int blowupChecks = 3;               ///< consecutive checks above the bound that stop the run
};

/// Grains of a scan (centres, equivalent radii, ids) overlapping by more than maxRatio × the smaller
/// radius: Value error naming `file`, both ids and the overlap. A cell grid keeps it O(n).
void checkGrainOverlaps(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                        const std::vector<std::int64_t>& ids, double maxRatio, const std::string& file);

/// Grains whose centre lies outside a z-axis cylinder (radius, [zmin, zmax]) or whose sphere crosses
/// its walls by more than maxRatio × radius: Value error naming `file`, the grain id and the wall.
void checkGrainsInsideCylinder(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                               const std::vector<std::int64_t>& ids, double cylRadius, double zmin, double zmax,
                               double maxRatio, const std::string& file);
/// Same for an axis-aligned box [lo, hi].
void checkGrainsInsideBox(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                          const std::vector<std::int64_t>& ids, const Vec3& lo, const Vec3& hi, double maxRatio,
                          const std::string& file);

/// Particle–wall overlap above maxRatio × radius: Unstable error naming the particle id and the wall.
void checkWallPenetration(const Simulation& sim, double maxRatio);
/// Velocity-controlled (non-servo) walls moving more than maxFraction × the smallest radius per
/// step: Unstable error naming the wall, its speed and the largest safe speed.
void checkWallSpeeds(const Simulation& sim, double maxFraction);

/// Before a run: a platen driven at `speed` (m/s) would move more than maxFraction × the smallest
/// radius per time step. Unstable error naming `field` = `value` (e.g. loading.axial_strain_rate) in
/// `file`, with the largest safe speed.
void checkLoadingSpeed(const Simulation& sim, double speed, double maxFraction, const std::string& field,
                       const std::string& value, const std::string& file);

/// A custom stage (inserted before "record") running the checks above every `interval` steps and
/// the energy-balance blow-up test. Accumulates the wall work every step.
class StabilityMonitor : public Stage {
 public:
  explicit StabilityMonitor(StabilityLimits limits = {}) : mLimits(limits) {}
  const char* name() const override { return "stability"; }
  void run(Simulation& sim) override;
  /// Upper bound of the energy supplied so far (J): initial energy + Σ|F·v|dt of the walls + gravity released.
  double suppliedEnergyBound() const { return mInitial + mWallWork + mGravityReleased; }
  double wallWork() const { return mWallWork; }
  /// Takes the reference energy now (installStabilityMonitor calls it on an initialized simulation;
  /// otherwise the first run, after the first step, does).
  void begin(const Simulation& sim);
  /// Checkpoint / restart: the reference energy, the accumulated wall work and gravity release, the
  /// blow-up counter and the wall velocities of the previous step, as exact doubles, so that a resumed
  /// run applies the same bound at the same steps as the uninterrupted one.
  std::vector<double> saveState() const override;
  /// Takes back saveState's vector (a Format error when its length does not fit the wall count).
  void restoreState(const std::vector<double>& state) override;

 private:
  StabilityLimits mLimits;
  bool mStarted = false;
  double mInitial = 0, mWallWork = 0, mGravityReleased = 0, mGravity0 = 0, mPreviousKinetic = 0;
  int mGrowing = 0;
  std::vector<Vec3> mWallVelocity;
  std::vector<double> mWallRadialVelocity;
};

/// Inserts a StabilityMonitor before the "record" stage and returns it (owned by the simulation).
/// Install it after Simulation::initialize() so that the reference energy is the t = 0 state.
StabilityMonitor& installStabilityMonitor(Simulation& sim, const StabilityLimits& limits = {});

}  // namespace grainlab::dem
