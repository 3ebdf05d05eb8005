#pragma once
// From a design's runs to fitted material parameters (no DEM here: the runs' numbers in, the
// estimate out, so the statistics are tested on their own).
//
// Each observable o (a drift bin, the band centre at one rotation count, the repose angle) has
// the experiment's value y_o and standard error s_o, and one simulated value per design run.
// A quadratic surface yhat_o(theta) is fitted to the runs (surrogate.h); its residual scatter is
// the run-to-run noise r_o, pooled over the observables of one family in units of the runs' own
// standard errors (r_o = R_family x se_o: the drift bins share one ratio). The misfit is
//   chi2(theta) = sum_o (yhat_o(theta) - y_o)^2 / (max(s_o, r_o)^2 + var yhat_o(theta)),
// i.e. the experiment is taken to be at least as noisy as one run of the matched simulation
// (its own standard error can understate that: bins of correlated passes, a fitted band centre),
// plus the surrogate's own uncertainty. The fit is the minimum of chi2 over the ranges (a grid,
// refined by a parabola); each parameter's interval is where its profile (chi2 minimised over
// the other parameters) stays within q S^2 of the minimum, q the chi-square(1) quantile of the
// confidence level (3.84 at 95 %) and S^2 = max(1, chi2_min / dof) the PDG scale factor, widened
// to hold the parametric bootstrap's interval (EstimateOptions::bootstrap: the surfaces' own
// noise, which the profile alone does not carry). A parameter whose interval covers 90 % of its
// range or more is not identifiable from these observables: it gets no value. Correlations come from the Hessian of
// chi2 at the minimum (covariance 2 S^2 H^-1); a direction of the Hessian along which chi2 rises by less than q S^2
// across the whole box is reported as flat.
#include <string>
#include <vector>

#include "tumbler/material/surrogate.h"
#include "tumbler/material/vary.h"

namespace tumbler::material {

struct ObservableRuns {
  std::string key;     // e.g. "drift 0.10..0.21", "band 2 rot", "repose"
  std::string family;  // "drift" | "band" | "repose"
  std::string unit;    // "d" | "m" | "deg"
  double experiment = 0.0, experiment_se = 0.0;
  std::vector<double> simulated;     // one per design point
  std::vector<double> simulated_se;  // its own standard error per run (used when the surface has no dof)
};

struct EstimateOptions {
  double confidence = 0.95;  // of the intervals, in (0, 1)
  int grid = 0;              // grid points per parameter; 0 = 401 (one parameter), 201 (two), 41 (three)
  // Parametric bootstrap replicas (0 = off: the intervals are the profile's). Each replica draws
  // the experiment's values from N(y_o, u_o^2) and each surface's coefficients from their
  // least-squares covariance, and finds the minimum again; the interval is the central
  // `confidence` fraction of the replicas' minima, widened to hold the profile interval. This
  // carries the surfaces' own noise (a slope the runs' scatter put there) into the intervals,
  // which the profile alone does not.
  int bootstrap = 400;
  unsigned seed = 1;  // of the replicas
};

struct ParameterEstimate {
  std::string key;
  double lo = 0.0, hi = 0.0;                      // the range varied
  bool identifiable = false;                      // false: the interval spans the whole range (value NaN)
  double value = 0.0;                             // the fit (NaN when not identifiable)
  double interval_lo = 0.0, interval_hi = 0.0;    // the reported interval (bootstrap and profile)
  double profile_lo = 0.0, profile_hi = 0.0;      // the chi2 profile's interval alone
  double bootstrap_lo = 0.0, bootstrap_hi = 0.0;  // the replicas' central interval (NaN: no bootstrap)
  bool clipped_lo = false, clipped_hi = false;    // the interval reaches that end of the range
  double standard_error = 0.0;                    // from the Hessian (NaN when it is not positive definite)
  std::string note;
};

struct ObservableEstimate {
  std::string key, family, unit;
  double experiment = 0.0, experiment_se = 0.0;
  double noise_sd = 0.0;     // run-to-run noise: R_family x the runs' se (NaN: no dof: the runs' own se)
  double uncertainty = 0.0;  // max(experiment_se, noise): what the misfit divides by (besides the surface)
  double fitted = 0.0;       // the surface at the fit
  double pull = 0.0;         // (fitted - experiment) / sqrt(uncertainty^2 + var fitted)
  double sensitivity = 0.0;  // range of the surface over the design / uncertainty: how much it can tell
};

struct Landscape {           // chi2 on a grid of the first one or two parameters (the others at the fit)
  std::vector<double> x, y;  // y empty for one parameter
  std::vector<double> chi2;  // y-major (x.size() per row)
};

struct Estimate {
  bool ok = false;
  double confidence = 0.95;  // of the intervals
  std::string failure;       // why not ok
  std::vector<ParameterEstimate> parameters;
  std::vector<std::vector<double>> correlation;  // k x k (NaN entries when H is not positive definite)
  std::vector<std::string> flat_directions;      // e.g. "0.71 friction + 0.70 restitution"
  std::vector<ObservableEstimate> observables;
  double chi2_min = 0.0;
  int dof = 0;             // observables - parameters
  double scale2 = 1.0;     // S^2
  double threshold = 0.0;  // q S^2
  Landscape landscape;
};

Estimate EstimateParameters(const std::vector<VaryRange>& ranges, const std::vector<std::vector<double>>& points,
                            const std::vector<ObservableRuns>& observables, const EstimateOptions& options = {});

}  // namespace tumbler::material
