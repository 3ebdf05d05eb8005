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
// f = 50 % and never two cycles that differ by a factor of 2. A longer cycle (a small tumbler
// at f = 30 %: ~1 T on the material-fit scene) is found by the half-cycle guard (min_odd_share).
#include <optional>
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
  // Half-cycle guard: when fewer than this share of the matched intervals are an odd number of
  // cycles, the estimate is taken for half the cycle (at the cycle the single cycles, n = 1, are
  // the commonest; at half of it only split sightings are odd) and the search is made again for
  // 1.5 ... 2.5 times that cycle, beyond max_offset if need be (CycleFit::doubled). 0: off.
  double min_odd_share = 0.25;
  bool IsValid(std::string* why) const;
};

struct CycleFit {
  bool ok = false;         // false: too few intervals (see note)
  double offset = 0.0;     // s: cycle(z) = tau_geom(z) + offset
  double fraction = 0.0;   // of the voting intervals within `window` of an integer >= 1 at `offset`
  int pairs = 0;           // voting intervals at `offset`
  int matched = 0;         // of which within the window (n >= 1)
  double odd_share = 0.0;  // of the matched, those of an odd number of cycles
  bool doubled = false;    // the half-cycle guard fired: the offset lies beyond the range (note says)
  std::string note;        // why not ok, or what the half-cycle guard did; else ""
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

// The wall cycle measured from a passes table, the same way on both sides (the columns `tumbler
// track` and the simulation's passes observer share: z, dz, t_first, t_second, id). Every
// interval from `from` (s) on is counted in cycles as the tracker counts them, n = round(dt /
// cycle), with the cycle fitted to these intervals (FitCycleOffset, its half-cycle guard
// included), and not by the table's own n_passes: the simulation's observer has split stays
// (a bead's brief excursion from solid-body rotation cuts one stay in two, n = 0 here) and a
// tracker may have been given another cycle. Over the single cycles (n = 1: a bead at the wall in
// two successive cycles) the excess over the geometric stay at its two z, x = dt/T - (tau/T(z) +
// tau/T(z + dz))/2, is averaged (offset_over_T), and the cycle at the equator is (tau/T)_geom(0)
// + offset. With `count_offset_over_T` the intervals are counted with that cycle offset instead of
// their own fit (a comparison counts both sides with the experiment's cycle: the same rule on
// both, and a simulation whose own fit would lock onto half its cycle is counted right). The
// standard error is clustered by bead (column id; successive cycles of one bead
// are correlated): se^2 = G/(G-1) sum_g (sum_{i in g} (x_i - mean))^2 / N^2 over G beads and N
// intervals; without an id column every interval is its own cluster. The cycle carries what the
// bed's flow does between stays (on the material-fit scene it moves by ~0.1 T when the restitution
// goes from 0.4 to 0.95), which the drift and the repose angle do not. Rows with a non-finite
// value, |z| >= W or no geometric stay are skipped.
struct WallCycle {
  bool ok = false;     // at least min_intervals intervals of at least 2 beads
  int candidates = 0;  // intervals from `from` on, before counting (0: nothing to measure)
  int intervals = 0;   // N: of which single cycles
  int beads = 0;       // G
  double offset_over_T = 0.0;
  double cycle_equator_over_T = 0.0;
  double se_over_T = 0.0;            // of both (the equator's stay is geometry)
  double count_offset_over_T = 0.0;  // the cycle offset the intervals were counted with
  bool count_given = false;          // ... given by the caller (else fitted to these intervals)
  std::string note;                  // why not ok
};
WallCycle WallCycleFromPasses(const ObservationTable& passes, const Tumbler& tumbler, double level, double period,
                              double from, std::optional<double> count_offset_over_T = std::nullopt,
                              int min_intervals = 5);

}  // namespace tumbler::core
