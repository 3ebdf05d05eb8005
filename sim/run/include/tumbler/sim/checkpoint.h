#pragma once
// Checkpoints for `tumbler sim --resume`: the full engine state (every array of
// ForEachCheckpointArray -- positions, velocities, forces, slot order, neighbour lists and
// contact histories -- and the scalars), the run's own bookkeeping (band species, rotation
// start, settling result, how many snapshots the output holds), written as one HDF5 file
// "<RUN.h5>.checkpoint" through the store (atomically: a temporary renamed when complete, so a
// kill -9 leaves either the previous checkpoint or the new one). Doubles are stored as float64
// and read back bit for bit, so a resumed run continues bitwise identically.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tumbler/sim/model.h"
#include "tumbler/sim/state.h"

namespace tumbler::sim {

// What the run keeps beside the engine state.
struct RunBookkeeping {
  int threads = 1;                       // the thread count that wrote it (for the record: the
                                         // bits do not depend on it)
  std::int64_t rotation_start_step = 0;  // state.step when rotation (or the run) started
  double rotation_start_time = 0.0;      // state.time then, s
  std::int64_t settle_steps = 0;
  double settle_time = 0.0;  // s
  bool settle_converged = false;
  double settle_kinetic = 0.0;        // J per particle at the end of settling
  double settle_threshold = 0.0;      // J per particle
  double settled_level = 0.0;         // m (NaN for explicit scenes)
  double predicted_level = 0.0;       // m
  double achieved_fill = 0.0;         // fill fraction under the measured level (fill.h FillMatch)
  double bead_tops_level = 0.0;       // m, the bead tops (fill.h MeasureLevel)
  double bed_packing = 0.0;           // bulk packing of the settled bed
  std::int64_t initial_beads = 0;     // bed beads from packing_fraction, before any refill
  std::int64_t fill_settles = 0;      // settles the fill took
  int band_count = 0;                 // beads marked light
  std::int64_t snapshots = 0;         // frames in the output file
  std::int64_t checkpoints = 0;       // checkpoints written so far (this one included)
  std::vector<std::int32_t> species;  // (n) model.species at the checkpoint (band marks)
};

// "<run>.checkpoint"
std::filesystem::path CheckpointPath(const std::filesystem::path& run);

// Writes (atomically) the checkpoint of `state` + `book` for the scene text `scene_text`.
void WriteCheckpoint(const std::filesystem::path& path, const std::string& scene_text, const State& state,
                     const RunBookkeeping& book);

// Reads a checkpoint into `state` (then RestoreDerived(model, state)) and `book`. Throws
// InputError if the file is damaged, or was written for another scene text or does not fit
// the model.
void ReadCheckpoint(const std::filesystem::path& path, const std::string& scene_text, const Model& model, State* state,
                    RunBookkeeping* book);

// The number of moving particles a checkpoint holds (to rebuild the model it fits before
// ReadCheckpoint: a refilled bed has another bead count than the scene's first guess).
// Throws InputError if the file is not a readable checkpoint.
int CheckpointMovingParticles(const std::filesystem::path& path);

}  // namespace tumbler::sim
