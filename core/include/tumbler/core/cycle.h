#pragma once
// The cycle of a surface particle (paper Sec. II and appendix A): a stay in solid-body rotation
// (tau) plus one passage through the flowing layer (tau_fl). Between two sightings of a tracer
// at the wall, dt = t2 - t1, it went round n = dt / cycle times.
//
// Model: cycle(z) = tau_geom(z) + offset, with tau_geom(z) = T (tau/T)(r(z), h) from geometry
// (core/geometry.h TauOverT; T/2 at every z for f = 50 %) and one offset for the whole run (the
// stay's excess over geometry plus tau_fl; Table II at f = 50 %: 0.10 T at 3 rpm with
// tau/T = 0.537, tau_fl/T = 0.066, and 0.215 T at 30 rpm with 0.586 and 0.129). For f = 50 % the
// cycle is the same at every z.
//
// FitCycleOffset estimates the offset from the intervals themselves: they cluster at integer
// multiples of the cycle. Over a grid of offsets in [min_offset, max_offset] (in T) it counts the
// fraction of the pairs (those with 1/2 < dt / cycle <= max_passes + 1/2) whose dt / cycle lies within
// `window` of an integer; the middle of the widest plateau of the best fraction is refined by
// weighted least squares on the assigned integers (weights 1/n: the variance of dt grows with
// the n cycles it spans), offset = sum_i (dt_i - n_i tau_i) / sum_i n_i, reassigning n and
// repeating `refine_iterations` times. The range must exclude half the cycle (every interval is
// also a multiple of cycle / 2): the default [-0.1, 0.4] T allows cycles of 0.4 T to 0.9 T at
// f = 50 % and never two cycles that differ by a factor of 2.
#include <span>
#include <string>

#include "tumbler/core/geometry.h"
#include "tumbler/core/observations.h"

namespace tumbler::core {

struct CycleFitOptions {
  double min_offset = -0.1;   // search range of the offset, in T
  double max_offset = 0.4;    // in T (> min_offset)
  double step = 0.0005;       // grid step, in T (> 0)
  double window = 0.25;       // |dt / cycle - n| <= window: n is determined (paper-independent choice)
  int max_passes = 6;         // intervals of more cycles than this (+1/2) do not vote
  int min_pairs = 5;          // fewer voting intervals: no estimate (ok = false)
  int refine_iterations = 3;  // least-squares passes after the grid search
  bool IsValid(std::string* why) const;
};

struct CycleFit {
  bool ok = false;        // false: too few intervals (see note)
  double offset = 0.0;    // s: cycle(z) = tau_geom(z) + offset
  double fraction = 0.0;  // of the voting intervals within `window` of an integer >= 1 at `offset`
  int pairs = 0;          // voting intervals at `offset`
  int matched = 0;        // of which within the window (n >= 1)
  std::string note;       // why not ok, else ""
};

// dt[i]: interval between two sightings (s); tau_geom[i]: the geometric stay at those sightings
// (s, e.g. the mean of tau_geom at the two z); period: T (s). Spans of equal length. Throws
// InputError if !options.IsValid, the spans differ in length or period <= 0.
CycleFit FitCycleOffset(std::span<const double> dt, std::span<const double> tau_geom, double period,
                        const CycleFitOptions& options = {});

// The fraction of the intervals with 1/2 < dt / (tau_geom + offset) <= max_passes + 1/2 whose
// dt / cycle lies within `window` of an integer (how well n is determined at that offset);
// *pairs gets the number of such intervals (may be null). NaN when there are none.
double IntegerFraction(std::span<const double> dt, std::span<const double> tau_geom, double offset, double window,
                       int max_passes, int* pairs = nullptr);

// The offset of a matched run from its residence table (core/observations.h `residence`: one row
// per cycle of its tracer, tau_over_T, tau_fl_over_T, z in m): the mean over the cycles of
// (tau + tau_fl)/T - (tau/T)_geom(z) in the run's tumbler at free-surface level `level`, in T.
// Rows with a non-finite value are skipped.
struct ResidenceCycle {
  bool ok = false;  // at least one complete cycle
  int cycles = 0;
  double offset_over_T = 0.0;  // mean offset, in T
  double se_over_T = 0.0;      // its standard error, in T (NaN for one cycle)
  double cycle_over_T = 0.0;   // mean (tau + tau_fl)/T
  std::string note;            // why not ok
};
ResidenceCycle CycleFromResidence(const ObservationTable& residence, const Tumbler& tumbler, double level);

}  // namespace tumbler::core
