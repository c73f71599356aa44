/// @file checkpoint.h
/// @brief Checkpoint / restart of DEM runs: the complete engine state of a Simulation plus named
/// blocks of caller state (a scenario's recorders and bookkeeping) in one HDF5 file
/// (grainlab-checkpoint/1, docs/checkpoint.md), written atomically.
///
/// Engine state saved (bit-exact, every double stored as IEEE float64):
/// - particles: all SoA arrays (positions, velocities, orientations, angular velocities, the force and
///   torque accumulators of the last step — the first half kick of velocity Verlet uses them —,
///   radius, mass, inertia, agglomerate, id, fixed flags);
/// - bonds: topology, stiffness, strength, broken flags and their carried force/moment state and normals;
///   the bond-break event list;
/// - walls: geometry, material, motion and servo settings (in Scene::walls order);
/// - neighbour lists: the CSR pair list with each pair's contact history (shear force, rolling moment),
///   the wall candidate lists with their histories, and the reference positions of the last build —
///   so the restored run rebuilds its lists at exactly the same steps with the same pair order and the
///   same per-thread work split as the uninterrupted run;
/// - the wall forces of the last step (servo velocities of the next step depend on them), time, step,
///   time step, damping work, the kinetic-energy reference, contact counts and the Verlet skin.
/// Not saved (rebuilt from the inputs, which the input hashes guarantee to be the same): contact and bond
/// law parameters, effects (their setup is re-run on the freshly built scene, then the scene state is
/// overwritten), hooks, stages, engine Recorders (WallForceRecorder / EnergyRecorder rows), and scratch
/// buffers that every step overwrites. The engine draws no random numbers after set-up.
///
/// Restore protocol: build the Simulation exactly as for the original run (same scene, laws, effects,
/// hooks, options), then call restoreCheckpoint; it initializes the simulation if needed (effect setup on
/// the fresh scene) and overwrites the state. Stepping on gives the same bits as the uninterrupted run
/// for the same thread count.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "grainlab/core/csv.h"
#include "grainlab/core/types.h"

namespace grainlab::dem {

class Simulation;
struct Scene;

/// Format tag stored in the root attribute "format".
inline constexpr const char* kCheckpointFormat = "grainlab-checkpoint/1";

/// Named state of one component (a scenario's bookkeeping, an effect or hook with state): exact doubles,
/// integers (|v| < 2^53, stored as doubles), texts and tables. Keys: letters, digits, '_' (one HDF5 name).
class StateBlock {
 public:
  void set(const std::string& key, double v) { setReals(key, {v}); }
  void setReals(const std::string& key, std::vector<double> v);
  void setInt(const std::string& key, std::int64_t v) { setInts(key, {v}); }
  void setInts(const std::string& key, const std::vector<std::int64_t>& v);
  void setText(const std::string& key, std::string v);
  void setTable(const std::string& key, Table t);

  bool has(const std::string& key) const;
  /// Getters throw a Format error naming `source` and the key when it is missing or has the wrong size.
  double real(const std::string& key) const;
  const std::vector<double>& reals(const std::string& key) const;
  std::int64_t integer(const std::string& key) const;
  std::vector<std::int64_t> ints(const std::string& key) const;
  const std::string& text(const std::string& key) const;
  const Table& table(const std::string& key) const;

  const std::map<std::string, std::vector<double>>& allReals() const { return mReals; }
  const std::map<std::string, std::string>& allTexts() const { return mTexts; }
  const std::map<std::string, Table>& allTables() const { return mTables; }

  std::string source;  ///< names the block in errors ("checkpoint.h5 /blocks/scenario")

 private:
  std::map<std::string, std::vector<double>> mReals;
  std::map<std::string, std::string> mTexts;
  std::map<std::string, Table> mTables;
};

/// 64-bit FNV-1a hash over exact bytes (doubles by their bit pattern), printed as 16 hex digits.
/// Used for the input hashes of a checkpoint (detects mismatched inputs; not a security hash).
class StateHasher {
 public:
  StateHasher& add(double v);
  StateHasher& add(std::int64_t v);
  StateHasher& add(const std::string& s);
  StateHasher& add(const std::vector<double>& v);
  StateHasher& addBytes(const void* data, std::size_t n);
  std::uint64_t value() const { return mH; }
  std::string hex() const;

 private:
  std::uint64_t mH = 1469598103934665603ull;
};

/// Hash of a scene's complete state (particles, bonds, walls).
std::string hashScene(const Scene& scene);

/// What a checkpoint says about itself (root attributes).
struct CheckpointInfo {
  std::string path;
  std::string format;                         ///< kCheckpointFormat
  Index step = 0;
  double time = 0;                            ///< s
  double timestep = 0;                        ///< s
  int threads = 1;
  std::size_t particles = 0, bonds = 0, walls = 0;
  std::map<std::string, std::string> inputs;  ///< input hashes by name ("model", "experiment", ...)
  std::vector<std::string> blocks;            ///< names of the state blocks
};

/// Writes the engine state of `sim` (initialized) and the blocks to `path`: a temporary file in the same
/// folder, renamed onto `path` only when complete (the previous checkpoint stays valid until then).
/// `inputs`: hashes identifying the inputs (checked by requireMatchingInputs on resume).
void writeCheckpoint(const std::string& path, const Simulation& sim, const std::map<std::string, std::string>& inputs,
                     const std::map<std::string, StateBlock>& blocks = {});

/// Reads the root attributes (Io error if missing, Format error if not a grainlab checkpoint).
CheckpointInfo readCheckpointInfo(const std::string& path);

/// Throws a Value error naming the checkpoint, the first input whose hash differs (or is missing) and
/// both hashes, when `info` was written for other inputs.
void requireMatchingInputs(const CheckpointInfo& info, const std::map<std::string, std::string>& inputs);

/// Restores the engine state from `path` into `sim` (built like the simulation that wrote it; see the
/// file comment) and returns the state blocks. Throws a Value error when the sizes (particles, bonds,
/// walls and their names/kinds) or the thread count differ, Format errors for a damaged file.
std::map<std::string, StateBlock> restoreCheckpoint(const std::string& path, Simulation& sim);
/// The state blocks of a checkpoint without restoring anything (e.g. to replay a change of the scene's
/// size — a membrane installed after consolidation — before restoreCheckpoint). Io / Format errors as
/// readCheckpointInfo.
std::map<std::string, StateBlock> readCheckpointBlocks(const std::string& path);

/// Bitwise comparison of the complete engine state of two simulations (what a checkpoint holds):
/// "" when identical, else the first difference, e.g. "particles.vx[12]: 0.1 vs 0.10000000000000001".
std::string compareState(const Simulation& a, const Simulation& b);

/// Hash of the complete engine state of `sim` (the same content compareState compares).
std::string hashState(const Simulation& sim);

}  // namespace grainlab::dem
