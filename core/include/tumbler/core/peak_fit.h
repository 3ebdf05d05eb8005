#pragma once
// Gaussian peak fitter (Ceres Levenberg–Marquardt), shared by the experiment side (band profile
// in an image, tracer sub-pixel position) and the simulation side (band observer).
//
//   y(x) = baseline(x) + sum_k A_k exp(-(x - mu_k)^2 / (2 sigma_k^2))
//
//   baseline  none:        0
//             constant:    c
//             linear:      c0 + c1 x
//             exponential: scale exp(-rate x)
//
// Packed parameter order (also the order of PeakFitOptions::start and of the covariance):
//   baseline parameters in the order above, then amplitude, center, sigma of each peak.
//
// Inside, x and y are centred and scaled to O(1) before the solve (so x = 1e6 + small offsets
// and y offsets of 1e6 stay well conditioned), sigma is solved for as log(sigma) (kept > 0),
// and Ceres' Jacobi scaling is on. Standard errors come from ceres::Covariance at the solution,
// scaled by the residual variance RSS/(n - p) as NIST StRD does.
//
// Failure tiers (STYLE.md): bad input (size mismatch, NaN/inf, fewer points than parameters,
// invalid options) throws tumbler::InputError; numerical trouble (no convergence, singular
// covariance) is reported in the result; nothing returns NaN parameters.
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace tumbler::core {

enum class Baseline { kNone, kConstant, kLinear, kExponential };
enum class RobustLoss { kNone, kHuber, kCauchy };
enum class Derivatives { kAnalytic, kAutomatic };

// Number of baseline parameters: 0, 1, 2, 2.
int BaselineParameterCount(Baseline b);
// "none" | "constant" | "linear" | "exponential".
const char* BaselineName(Baseline b);
// Parses a baseline name; false if unknown.
bool ParseBaseline(std::string_view name, Baseline* out);
// Names of the baseline parameters as in the JSON contract: {}, {"c"}, {"c0","c1"},
// {"scale","rate"}.
std::vector<std::string> BaselineParameterNames(Baseline b);

struct PeakFitOptions {
  int num_peaks = 1;                                 // K >= 1 Gaussian peaks
  Baseline baseline = Baseline::kConstant;           // baseline model
  Derivatives derivatives = Derivatives::kAnalytic;  // hand-written or Ceres autodiff Jacobian
  RobustLoss loss = RobustLoss::kNone;               // optional robust loss for outliers
  // Scale of the robust loss, in units of y (residual size beyond which a point counts as an
  // outlier). 0 = automatic: 2 x the noise level estimated from successive differences.
  double loss_scale = 0.0;
  // Start values (packed order above). Empty = automatic start from the data.
  std::vector<double> start;
  int max_iterations = 500;            // per start
  double function_tolerance = 1e-15;   // Ceres relative cost change
  double gradient_tolerance = 1e-15;   // Ceres max-norm of the scaled gradient
  double parameter_tolerance = 1e-13;  // Ceres relative step size
  // Extra starts tried when a solve does not converge or its residual variance exceeds
  // `poor_fit_ratio` x the noise variance estimated from the data (0 = never multi-start).
  int max_extra_starts = 6;
  double poor_fit_ratio = 1.5;
  // Half width (points) of the moving-average smoothing used by the automatic start.
  // 0 = automatic (about n/100, at least 1).
  int smoothing_half_width = 0;
  bool compute_covariance = true;  // standard errors from ceres::Covariance

  int NumParameters() const { return BaselineParameterCount(baseline) + 3 * num_peaks; }
  // False (with a reason naming the field) if an option is out of range.
  bool IsValid(std::string* why) const;
};

struct GaussianPeak {
  double amplitude = 0.0;  // A, units of y
  double center = 0.0;     // mu, units of x
  double sigma = 0.0;      // > 0, units of x
};

enum class FitTermination {
  kConverged,      // Ceres reported convergence
  kNoConvergence,  // iteration limit reached; parameters are the last (finite) iterate
  kFailure,        // the solver failed (non-finite cost, ...); parameters are the start
};

struct PeakFitResult {
  bool converged = false;
  FitTermination termination = FitTermination::kFailure;
  std::string message;             // Ceres' termination message of the chosen solve
  int iterations = 0;              // iterations of the chosen solve
  int starts_tried = 0;            // number of starts solved (1 + extra starts)
  int num_points = 0;              // n
  int num_parameters = 0;          // p
  double rss = 0.0;                // sum_i w_i (y_i - f(x_i))^2, units of y^2 (not robustified)
  double residual_variance = 0.0;  // rss / (n - p); 0 when n == p
  Baseline baseline_kind = Baseline::kConstant;
  std::vector<double> baseline;         // baseline parameters (names: BaselineParameterNames)
  std::vector<double> baseline_err;     // their standard errors
  std::vector<GaussianPeak> peaks;      // sorted by center
  std::vector<GaussianPeak> peak_errs;  // standard errors of each field
  std::vector<double> parameters;       // packed (p)
  std::vector<double> start_used;       // packed start of the chosen solve (p)
  // Standard errors are valid only when covariance_ok; otherwise they are +inf (undetermined,
  // e.g. a flat profile, n == p, or a rank-deficient Jacobian) and covariance_message says why.
  bool covariance_ok = false;
  std::string covariance_message;
  Eigen::MatrixXd covariance;  // (p x p), packed order, scaled by residual_variance

  // Model value at x with the fitted parameters.
  double Evaluate(double x) const;
  // One line: "FitPeaks: converged, K=2 exponential, rss=..., iterations=..., starts=...".
  std::string BriefReport() const;
};

// Fits the model to (x, y) with optional non-negative weights w (residual i is
// sqrt(w_i) (y_i - f(x_i))). x need not be sorted. Throws InputError on bad input.
PeakFitResult FitPeaks(std::span<const double> x, std::span<const double> y, const PeakFitOptions& options,
                       std::span<const double> weights = {});

// The automatic start (packed order) the fitter would use for this data: baseline from the
// ends of the profile, peaks by smoothing, peak stripping, a log-parabola through the top of
// each peak and its half-maximum width. Throws InputError on bad input.
std::vector<double> AutomaticPeakStart(std::span<const double> x, std::span<const double> y,
                                       const PeakFitOptions& options);

// The model at x for packed parameters (original units).
double EvaluatePeakModel(Baseline baseline, int num_peaks, std::span<const double> params, double x);

// For tests: largest |analytic - automatic| entry of the residual Jacobian (w.r.t. the internal,
// normalised parameters) over the given x and packed parameters, relative to max(1, |entry|).
double MaxJacobianMismatch(Baseline baseline, int num_peaks, std::span<const double> params, std::span<const double> x);

}  // namespace tumbler::core
