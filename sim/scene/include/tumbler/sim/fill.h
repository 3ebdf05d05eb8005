#pragma once
// From a Scene to the engine (model.h / state.h): the Model with only the effects the scene
// calls for, the initial particles, filling and settling of a tumbler bed, the band.
//
// Filling a tumbler scene: N = round(f phi V_tumbler / V_bead) beads (f = fill, phi = packing
// fraction, default 0.6), inserted without overlaps on a loose cubic lattice inside the
// tumbler (spacing >= 1.02 d, chosen as loose as the count allows, up to 1.15 d; an FCC
// lattice when a cubic one cannot hold them), lowest lattice sites first, each jittered by a
// seeded random offset that keeps every gap open. A tracer, if asked, takes the site nearest
// (0, y_mid, 0) of the bed; several tracers ([particles] tracers = N) take the lowest sites (at
// the wall) of N slices spread along z; the lattice sites they would overlap are skipped. The bed then
// settles under gravity, without rotation, until the kinetic energy per moving particle is
// below m v_s^2 / 2 (v_s = [fill] settle_speed, m = the bead mass), after at least the
// free-fall time of the lattice height, or until [fill] settle_max_time.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tumbler/core/species.h"
#include "tumbler/sim/model.h"
#include "tumbler/sim/scene.h"
#include "tumbler/sim/state.h"

namespace tumbler::sim {

struct BuiltScene {
  Model model;                   // omega = 0 for tumbler scenes until rotation starts (settling)
  double rotation_omega = 0.0;   // rad/s, set into model.omega when rotation starts
  std::vector<double> x0;        // (n x 3), m, initial positions in particle-id order
  std::vector<double> v0;        // (n x 3), m/s
  std::vector<double> w0;        // (n x 3), rad/s
  int n_bed = 0;                 // moving beads (tracers included)
  int n_tracers = 0;             // tracer beads among them (the last ids of the bed)
  int tracer_id = -1;            // particle id of the (first) tracer, -1 if none
  std::vector<int> tracer_ids;   // particle ids of all tracers ([particles] tracers), in id order
  int n_wall_particles = 0;      // fixed rough-wall particles
  double lattice_spacing = 0.0;  // m, insertion lattice spacing (tumbler scenes)
  double fall_height = 0.0;      // m, height of the inserted lattice column (tumbler scenes)
  // What this scene switched on (the run's /meta effects, besides the engine's own list):
  // "tumbler:sphere", "smooth_wall" | "rough_wall", "rotation", "band", "tracer",
  // "tangential_history", "settling", ...
  std::vector<std::string> effects;
};

// Builds the model and initial particles. Throws InputError for what the scene allows but
// the engine cannot run (e.g. two curved walls turning at different rpm), and whatever
// ValidateModel refuses. `threads` >= 1. `bead_count` (tumbler scenes): the number of bed beads
// (tracer not included) instead of BedParticleCount(scene) (SettleToFill's correction).
BuiltScene BuildScene(const Scene& scene, int threads, std::optional<std::size_t> bead_count = {});

// Lattice sites for `count` beads of diameter d inside `shape` (centred at the origin, axis z),
// at least `margin` (m, from the bead centre) inside the wall, lowest first (see the top of
// this file). `jitter_seed` seeds the jitter. Throws InputError if the tumbler cannot hold
// them. Returns (count) positions; *spacing gets the lattice spacing used.
std::vector<Eigen::Vector3d> LatticeSites(const TumblerGeometry& shape, double d, double margin, std::size_t count,
                                          std::uint64_t jitter_seed, double* spacing);

struct SettleSummary {
  std::int64_t steps = 0;
  double time = 0.0;                  // s simulated
  double kinetic_per_particle = 0.0;  // J, at the end
  double threshold = 0.0;             // J per particle
  bool converged = false;             // false: stopped at settle_max_time
  double level = 0.0;                 // measured free-surface level above the axis, m
  double predicted_level = 0.0;       // core geometry's h for the fill fraction, m
};

// Settles `state` under gravity (model.omega must be 0). `progress(time, max_time)` is called
// about every 0.01 s simulated (may be empty).
SettleSummary Settle(const Scene& scene, const BuiltScene& built, State& state,
                     const std::function<void(double, double)>& progress);

// The tops of a settled bed, m: over the central region |x|, |z| < r/3 (r: tumbler radius at
// z = 0), in columns of 2d x 2d, the highest bead centre + d/2 of each column; the median over
// the columns. It overstates the free surface by about a bead radius (the highest bead of a
// column stands above the mean surface); MeasureBedLevel is the level the fill fraction means.
double MeasureLevel(const State& state, int n_moving, const TumblerGeometry& shape, double d);

// The free-surface level of a settled bed as the paper's fill fraction means it (the volume
// under the free surface), m: in the central column |x|, |z| < a (a = r/3), the bed's solid
// volume above a plane y_ref below the surface is spread at the bulk packing of the 3 d slab
// under y_ref (both from exact sphere-cap volumes of the beads whose centres lie in the
// column): level = y_ref + V_above / (phi_bulk (2a)^2). The result is the mean over eight
// planes y_ref = guess - 1.5 d - k d/8 (a layered bed's partial layer at y_ref averages out),
// done twice, the second time around the first result. The slab stays 1.5 d above the wall;
// where that leaves it thinner than d (a low fill in a small tumbler), the column narrows
// (a = r/4.5, r/6, r/9, while a >= 1.5 d), its corners then standing over deeper wall.
struct BedLevel {
  double level = 0.0;        // m above the axis (NaN if the bed is too shallow to measure)
  double packing = 0.0;      // phi_bulk of the slab
  double column_half = 0.0;  // a, m: the central column used
  double tops = 0.0;         // MeasureLevel's bead tops, m, for comparison
  int beads = 0;             // beads in the column
};
BedLevel MeasureBedLevel(const State& state, int n_moving, const TumblerGeometry& shape, double d, double guess);

// What the fill became: the level the fill fraction predicts against the one measured.
struct FillMatch {
  double requested_fill = 0.0;    // [tumbler] fill
  double achieved_fill = 0.0;     // FilledVolume(measured level) / Volume
  double predicted_level = 0.0;   // m, core geometry's h for the requested fill
  double level = 0.0;             // m, MeasureBedLevel of the final settled bed
  double tops = 0.0;              // m, the bead tops (MeasureLevel), for comparison
  double packing = 0.0;           // bulk packing fraction of the settled bed
  std::size_t initial_beads = 0;  // BedParticleCount (packing_fraction)
  std::size_t beads = 0;          // bed beads of the final fill (tracer not included)
  int settles = 0;                // settles done
  bool corrected = false;         // [fill] match_level was on
  bool within_tolerance = false;  // |achieved - requested| <= [fill] fill_tolerance
};

// The settled bed of a tumbler scene: builds, settles and, with [fill] match_level, refills
// with N' = N V(h_predicted) / V(h_measured) beads and settles again until the achieved fill is
// within [fill] fill_tolerance (or max_settles). `progress(state, time, max_time, settle)`: as
// for Settle, with the state being settled and the settle's number (1, 2, ...).
struct FilledBed {
  BuiltScene built;
  State state;
  SettleSummary settle;  // of the last settle
  FillMatch fill;
};
FilledBed SettleToFill(const Scene& scene, int threads,
                       const std::function<void(const State&, double, double, int)>& progress);

// Marks beads (not the tracer) with z1 < z < z2 as kSpeciesLight in model.species; returns the
// count.
int AssignBand(Model& model, const State& state, double z1, double z2);

}  // namespace tumbler::sim
