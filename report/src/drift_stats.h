#pragma once
// The report's use of the core statistics (tumbler/core/stats.h): the paper's Sec. IV B recipe
// on normalised coordinates. Nothing here re-implements a statistic; it only picks the recipe.
#include <cstddef>
#include <vector>

#include "tumbler/report/compare.h"

namespace tumbler::report::detail {

struct DriftStats {
  std::vector<DriftBin> bins;  // non-empty bins, ascending
  DriftFit fit;
  MasterCurve master;
  DriftPeak peak;
};

// x = z/w, y = dz/d (same length, finite). Bins of width `bin_width` (z/w) with an edge at 0,
// means with options.confidence CIs (Student t), the weighted polynomial fit of degree
// options.fit_degree with sampling weights N/n and its lack-of-fit F-test at
// options.lack_of_fit_alpha, and the master curve from the fit.
DriftStats ComputeDriftStats(const std::vector<double>& x, const std::vector<double>& y, double bin_width,
                             const CompareOptions& options);

struct Summary {
  std::size_t n = 0;
  double mean = 0.0;
  double sd = 0.0;         // sample standard deviation (n - 1); NaN for n < 2
  double std_error = 0.0;  // sd / sqrt(n); NaN for n < 2
};
Summary Summarize(const std::vector<double>& values);

// z with P(|Z| <= z) = confidence for a standard normal Z (1.96 for 0.95).
double TwoSidedNormalQuantile(double confidence);

}  // namespace tumbler::report::detail
