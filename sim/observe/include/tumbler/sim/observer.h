#pragma once
// Observers: the simulation side's measurements, one code path for both places they
// run:
//   - inline, inside `tumbler sim` (RunScene feeds them frames at their own interval, in
//     particle-id order, like snapshots; the final state to all). A run that writes
//     checkpoints instead computes them at its end from its stored snapshots (ObserveStore), so
//     `sim --resume` gives bitwise the observations of an uninterrupted run; their sampling is
//     then the snapshot interval (a note says when it is coarser than an observer needs), and
//     times go to RunTiming::observe either way; and
//   - offline, `tumbler observe RUN.h5` (RunObservers feeds them the stored snapshots).
// An observer sees frames one by one (Observe) and hands back its tables/arrays at the end
// (Finish). It never sees the engine: only a FrameView (core/store.h) and the ObserverContext
// (the tumbler, from core TumblerKeys, and the run's constants). Each observer lives in its own
// sim/observe/src/observe_<name>.cpp; MakeObservers builds ONLY those the request asks for.
//
//   ObserverContext ctx = ObserverContext::FromKeys(keys, dt, tracer_ids);
//   auto obs = MakeObservers(ObserverRequest::FromScene(scene.observe, ctx), ctx);
//   for (frame ...) for (auto& o : obs) if (due) o->Observe({t, step, view});
//   for (auto& o : obs) Observations out = o->Finish();
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tumbler/core/geometry.h"
#include "tumbler/core/observations.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/sim/observe_options.h"
#include "tumbler/sim/scene.h"

