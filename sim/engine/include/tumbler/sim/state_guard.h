#pragma once
// The run's guard against a state the engine can no longer integrate: a NaN or infinite
// position, velocity or angular velocity, or a bead moving more than its own diameter in one
// step (its contacts cannot be resolved; a huge velocity or gravity, or dt far too large).
// RunScene checks after every call of StepN (at most 200 steps in the rotation, 0.01 s of
// settling) and before every snapshot and checkpoint: one pass over the moving particles
// outside the engine's loops, so the engine's bits and speed are untouched. The run stops at
// the first failing check with one line naming the step, the particle and the likely cause;
// the last good checkpoint (if any) stays.
#include <cstdint>
#include <string>

#include "tumbler/sim/model.h"
#include "tumbler/sim/state.h"

namespace tumbler::sim {

class StateGuard {
 public:
  // Keeps the model's time step and gravity (the same for every bead count of a refilled bed).
  explicit StateGuard(const Model& model) : dt_(model.dt), gravity_(model.gravity) {}
  // Throws InputError "<where>: step S: particle P: <what>; cause: <cause>; the run
  // stopped<outcome>" when `state` fails (outcome e.g. "; nothing was written").
  void Check(const State& state, const std::string& where, const std::string& outcome = "");

 private:
  double dt_;                    // s
  Eigen::Vector3d gravity_;      // m/s^2
  std::int64_t last_step_ = -1;  // step of the last passed check (-1: none yet)
  double last_max_speed_ = 0.0;  // m/s, the largest speed then
  int last_fastest_ = -1;        // particle id that had it
};

}  // namespace tumbler::sim
