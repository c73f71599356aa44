/// @file recorder.h
/// @brief Recorders called by the "record" stage every `interval` steps: wall forces, energy.
/// (Bond-break events are always kept by the Simulation: Simulation::bondBreaks().)
#pragma once
#include <string>
#include <vector>

#include "grainlab/core/types.h"
#include "grainlab/dem/energy.h"
#include "grainlab/dem/walls.h"

namespace grainlab::dem {

class Simulation;

class Recorder {
 public:
  virtual ~Recorder() = default;
  virtual const char* name() const = 0;
  virtual void record(const Simulation& sim) = 0;
};

/// Force on every wall, and its position, per record.
class WallForceRecorder final : public Recorder {
 public:
  struct Row {
    double time = 0;
    Index step = 0;
    std::vector<WallForce> forces;  ///< one per wall, in Scene::walls order
    std::vector<Vec3> points;       ///< wall point (plane point / centre / axis point)
    std::vector<double> radii;      ///< wall radius (discs/cylinders)
  };
  const char* name() const override { return "wall_forces"; }
  void record(const Simulation& sim) override;
  const std::vector<Row>& rows() const { return mRows; }
 private:
  std::vector<Row> mRows;
};

class EnergyRecorder final : public Recorder {
 public:
  struct Row { double time = 0; Index step = 0; EnergyReport energy; };
  const char* name() const override { return "energy"; }
  void record(const Simulation& sim) override;
  const std::vector<Row>& rows() const { return mRows; }
 private:
  std::vector<Row> mRows;
};

}  // namespace grainlab::dem