namespace tumbler::sim {

// What every observer may know about the run besides the frames. SI units.
struct ObserverContext {
  TumblerGeometry tumbler;         // the tumbler's shape, centred at the origin, axis z
  double fill = 0.0;               // f, (0, 1)
  double omega = 0.0;              // rad/s about +z (signed)
  double particle_diameter = 0.0;  // d, m
  double level = 0.0;              // free-surface level h above the axis (core geometry), m
  std::vector<int> tracer_ids;     // particle ids of the tracers, in /meta order; empty: none
  double dt = 0.0;                 // engine time step, s (0: unknown)
  double period() const;           // T = 2 pi / |omega|, s (inf when omega = 0)
  // From the /meta tumbler keys (core/tumbler_keys.h); level from SolveFreeSurface. Throws
  // InputError naming the missing key (shape, fill, rpm and particle diameter are needed).
  static ObserverContext FromKeys(const TumblerKeys& keys, double dt, std::vector<int> tracer_ids);
  bool IsValid(std::string* why) const;
};

// One frame as an observer sees it.
struct ObservedFrame {
  double time = 0.0;      // s since the rotation started
  std::int64_t step = 0;  // engine step
  FrameView frame;        // positions (N x 3) in particle-id order; velocity, species, diameter
                          // as stored (species 0 dark, 1 light, 2 tracer, -1 wall particle)
};

// What an observer hands back: tables under /observations/<name>, arrays at absolute paths,
// and notes for the run (e.g. "passes: 12 stays shorter than T/10 dropped").
struct Observations {
  std::vector<ObservationTable> tables;
  std::vector<std::pair<std::string, Array>> arrays;  // path ("/observations/..."), array
  std::vector<std::string> notes;
};

// How often an observer wants frames.
struct Sampling {
  double interval = 0.0;  // s between frames it wants (0: every frame it can get)
  double coarsest = 0.0;  // s; frames further apart than this degrade the result (offline
                          // `observe` warns); 0: any spacing is fine
};

class Observer {
 public:
  virtual ~Observer() = default;
  virtual std::string name() const = 0;  // "passes", "residence", "free_surface", ...
  virtual Sampling sampling() const = 0;
  // Frames come in increasing time.
  virtual void Observe(const ObservedFrame& frame) = 0;
  // After the last frame: the tables/arrays to store. Called once.
  virtual Observations Finish() = 0;
};

// Which observers to build: the scene's [observe] plus the observers that have no scene key
// (yet): residence of the tracer, and the free surface's dynamic angle of repose.
struct ObserverRequest {
  ObserveSpec spec;           // passes, field, band_rotations, sections
  bool residence = false;     // tracer residence times tau/T, tau_fl/T (appendix A)
  bool free_surface = false;  // dynamic angle of repose beta vs time
  // From a scene's [observe]: residence is on with `passes` when the run has a tracer (the
  // wall-camera experiment the tracer serves); free_surface is on whenever [observe] asks for
  // anything (its cost is negligible, and every comparison needs the run's angle of repose).
  // A scene without [observe] requests nothing.
  static ObserverRequest FromScene(const ObserveSpec& spec, const ObserverContext& ctx);
  bool any() const { return spec.any() || residence || free_surface; }
  std::vector<std::string> Names() const;  // of what is requested, in build order
};

// Builds exactly the requested observers, in a fixed order (passes, residence, free_surface,
// field, band, sections). Throws InputError if the context cannot serve one (e.g. residence
// without a tracer). `*unavailable` lists requested observers this build cannot make (none
// today; kept for observers that need optional modules).
std::vector<std::unique_ptr<Observer>> MakeObservers(const ObserverRequest& request, const ObserverContext& ctx,
                                                     std::vector<std::string>* unavailable = nullptr);

// ---- the observers (each in sim/observe/src/observe_<name>.cpp) -------------------------------------

// Splits one particle's sampled history into fixed-bed stays (solid-body rotation) and passes
// through the flowing layer. A sample is "in the bed" when |v - omega x r| <= tolerance or the
// bead is deeper than bed_depth below the frame's free surface (the observers decide); the
// boundaries of a stay are put midway between the samples either side of it. Runs of bed
// samples shorter than min_stay are not stays; flowing gaps shorter than min_gap are bridged
// (collisions in the bed).
struct StayOptions {
  double tolerance = 0.0;  // m/s
  double min_stay = 0.0;   // s
  double min_gap = 0.0;    // s
};
struct Stay {
  double t_begin = 0.0, t_end = 0.0;  // s (midpoint boundaries)
  double z_entry = 0.0;               // m, z at the first bed sample
  double z_mean = 0.0;                // m, mean z over the bed samples
  double z_exit = 0.0;                // m, z at the last bed sample
  bool at_wall = true;                // every bed sample within the wall band
  bool wall_entry = false;            // the first bed sample within the wall band
  int samples = 0;                    // bed samples
  int wall_samples = 0;               // of which within the wall band
};
class StayTracker {
 public:
  explicit StayTracker(StayOptions options = {}) : o_(options) {}
  // One sample (in increasing time): time, in-bed classification, z, within the wall band.
  void Add(double t, bool in_bed, double z, bool at_wall);
  // After the last sample: completes a stay already followed by flowing samples (for longer
  // than min_gap). A stay still open at the end, or one open at the first sample, is dropped:
  // its length is unknown.
  void Finish();
  // Completed stays (min_stay or longer), in time order.
  const std::vector<Stay>& stays() const { return stays_; }

