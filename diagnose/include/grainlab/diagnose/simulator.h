/// @file simulator.h
/// @brief The forward model seen by diagnose/: parameters in, a simulated Recording out; plus a
/// cached, parallel evaluator so that every distinct simulation runs once.
#pragma once
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "grainlab/diagnose/recording.h"

namespace grainlab::diagnose {

/// Parameter name -> value. Baseline names as in the grainlab-model/1 file ("normal_stiffness",
/// "friction", ...); effect parameters prefixed by nothing but unique ("mu_wall", "beta", ...).
using ParameterVector = std::map<std::string, double>;

/// Which physics is switched on, plus all parameter values.
struct ModelState {
  std::set<std::string> effects;  ///< enabled effect names (registry names)
  ParameterVector params;
  std::string key() const;        ///< canonical text used as the cache key
};

/// A forward model able to reproduce a recording's test.
class Simulator {
 public:
  virtual ~Simulator() = default;
  /// Short name for reports ("grainlab column model", "grainlab DEM").
  virtual std::string name() const = 0;
  /// Simulates the recording's test (same strains as rec.load's axial_strain and rec.scans).
  virtual Recording run(const ModelState& state) const = 0;
  /// Observables (names of observables.h) this model predicts; others are not compared.
  virtual std::set<std::string> predicts() const = 0;
  /// Effects this simulator can switch on (registry names).
  virtual std::set<std::string> supportsEffects() const = 0;
  /// Effects whose signature this model reproduces faithfully enough for its own test to be trusted.
  /// A second (high-fidelity) forward model re-screens the others (diagnosis.h, "DEM screening").
  virtual std::set<std::string> faithfulEffects() const { return supportsEffects(); }
  /// True for a forward model whose single run costs seconds or more (the DEM): diagnose then skips
  /// the Nelder–Mead screening with it and uses its Levenberg–Marquardt / probe stage directly.
  virtual bool expensive() const { return false; }
  /// Baseline parameters it takes, with their calibration bounds (name -> [lo, hi]) and whether
  /// they are fitted in log space.
  struct ParamRange { double lo, hi, initial; bool logScale; std::string unit; std::string doc; };
  virtual std::map<std::string, ParamRange> baselineParameters() const = 0;
};

/// Runs batches of simulations elsewhere (other MPI ranks: distributed.h). When one is installed,
/// every Evaluator sends the simulations it has not cached to it instead of its own threads.
class RemoteRunner {
 public:
  virtual ~RemoteRunner() = default;
  /// Number of simulations it runs at once.
  virtual int workers() const = 0;
  /// Runs each state with the simulator whose name() is simulatorName; results in input order.
  virtual std::vector<Recording> runBatch(const std::string& simulatorName, const std::vector<ModelState>& states) = 0;
};
/// Installs (or with nullptr removes) the process-wide RemoteRunner.
void setRemoteRunner(RemoteRunner* runner);
RemoteRunner* remoteRunner();

/// Runs simulations in parallel (std::thread pool, `threads` workers) and caches results by
/// ModelState::key(). Thread-safe. Counts runs and cache hits for the report.
class Evaluator {
 public:
  Evaluator(const Simulator& sim, int threads);
  /// One simulation (cached).
  std::shared_ptr<const Recording> run(const ModelState& s);
  /// Several at once, in parallel; results in input order.
  std::vector<std::shared_ptr<const Recording>> runMany(const std::vector<ModelState>& states);
  int simulations() const { return mRuns; }
  int cacheHits() const { return mHits; }
  const Simulator& simulator() const { return mSim; }
  int threads() const { return mThreads; }

 private:
  const Simulator& mSim;
  int mThreads;
  std::mutex mMutex;
  std::map<std::string, std::shared_ptr<const Recording>> mCache;
  int mRuns = 0, mHits = 0;
};

}  // namespace grainlab::diagnose
