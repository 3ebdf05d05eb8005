#pragma once
// Running a scene: build the model (fill.h), fill -> settle -> rotate for tumbler scenes (or
// just run an explicit scene), H5MD snapshots through the store (core/store.h) with its XDMF
// sidecar, checkpoints for --resume (checkpoint.h), progress through a callback, a summary.
//
//   RunOptions opt;  opt.output = "RUN.h5";  opt.threads = 2;
//   RunSummary s = RunScene(LoadScene("scene.toml"), opt);
//
// Output RUN.h5 (written as RUN.h5.partial when checkpoints are on, else under a hidden
// temporary, renamed when complete):
//   /particles/all/...  snapshots: the first at the start of rotation (tumbler scenes) or at
//                       t = 0, then every [output] snapshot_interval, and the final state.
//                       step = engine steps since the start of the run (settling included);
//                       time = (step - rotation_start_step) x dt, computed as that product
//                       (core/step_time.h: 300000 x 1e-05 s is 3.0 exactly), i.e. seconds since
//                       rotation started; rotation_start_step is 0 for an explicit scene.
//                       Values in particle-id order (beads, then the tracer, then rough-wall
//                       particles); species: 0 dark, 1 light (band), 2 tracer, -1 wall.
//   /meta               kind "simulation", the scene text, effects, and extra keys (numbers
//                       as float64 / int64 attributes): contact (the derived pair and which
//                       inputs it came from), contact_warnings, dt, seed, particles,
//                       rotation_start_step, settled_level / predicted_level / bead_tops_level
//                       (m), requested_fill, achieved_fill, bed_packing, fill_beads_initial,
//                       fill_settles, settle_steps, settle_time, warnings, observers (what ran),
//                       observer.<name>.from ("inline" | "snapshots"), .frames (the frames it
//                       saw) and .frames_not_stored (of those, frames that are not snapshots),
//                       and the tumbler keys (core/tumbler_keys.h).
//   /observations/...   the tables of the observers the scene's [observe] asks for (passes,
//                       residence, repose -> free_surface, field, band_rotations -> band,
//                       sections -> section_band; see observer.h), computed inline, or from
//                       the stored snapshots at the end when the run writes checkpoints.
// Checkpoints every [output] checkpoint_interval of rotation time, to RUN.h5.checkpoint; with
// resume = true a run continues from it and ends bitwise identical to an uninterrupted run
// of the same scene (on any thread count: model.h ExecutionOptions).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tumbler/sim/contact_params.h"
#include "tumbler/sim/scene.h"
#include "tumbler/sim/state.h"

namespace tumbler::sim {

enum class RunPhase { kSettle, kRotate };  // kRotate: also the run of an explicit scene
const char* ToString(RunPhase phase);      // "settle" | "rotate" ("run" for explicit scenes)

struct Progress {
  RunPhase phase = RunPhase::kRotate;
  bool explicit_scene = false;
  int settle = 0;                          // which settle ([fill] match_level refills and settles again), from 1
  double time = 0.0;                       // s simulated in this phase
  double end_time = 0.0;                   // s, the phase's length (settling: the cap)
  std::int64_t step = 0;                   // engine steps so far
  double particle_steps_per_second = 0.0;  // moving particles x steps / wall second, this phase
  double eta_seconds = 0.0;                // wall seconds left in this phase (estimate)
  std::string Line() const;                // "sim: rotate 42% t=1.26/3.00 s 2.1e6 p-steps/s ETA 00:01:10"
                                           // ("sim: settle 2 ..." for a refill's settle)
};

struct RunOptions {
  std::filesystem::path output;                   // RUN.h5 (required); its folder must exist
  int threads = 1;                                // OpenMP threads (>= 1)
  bool resume = false;                            // continue from RUN.h5.checkpoint if there is one
  std::string author;                             // /h5md/author name; "" = core DefaultAuthor()
  std::function<void(const Progress&)> progress;  // may be empty
  double progress_interval = 1.0;                 // wall seconds between progress calls
  // Testing: return (without committing the output, like a kill -9) right after the k-th
  // checkpoint has been written; -1: never.
  int stop_after_checkpoints = -1;
  // Overrides the scene's seed (`tumbler sim --seed`): the same scene with another initial
  // packing. /meta seed holds the seed used and seed_source says where it came from.
  std::optional<std::uint64_t> seed;
  bool IsValid(std::string* why) const;
};

struct RunTiming {  // wall seconds (the `timing` JSON)
  double pair = 0.0, wall = 0.0, integrate = 0.0, neighbor = 0.0, observe = 0.0, output = 0.0;
};

struct RunSummary {
  bool completed = false;  // false: stopped by stop_after_checkpoints
  bool resumed = false;    // continued from a checkpoint
  std::int64_t steps = 0;  // engine steps of the whole run (settling included)
  std::int64_t rotation_steps = 0;
  int particles = 0;          // moving particles
  int wall_particles = 0;     // fixed rough-wall particles
  double wall_seconds = 0.0;  // this process, whole run
  double rotation_wall_seconds = 0.0;
  double particle_steps_per_second = 0.0;  // rotation phase (tumbler scenes), whole run otherwise
  double dt = 0.0;                         // s
  double simulated_time = 0.0;             // s of rotation (or of the explicit run)
  RunTiming timing;
  Warnings warnings;                          // engine counters
  std::vector<std::string> warning_messages;  // contact-pair, observers, settling notes
  std::vector<std::string> effects;
  ContactParams contact;
  // Settling (tumbler scenes): the measured free-surface level (fill.h MeasureBedLevel) vs core
  // geometry's h for the requested fill, and the fill fraction under the measured level.
  bool settled = false;  // a tumbler scene settled (converged or capped)
  bool settle_converged = false;
  std::int64_t settle_steps = 0;
  double settle_time = 0.0;      // s
  double settled_level = 0.0;    // m
  double predicted_level = 0.0;  // m
  double achieved_fill = 0.0;    // FilledVolume(settled_level) / Volume (NaN: not measurable)
  int fill_settles = 0;          // settles the fill took ([fill] match_level: up to max_settles)
  int band_particles = 0;
  int tracer_id = -1;
  std::int64_t snapshots = 0;
  std::int64_t checkpoints = 0;
  std::string BriefReport() const;
};

// Runs the scene. Throws InputError for bad options, a scene the engine refuses, a damaged
// or foreign checkpoint, or an unwritable output; numerical trouble is counted in the summary.
// `final_state` (optional) receives the engine state at the end.
RunSummary RunScene(const Scene& scene, const RunOptions& options, State* final_state = nullptr);

}  // namespace tumbler::sim