 private:
  StayOptions o_;
  std::vector<Stay> stays_;
  bool open_ = false;  // inside a stay whose start was seen
  Stay cur_;
  double last_bed_t_ = 0.0;         // last bed sample of the open stay
  double after_last_bed_t_ = -1.0;  // first flowing sample after last_bed_t_ (-1: none)
  double z_sum_ = 0.0;              // sum of z over the open stay's bed samples
  double prev_t_ = 0.0;             // previous sample's time
  bool have_prev_ = false;
  bool prev_in_bed_ = false;
  void Close();
};

// Distance from a point inside the tumbler to its wall (sphere: R - |p|; cylinder and double
// cone: the nearer of the lateral wall and the endwalls), m. Negative outside.
double WallDistance(const TumblerGeometry& tumbler, double x, double y, double z);

// Passes at the wall (observe_passes.cpp; options in observe_options.h).
std::unique_ptr<Observer> MakePassesObserver(const ObserverContext& ctx, const PassesOptions& options = {});

// Residence times of the tracers, one row per cycle of each, pooled (observe_residence.cpp;
// options in observe_options.h).
std::unique_ptr<Observer> MakeResidenceObserver(const ObserverContext& ctx, const ResidenceOptions& options = {});

std::unique_ptr<Observer> MakeFreeSurfaceObserver(const ObserverContext& ctx, double interval_T = 0.05);

// Wrapping helper "field"'s measurement modules: velocity_field.h (field + mean trajectories,
// sampled every `every` steps), surface_band.h (band at the frames nearest the given rotation
// numbers), section_cut.h (yz cuts of the last frame at the given x offsets).
std::unique_ptr<Observer> MakeFieldObserver(const ObserverContext& ctx, const FieldObserveSpec& spec);
std::unique_ptr<Observer> MakeBandObserver(const ObserverContext& ctx, const std::vector<double>& rotations);
std::unique_ptr<Observer> MakeSectionsObserver(const ObserverContext& ctx, const std::vector<double>& planes_x);

// ---- running observers over stored frames (offline `tumbler observe`, and `sim --resume`) ---

struct ObserveRunOptions {
  // Frames before this time (s since rotation start) are skipped (e.g. the spin-up).
  double skip_before = -1e300;
};
struct ObserveRunSummary {
  std::vector<Observations> outputs;  // per observer, in build order
  std::vector<std::string> names;
  std::vector<std::int64_t> frames_used;  // per observer
  std::vector<std::string> warnings;      // e.g. "passes: snapshots 0.1 s apart, coarser than 0.1 s"
  double seconds = 0.0;                   // wall seconds observing (reading excluded)
};
// Feeds the store's snapshot frames to the observers, each at its sampling interval (a frame
// is used when at least `interval` after the last one used, within 1e-9 s; the last frame is
// given to every observer), and finishes them. RunScene does the same inline (the final state
// goes to every observer).
ObserveRunSummary ObserveStore(const StoreReader& reader, std::vector<std::unique_ptr<Observer>>& observers,
                               const ObserveRunOptions& options = {});

// ---- `tumbler observe RUN.h5`: observe a stored run ------------------------------------------

struct ObserveFileOptions {
  std::filesystem::path input;  // RUN.h5 (a `tumbler sim` run or a `tumbler import liggghts` one)
  // Empty: the observation tables are added to the input itself, atomically (a copy
  // "<input>.partial" gets them and is renamed over the input; refused if that name exists).
  // Else: a new file with the input's /meta and the tables only (no snapshots).
  std::filesystem::path output;
  // What to observe; absent: the [observe] of the scene stored in /meta source.
  std::optional<ObserverRequest> request;
  // The tumbler; absent: the /meta tumbler keys (InputError when neither).
  std::optional<TumblerKeys> keys;
  int tracer_id = -2;           // -2: /meta tracer_ids (else tracer_id, else the first frame's
                                // species-2 beads); >= 0: that bead alone; -1: none
  double skip_before = -1e300;  // s since rotation start: earlier frames are not observed
  std::string author;           // /h5md/author of a new output file; "" = core DefaultAuthor()
  bool IsValid(std::string* why) const;
};

struct ObserveFileSummary {
  std::filesystem::path output;                             // the file written
  std::vector<std::string> observers;                       // built, in order
  std::vector<std::string> unavailable;                     // requested but not in this build
  std::vector<std::pair<std::string, std::size_t>> tables;  // written: name, rows
  std::vector<std::int64_t> frames_used;                    // per observer
  std::size_t frames = 0;                                   // snapshot frames in the input
  std::vector<std::string> warnings, notes;
  double seconds = 0.0;  // wall seconds observing
};

// Reads the run, builds the observers, feeds them the snapshots (ObserveStore) and writes the
// tables (see ObserveFileOptions::output). Throws InputError (one line naming the file and
// what was expected) for an unreadable file, a file without snapshots, a missing tumbler,
// nothing to observe; nothing is written then.
ObserveFileSummary ObserveFile(const ObserveFileOptions& options);

}  // namespace tumbler::sim
