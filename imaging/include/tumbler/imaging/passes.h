#pragma once
// Sightings -> passes (paper Sec. IV B): between two consecutive sightings of the tracer at the
// wall it went through the flowing layer n times. A particle at the wall of the slice at z
// spends tau(z) = (tau/T)(z) T in solid-body rotation per cycle (tau/T = 1/2 + asin(h/r(z))/pi,
// core/geometry.h, neglecting the short time in the flowing layer), so
//     n = round((t2 - t1) / tau),  tau = T (tau/T(z1) + tau/T(z2)) / 2,
// and a pair within max_passes passes gives the axial drift per pass dz = (z2 - z1) / n at z1.
#include <cstdint>
#include <string>
#include <vector>

#include "tumbler/core/observations.h"
#include "tumbler/imaging/sightings.h"

namespace tumbler::imaging {

struct PassOptions {
  double rpm = 0.0;         // tumbler speed, rev/min (> 0)
  double diameter = 0.0;    // sphere inner diameter D, m (> 0)
  double fill = 0.0;        // fill fraction by volume, (0, 1)
  int max_passes = 6;       // pairs with 1 <= n <= max_passes are kept (paper: 6)
  std::int64_t tracer_id = 0;  // the `id` column
  bool IsValid(std::string* why) const;
};

struct Pass {
  double z = 0.0;           // m, at the first sighting
  double dz = 0.0;          // m per pass
  int n_passes = 0;
  double t_first = 0.0;     // s
  double t_second = 0.0;    // s
  double cycles = 0.0;      // (t2 - t1) / tau before rounding (how well n is determined)
  std::int64_t id = 0;
};

struct PassesSummary {
  std::vector<Pass> passes;
  double level = 0.0;             // free-surface level h, m
  double period = 0.0;            // T, s
  int pairs = 0;                  // consecutive pairs of wall-mapped sightings considered
  int same_pass = 0;              // pairs with n = 0 (one stay split by a long gap)
  int beyond_max = 0;             // pairs with n > max_passes (dropped)
};

// Throws InputError if !options.IsValid. Sightings without a wall point are ignored.
PassesSummary ComputePasses(const std::vector<Sighting>& sightings, const PassOptions& options);

// Observation tables (schema of core/observations.h).
ObservationTable PassesTable(const std::vector<Pass>& passes);
ObservationTable DetectionsTable(const std::vector<Detection>& detections);
ObservationTable SightingsTable(const std::vector<Sighting>& sightings);

}  // namespace tumbler::imaging
