/// @file distributed.h
/// @brief diagnose's independent simulations spread over MPI ranks (OpenMPI): `mpirun -np P grainlab
/// diagnose ...` makes rank 0 run the diagnosis and ranks 1..P-1 run the simulations it asks for.
///
/// Rank 0 sends a job (simulator name + ModelState) to each idle worker and hands out the next job as
/// soon as a result comes back (dynamic load balance: DEM runs differ in cost). Every rank reads the
/// same recording and model and builds the same forward models, so a job is only a few hundred bytes
/// and a result is the simulated Recording (MessagePack, doubles bit-exact). The diagnosis is the
/// same as a run with threads: the Evaluator's cache and batch order do not depend on who ran a job.
/// Waiting ranks poll with short sleeps instead of MPI's busy wait, so a master rank on the same
/// cores as its workers costs them nothing. MPI headers stay in distributed.cpp.
#pragma once
#include <map>
#include <memory>
#include <string>

#include "grainlab/diagnose/simulator.h"

namespace grainlab::diagnose::distributed {

/// True when grainlab was built with MPI.
bool available();

/// True when the environment says this process is one of several ranks started by mpirun/srun
/// (OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX/SLURM equivalents > 1).
bool launchedWithSeveralRanks();

/// MPI for the lifetime of the object (MPI_Init_thread ... MPI_Finalize). Throws grainlab::Error
/// (Usage) when grainlab was built without MPI.
class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return mRank; }
  int size() const { return mSize; }

 private:
  int mRank = 0, mSize = 1;
};

/// Rank 0's side: installs itself as the process's RemoteRunner (see simulator.h) so every Evaluator
/// sends its batches to the workers; the destructor tells the workers to stop and uninstalls it.
class Master final : public RemoteRunner {
 public:
  explicit Master(const Session& session);
  ~Master() override;
  int workers() const override { return mWorkers; }
  std::vector<Recording> runBatch(const std::string& simulatorName, const std::vector<ModelState>& states) override;

 private:
  int mWorkers;
  bool mStopped = false;
};

/// A worker rank's loop: runs jobs with the simulator of the requested name until rank 0 says stop.
/// A simulation that throws is reported back (rank 0 rethrows it as the same grainlab::Error kind).
void serve(const Session& session, const std::map<std::string, const Simulator*>& simulators);

/// Serialisation used on the wire (exposed for tests): exact round trip of every field.
std::string packState(const std::string& simulatorName, const ModelState& s);
void unpackState(const std::string& bytes, std::string& simulatorName, ModelState& s);
std::string packRecording(const Recording& r);
Recording unpackRecording(const std::string& bytes);

}  // namespace grainlab::diagnose::distributed
