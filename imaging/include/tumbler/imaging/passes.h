#pragma once
// Sightings -> passes (paper Sec. IV B): between two consecutive sightings of the tracer at the
// wall it went round n cycles, one pass through the flowing layer each. A cycle is a stay in
// solid-body rotation plus the passage through the flowing layer, tau + tau_fl (core/cycle.h):
//     cycle(z) = tau_geom(z) + offset,   tau_geom(z) = T (tau/T)(r(z), h)   (core/geometry.h),
//     n = round((t2 - t1) / cycle),      cycle = (cycle(z1) + cycle(z2)) / 2,
// and a pair within max_passes passes gives the axial drift per pass dz = (z2 - z1) / n at z1.
// The offset comes from (ComputePassesOptions::cycle):
//   - kEstimate (default): the intervals themselves, which cluster at multiples of the cycle
//     (core::FitCycleOffset); too few intervals: the geometric stay alone, with a note;
//   - kGiven: a value the caller knows (`tumbler track --cycle S`, or a matched simulation's
//     residence table, `--cycle-from RUN.h5`);
//   - kGeometry: offset 0, tau_geom alone (neglects tau_fl and the stay's excess over geometry;
//     Table II: 2 true passes are then counted as 3 at 30 rpm).
// How well n is determined: the fraction of the pairs whose (t2 - t1) / cycle lies within 0.25
// of an integer (PassesSummary::integer_fraction).
#include <cstdint>
#include <string>
#include <vector>

#include "tumbler/core/cycle.h"
#include "tumbler/core/observations.h"
#include "tumbler/imaging/sightings.h"

namespace tumbler::imaging {

enum class CycleSource {
  kEstimate,  // fitted to the sighting intervals (core::FitCycleOffset)
  kGiven,     // ComputePassesOptions::cycle_offset, from the caller (an option, a matched simulation)
  kGeometry,  // offset 0: the geometric stay tau_geom(z) alone
};
const char* ToString(CycleSource source);  // "estimate" | "given" | "geometry"

struct ComputePassesOptions {
  double rpm = 0.0;            // tumbler speed, rev/min (> 0)
  double diameter = 0.0;       // sphere inner diameter D, m (> 0)
  double fill = 0.0;           // fill fraction by volume, (0, 1)
  int max_passes = 6;          // pairs with 1 <= n <= max_passes are kept (paper: 6)
  std::int64_t tracer_id = 0;  // the `id` column
  CycleSource cycle = CycleSource::kEstimate;
  double cycle_offset = 0.0;        // s, cycle(z) - tau_geom(z); used with kGiven
  std::string cycle_origin;         // where a given offset came from (recorded, e.g. "--cycle 1.31 s")
  core::CycleFitOptions cycle_fit;  // for kEstimate (its max_passes is set to max_passes)
  double window = 0.25;             // |dt / cycle - n| within this: n determined (integer_fraction)
  bool IsValid(std::string* why) const;
};

struct Pass {
  double z = 0.0;   // m, at the first sighting
  double dz = 0.0;  // m per pass
  int n_passes = 0;
  double t_first = 0.0;   // s
  double t_second = 0.0;  // s
  double cycles = 0.0;    // (t2 - t1) / cycle before rounding (how well n is determined)
  std::int64_t id = 0;
};

struct PassesSummary {
  std::vector<Pass> passes;
  double level = 0.0;   // free-surface level h, m
  double period = 0.0;  // T, s
  int pairs = 0;        // consecutive pairs of wall-mapped sightings considered
  int same_pass = 0;    // pairs with n = 0 (one stay split by a long gap)
  int beyond_max = 0;   // pairs with n > max_passes (dropped)
  // The cycle used: cycle(z) = tau_geom(z) + cycle_offset.
  CycleSource cycle_source = CycleSource::kEstimate;  // kGeometry also when an estimate failed
  std::string cycle_origin;                           // the given offset's origin, or the estimate's note
  double cycle_offset = 0.0;                          // s
  double cycle_equator = 0.0;                         // s, cycle(0) (the cycle at every z for f = 50 %)
  double integer_fraction = 0.0;                      // of the pairs with 1/2 < dt / cycle <= max_passes + 1/2: within
                                                      // `window` of an integer (NaN when there are none)
  int fraction_pairs = 0;                             // those pairs
};

// The geometric stay at z, tau_geom(z) = T (tau/T)(r(z), h) in s, for the sphere, fill and rpm
// of `options` (what cycle_offset is added to). Throws InputError if !options.IsValid.
double GeometricStay(const ComputePassesOptions& options, double z);

// Throws InputError if !options.IsValid. Sightings without a wall point are ignored.
PassesSummary ComputePasses(const std::vector<Sighting>& sightings, const ComputePassesOptions& options);

// The cycle offset fitted to the intervals of several tracers' sightings at once (one tumbler,
// one cycle: each tracer's consecutive wall-mapped pairs vote; core::FitCycleOffset). Count each
// tracer's passes with it: options.cycle = kGiven, options.cycle_offset = fit.offset.
// ComputePasses with kEstimate is this over its one list.
core::CycleFit FitCycleToSightings(const std::vector<const std::vector<Sighting>*>& tracers,
                                   const ComputePassesOptions& options);

// Observation tables (schema of core/observations.h).
ObservationTable PassesTable(const std::vector<Pass>& passes);
ObservationTable DetectionsTable(const std::vector<Detection>& detections);
ObservationTable SightingsTable(const std::vector<Sighting>& sightings);

}  // namespace tumbler::imaging
