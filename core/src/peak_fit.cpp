// Gaussian peak fitter: Ceres Levenberg–Marquardt on normalised data, multi-start, covariance.
#include "tumbler/core/peak_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

#include <Eigen/SVD>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "peak_fit_internal.h"
#include "tumbler/core/error.h"

namespace tumbler::core {

using peak_fit_detail::Normalisation;

int BaselineParameterCount(Baseline b) {
  switch (b) {
    case Baseline::kNone:
      return 0;
    case Baseline::kConstant:
      return 1;
    case Baseline::kLinear:
    case Baseline::kExponential:
      return 2;
  }
  return 0;
}

const char* BaselineName(Baseline b) {
  switch (b) {
    case Baseline::kNone:
      return "none";
    case Baseline::kConstant:
      return "constant";
    case Baseline::kLinear:
      return "linear";
    case Baseline::kExponential:
      return "exponential";
  }
  return "?";
}

bool ParseBaseline(std::string_view name, Baseline* out) {
  for (Baseline b : {Baseline::kNone, Baseline::kConstant, Baseline::kLinear, Baseline::kExponential}) {
    if (name == BaselineName(b)) {
      *out = b;
      return true;
    }
  }
  return false;
}

std::vector<std::string> BaselineParameterNames(Baseline b) {
  switch (b) {
    case Baseline::kNone:
      return {};
    case Baseline::kConstant:
      return {"c"};
    case Baseline::kLinear:
      return {"c0", "c1"};
    case Baseline::kExponential:
      return {"scale", "rate"};
  }
  return {};
}

bool PeakFitOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (num_peaks < 1) return fail(fmt::format("num_peaks: expected >= 1, got {}", num_peaks));
  if (!(loss_scale >= 0) || !std::isfinite(loss_scale))
    return fail(fmt::format("loss_scale: expected a finite number >= 0, got {}", loss_scale));
  if (!start.empty()) {
    if (static_cast<int>(start.size()) != NumParameters())
      return fail(
          fmt::format("start: expected {} values ({} baseline, then amplitude, center, "
                      "sigma per peak), got {}",
                      NumParameters(), BaselineParameterCount(baseline), start.size()));
    for (size_t i = 0; i < start.size(); ++i)
      if (!std::isfinite(start[i])) return fail(fmt::format("start: value {} is not finite", i + 1));
    const int o = BaselineParameterCount(baseline);
    for (int k = 0; k < num_peaks; ++k)
      if (!(start[o + 3 * k + 2] > 0))
        return fail(fmt::format("start: sigma of peak {} must be > 0, got {}", k + 1, start[o + 3 * k + 2]));
  }
  if (max_iterations < 1) return fail(fmt::format("max_iterations: expected >= 1, got {}", max_iterations));
  if (!(function_tolerance > 0) || !(gradient_tolerance > 0) || !(parameter_tolerance > 0))
    return fail("function_tolerance, gradient_tolerance, parameter_tolerance: expected > 0");
  if (max_extra_starts < 0) return fail(fmt::format("max_extra_starts: expected >= 0, got {}", max_extra_starts));
  if (!(poor_fit_ratio >= 1)) return fail(fmt::format("poor_fit_ratio: expected >= 1, got {}", poor_fit_ratio));
  if (smoothing_half_width < 0)
    return fail(fmt::format("smoothing_half_width: expected >= 0, got {}", smoothing_half_width));
  return true;
}

double EvaluatePeakModel(Baseline baseline, int num_peaks, std::span<const double> p, double x) {
  double f = 0.0;
  int o = 0;
  switch (baseline) {
    case Baseline::kNone:
      break;
    case Baseline::kConstant:
      f = p[0];
      o = 1;
      break;
    case Baseline::kLinear:
      f = p[0] + p[1] * x;
      o = 2;
      break;
    case Baseline::kExponential:
      f = p[0] * std::exp(-p[1] * x);
      o = 2;
      break;
  }
  for (int k = 0; k < num_peaks; ++k) {
    const double u = (x - p[o + 3 * k + 1]) / p[o + 3 * k + 2];
    f += p[o + 3 * k] * std::exp(-0.5 * u * u);
  }
  return f;
}

double PeakFitResult::Evaluate(double x) const {
  return EvaluatePeakModel(baseline_kind, static_cast<int>(peaks.size()), parameters, x);
}

std::string PeakFitResult::BriefReport() const {
  const char* kind = termination == FitTermination::kConverged       ? "converged"
                     : termination == FitTermination::kNoConvergence ? "NOT converged"
                                                                     : "FAILED";
  return fmt::format(
      "FitPeaks: {}, K={} {} baseline, n={}, p={}, rss={:.10g}, iterations={}, "
      "starts={}, errors {} ({})",
      kind, peaks.size(), BaselineName(baseline_kind), num_points, num_parameters, rss, iterations, starts_tried,
      covariance_ok ? "ok" : "undetermined", covariance_ok ? message : covariance_message);
}

namespace {

// Model in internal (normalised) parameters, shared by autodiff and the derivative check.
template <typename T>
T ModelInternal(Baseline baseline, int num_peaks, const T* t, double x) {
  using std::exp;
  T f = T(0.0);
  int o = 0;
  switch (baseline) {
    case Baseline::kNone:
      break;
    case Baseline::kConstant:
      f = t[0];
      o = 1;
      break;
    case Baseline::kLinear:
      f = t[0] + t[1] * x;
      o = 2;
      break;
    case Baseline::kExponential:
      f = t[0] * exp(-t[1] * x);
      o = 2;
      break;
  }
  for (int k = 0; k < num_peaks; ++k) {
    const T u = (x - t[o + 3 * k + 1]) * exp(-t[o + 3 * k + 2]);
    f += t[o + 3 * k] * exp(T(-0.5) * u * u);
  }
  return f;
}

struct AutoResidual {
  Baseline baseline;
  int num_peaks;
  double x, y, sw;  // normalised x, y; sqrt(weight)
  template <typename T>
  bool operator()(T const* const* params, T* residual) const {
    residual[0] = T(sw) * (T(y) - ModelInternal(baseline, num_peaks, params[0], x));
    return true;
  }
};

// Hand-written Jacobian of one residual sqrt(w) (y' - f'(x'; theta)).
class AnalyticResidual final : public ceres::CostFunction {
 public:
  AnalyticResidual(Baseline baseline, int num_peaks, double x, double y, double sw)
      : baseline_(baseline), num_peaks_(num_peaks), x_(x), y_(y), sw_(sw) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(BaselineParameterCount(baseline) + 3 * num_peaks);
  }
  bool Evaluate(double const* const* params, double* residual, double** jacobians) const override {
    const double* t = params[0];
    double* J = (jacobians && jacobians[0]) ? jacobians[0] : nullptr;
    double f = 0.0;
    int o = 0;
    switch (baseline_) {
      case Baseline::kNone:
        break;
      case Baseline::kConstant:
        f = t[0];
        if (J) J[0] = -sw_;
        o = 1;
        break;
      case Baseline::kLinear:
        f = t[0] + t[1] * x_;
        if (J) {
          J[0] = -sw_;
          J[1] = -sw_ * x_;
        }
        o = 2;
        break;
      case Baseline::kExponential: {
        const double e = std::exp(-t[1] * x_);
        f = t[0] * e;
        if (J) {
          J[0] = -sw_ * e;
          J[1] = sw_ * t[0] * x_ * e;
        }
        o = 2;
        break;
      }
    }
    for (int k = 0; k < num_peaks_; ++k) {
      const int i = o + 3 * k;
      const double inv_sigma = std::exp(-t[i + 2]);
      const double u = (x_ - t[i + 1]) * inv_sigma;
      const double g = std::exp(-0.5 * u * u);
      f += t[i] * g;
      if (J) {
        J[i] = -sw_ * g;
        J[i + 1] = -sw_ * t[i] * g * u * inv_sigma;
        J[i + 2] = -sw_ * t[i] * g * u * u;
      }
    }
    residual[0] = sw_ * (y_ - f);
    return std::isfinite(residual[0]);
  }

 private:
  Baseline baseline_;
  int num_peaks_;
  double x_, y_, sw_;
};

ceres::CostFunction* MakeResidual(Derivatives d, Baseline baseline, int num_peaks, double x, double y, double sw) {
  if (d == Derivatives::kAnalytic) return new AnalyticResidual(baseline, num_peaks, x, y, sw);
  auto* cf = new ceres::DynamicAutoDiffCostFunction<AutoResidual, 8>(new AutoResidual{baseline, num_peaks, x, y, sw});
  cf->AddParameterBlock(BaselineParameterCount(baseline) + 3 * num_peaks);
  cf->SetNumResiduals(1);
  return cf;
}

struct Data {
  std::vector<double> xn, yn, sw;  // normalised, sorted by x; sqrt(weights)
  Normalisation nz;
  int n_eff = 0;             // points with positive weight
  double noise_sigma = 0.0;  // normalised units
  double mean_weight = 1.0;
};

struct Solve {
  std::vector<double> theta;
  std::vector<double> start;
  ceres::Solver::Summary summary;
  double rss_n = std::numeric_limits<double>::infinity();  // normalised units
  bool finite = false;
};

double RssInternal(const Data& d, Baseline baseline, int num_peaks, const std::vector<double>& t) {
  double s = 0.0;
  for (size_t i = 0; i < d.xn.size(); ++i) {
    const double r = d.sw[i] * (d.yn[i] - ModelInternal(baseline, num_peaks, t.data(), d.xn[i]));
    s += r * r;
  }
  return s;
}

// Builds the Ceres problem on `theta` (owned by the caller; must outlive the problem).
std::unique_ptr<ceres::Problem> BuildProblem(const Data& d, const PeakFitOptions& o, std::vector<double>& theta) {
  auto problem = std::make_unique<ceres::Problem>();
  const double loss_scale =
      o.loss_scale > 0 ? o.loss_scale / d.nz.ys : 2.0 * std::max(d.noise_sigma, 1e-12) * std::sqrt(d.mean_weight);
  for (size_t i = 0; i < d.xn.size(); ++i) {
    if (!(d.sw[i] > 0)) continue;
    ceres::LossFunction* loss = nullptr;
    if (o.loss == RobustLoss::kHuber) loss = new ceres::HuberLoss(loss_scale);
    if (o.loss == RobustLoss::kCauchy) loss = new ceres::CauchyLoss(loss_scale);
    problem->AddResidualBlock(MakeResidual(o.derivatives, o.baseline, o.num_peaks, d.xn[i], d.yn[i], d.sw[i]), loss,
                              theta.data());
  }
  // Keep peaks in a sane box (normalised units: the data span [-1, 1]).
  const int b = BaselineParameterCount(o.baseline);
  for (int k = 0; k < o.num_peaks; ++k) {
    const int i = b + 3 * k;
    problem->SetParameterLowerBound(theta.data(), i + 1, -1e3);
    problem->SetParameterUpperBound(theta.data(), i + 1, 1e3);
    problem->SetParameterLowerBound(theta.data(), i + 2, std::log(1e-9));
    problem->SetParameterUpperBound(theta.data(), i + 2, std::log(1e4));
  }
  return problem;
}

Solve RunSolve(const Data& d, const PeakFitOptions& o, std::vector<double> start) {
  Solve s;
  // Clamp the start into the box.
  const int b = BaselineParameterCount(o.baseline);
  for (int k = 0; k < o.num_peaks; ++k) {
    const int i = b + 3 * k;
    start[i + 1] = std::clamp(start[i + 1], -1e3, 1e3);
    start[i + 2] = std::clamp(start[i + 2], std::log(1e-9), std::log(1e4));
  }
  s.start = start;
  s.theta = start;
  auto problem = BuildProblem(d, o, s.theta);
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.use_nonmonotonic_steps = false;
  so.jacobi_scaling = true;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.function_tolerance;
  so.gradient_tolerance = o.gradient_tolerance;
  so.parameter_tolerance = o.parameter_tolerance;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solve(so, problem.get(), &s.summary);
  s.finite = std::all_of(s.theta.begin(), s.theta.end(), [](double v) { return std::isfinite(v); });
  if (!s.finite) s.theta = start;
  s.rss_n = RssInternal(d, o.baseline, o.num_peaks, s.theta);
  if (!std::isfinite(s.rss_n)) {
    s.finite = false;
    s.rss_n = std::numeric_limits<double>::infinity();
  }
  return s;
}

// A solve is good when it converged and its residuals are no larger than the noise: the mean
// square of the smallest 90 % of the weighted residuals (so that a few outliers do not count,
// while a missed peak spanning many points does) against the same trimmed mean expected for
// Gaussian noise, 0.6230 sigma^2, times (n - p)/n.
bool IsGood(const Solve& s, const Data& d, const PeakFitOptions& o) {
  if (!s.finite || s.summary.termination_type != ceres::CONVERGENCE) return false;
  const int p = o.NumParameters();
  const int dof = d.n_eff - p;
  if (dof <= 0) return true;
  const double noise2 = d.noise_sigma * d.noise_sigma * d.mean_weight;
  if (!(noise2 > 0)) return true;
  std::vector<double> r2;
  r2.reserve(d.xn.size());
  for (size_t i = 0; i < d.xn.size(); ++i) {
    if (!(d.sw[i] > 0)) continue;
    const double r = d.sw[i] * (d.yn[i] - ModelInternal(o.baseline, o.num_peaks, s.theta.data(), d.xn[i]));
    r2.push_back(r * r);
  }
  const size_t keep = std::max<size_t>(1, static_cast<size_t>(0.9 * r2.size()));
  std::nth_element(r2.begin(), r2.begin() + (keep - 1), r2.end());
  double trimmed = 0.0;
  for (size_t i = 0; i < keep; ++i) trimmed += r2[i];
  trimmed /= keep;
  const double expected = 0.6230 * noise2 * static_cast<double>(dof) / d.n_eff;
  return trimmed <= o.poor_fit_ratio * expected;
}

bool Better(const Solve& a, const Solve& b) {
  // Prefer finite, converged, lower rss.
  if (a.finite != b.finite) return a.finite;
  const bool ca = a.summary.termination_type == ceres::CONVERGENCE;
  const bool cb = b.summary.termination_type == ceres::CONVERGENCE;
  if (ca != cb && std::abs(a.rss_n - b.rss_n) <= 1e-9 * std::max(a.rss_n, b.rss_n)) return ca;
  return a.rss_n < b.rss_n;
}

// Alternative starts derived from a base start and the best solve so far.
std::vector<std::vector<double>> ExtraStarts(const Data& d, const PeakFitOptions& o, const std::vector<double>& base,
                                             const std::vector<double>& best) {
  const int b = BaselineParameterCount(o.baseline), K = o.num_peaks;
  const int n = static_cast<int>(d.xn.size());
  std::vector<std::vector<double>> out;
  // 1. Replace the weakest peak of the best solve by one at the largest smoothed residual.
  {
    std::vector<double> r(n);
    for (int i = 0; i < n; ++i) r[i] = d.yn[i] - ModelInternal(o.baseline, K, best.data(), d.xn[i]);
    const int h = o.smoothing_half_width > 0 ? o.smoothing_half_width : std::max(1, n / 100);
    r = peak_fit_detail::MovingAverage(r, h);
    int imax = 0;
    for (int i = 1; i < n; ++i)
      if (std::abs(r[i]) > std::abs(r[imax])) imax = i;
    int weak = 0;
    double weakest = std::numeric_limits<double>::infinity();
    for (int k = 0; k < K; ++k) {
      const double area = std::abs(best[b + 3 * k]) * std::exp(best[b + 3 * k + 2]);
      if (area < weakest) {
        weakest = area;
        weak = k;
      }
    }
    std::vector<double> s = best;
    s[b + 3 * weak] = r[imax];
    s[b + 3 * weak + 1] = d.xn[imax];
    s[b + 3 * weak + 2] = std::log(0.1 / K);
    out.push_back(s);
  }
  // 2./3. Widths halved / doubled.
  for (double f : {0.5, 2.0}) {
    std::vector<double> s = base;
    for (int k = 0; k < K; ++k) s[b + 3 * k + 2] += std::log(f);
    out.push_back(s);
  }
  // 4. Peaks spread evenly over the data, height from the data range.
  {
    std::vector<double> s = base;
    const auto [mn, mx] = std::minmax_element(d.yn.begin(), d.yn.end());
    for (int k = 0; k < K; ++k) {
      s[b + 3 * k] = *mx - *mn;
      s[b + 3 * k + 1] = -1.0 + (2.0 * k + 1.0) / K;
      s[b + 3 * k + 2] = std::log(0.5 / K);
    }
    out.push_back(s);
  }
  // 5. Same, inverted (dips).
  {
    std::vector<double> s = out.back();
    for (int k = 0; k < K; ++k) s[b + 3 * k] = -s[b + 3 * k];
    out.push_back(s);
  }
  // 6. Best solve with all widths reset to a tenth of the span.
  {
    std::vector<double> s = best;
    for (int k = 0; k < K; ++k) s[b + 3 * k + 2] = std::log(0.2 / K);
    out.push_back(s);
  }
  return out;
}

Data Prepare(std::span<const double> x, std::span<const double> y, const PeakFitOptions& options,
             std::span<const double> weights) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("peak fit options: " + why);
  if (x.size() != y.size())
    throw InputError(fmt::format("peak fit: x and y: expected the same length, got {} and {}", x.size(), y.size()));
  if (!weights.empty() && weights.size() != x.size())
    throw InputError(
        fmt::format("peak fit: weights: expected {} values (one per point), got {}", x.size(), weights.size()));
  for (size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw InputError(fmt::format("peak fit: point {}: expected finite x and y, got {} {}", i + 1, x[i], y[i]));
    if (!weights.empty() && !(weights[i] >= 0 && std::isfinite(weights[i])))
      throw InputError(fmt::format("peak fit: weight {}: expected a finite number >= 0, got {}", i + 1, weights[i]));
  }
  Data d;
  d.n_eff = weights.empty()
                ? static_cast<int>(x.size())
                : static_cast<int>(std::count_if(weights.begin(), weights.end(), [](double w) { return w > 0; }));
  if (d.n_eff < options.NumParameters())
    throw InputError(
        fmt::format("peak fit: {} data points (with positive weight) for {} parameters ({} peak(s), {} "
                    "baseline): need at least as many points as parameters",
                    d.n_eff, options.NumParameters(), options.num_peaks, BaselineName(options.baseline)));
  std::vector<size_t> order(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return x[a] < x[b]; });
  d.nz = peak_fit_detail::MakeNormalisation(options.baseline, x, y);
  double wsum = 0;
  for (size_t i : order) {
    d.xn.push_back((x[i] - d.nz.xc) / d.nz.xs);
    d.yn.push_back((y[i] - d.nz.yc) / d.nz.ys);
    const double w = weights.empty() ? 1.0 : weights[i];
    d.sw.push_back(std::sqrt(w));
    wsum += w;
  }
  d.mean_weight = d.n_eff > 0 ? wsum / d.n_eff : 1.0;
  d.noise_sigma = peak_fit_detail::NoiseSigma(d.yn);
  return d;
}

void ComputeCovariance(const Data& d, const PeakFitOptions& o, Solve& best, PeakFitResult& r) {
  const int p = o.NumParameters();
  const double inf = std::numeric_limits<double>::infinity();
  r.covariance = Eigen::MatrixXd::Constant(p, p, inf);
  r.covariance_ok = false;
  const int dof = d.n_eff - p;
  if (!o.compute_covariance) {
    r.covariance_message = "covariance not requested";
    return;
  }
  if (dof <= 0) {
    r.covariance_message = "no residual degrees of freedom (points == parameters)";
    return;
  }
  std::vector<double> theta = best.theta;
  auto problem = BuildProblem(d, o, theta);
  // Rank check first (ceres::Covariance would log an error for a rank-deficient Jacobian).
  {
    ceres::CRSMatrix crs;
    ceres::Problem::EvaluateOptions eo;
    eo.apply_loss_function = true;
    problem->Evaluate(eo, nullptr, nullptr, nullptr, &crs);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int row = 0; row < crs.num_rows; ++row)
      for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) J(row, crs.cols[k]) = crs.values[k];
    if (!J.allFinite()) {
      r.covariance_message = "Jacobian not finite at the solution";
      return;
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
    const auto& sv = svd.singularValues();
    const double smax = sv.size() ? sv(0) : 0.0, smin = sv.size() ? sv(sv.size() - 1) : 0.0;
    if (!(smax > 0) || (smin * smin) < 1e-14 * smax * smax) {
      r.covariance_message = fmt::format(
          "Jacobian rank deficient at the solution (reciprocal condition number of J^T J "
          "{:.3g}): parameters not determined",
          smax > 0 ? (smin * smin) / (smax * smax) : 0.0);
      return;
    }
  }
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.min_reciprocal_condition_number = 1e-14;
  co.null_space_rank = 0;
  co.apply_loss_function = true;
  co.num_threads = 1;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{theta.data(), theta.data()}};
  if (!cov.Compute(blocks, problem.get())) {
    r.covariance_message = "Jacobian rank deficient at the solution (parameters not determined)";
    return;
  }
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(p, p);
  if (!cov.GetCovarianceBlock(theta.data(), theta.data(), c.data())) {
    r.covariance_message = "covariance block unavailable";
    return;
  }
  std::vector<double> jac;
  peak_fit_detail::ToOriginal(o.baseline, o.num_peaks, d.nz, theta, &jac);
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> T(jac.data(), p, p);
  const double s2 = best.rss_n / dof;  // residual variance, normalised units
  Eigen::MatrixXd full = T * (c * s2) * T.transpose();
  if (!full.allFinite()) {
    r.covariance_message = "covariance not finite";
    return;
  }
  r.covariance = full;
  r.covariance_ok = true;
  r.covariance_message = "ok";
}

}  // namespace

std::vector<double> AutomaticPeakStart(std::span<const double> x, std::span<const double> y,
                                       const PeakFitOptions& options) {
  PeakFitOptions o = options;
  o.start.clear();
  const Data d = Prepare(x, y, o, {});
  const auto t = peak_fit_detail::StartFromData(o.baseline, o.num_peaks, o.smoothing_half_width, d.xn, d.yn);
  return peak_fit_detail::ToOriginal(o.baseline, o.num_peaks, d.nz, t, nullptr);
}

PeakFitResult FitPeaks(std::span<const double> x, std::span<const double> y, const PeakFitOptions& options,
                       std::span<const double> weights) {
  const Data d = Prepare(x, y, options, weights);
  const PeakFitOptions& o = options;
  const int p = o.NumParameters(), b = BaselineParameterCount(o.baseline), K = o.num_peaks;

  std::vector<double> base = o.start.empty()
                                 ? peak_fit_detail::StartFromData(o.baseline, K, o.smoothing_half_width, d.xn, d.yn)
                                 : peak_fit_detail::ToInternal(o.baseline, K, d.nz, o.start);
  Solve best = RunSolve(d, o, base);
  int tried = 1;
  if (!IsGood(best, d, o) && o.max_extra_starts > 0) {
    std::vector<std::vector<double>> extra;
    if (!o.start.empty())  // a user start that failed: try the automatic one first
      extra.push_back(peak_fit_detail::StartFromData(o.baseline, K, o.smoothing_half_width, d.xn, d.yn));
    for (auto& s : ExtraStarts(d, o, base, best.theta)) extra.push_back(std::move(s));
    for (size_t i = 0; i < extra.size() && tried <= o.max_extra_starts; ++i) {
      Solve s = RunSolve(d, o, extra[i]);
      ++tried;
      if (Better(s, best)) best = std::move(s);
      if (IsGood(best, d, o)) break;
    }
  }

  PeakFitResult r;
  r.starts_tried = tried;
  r.num_points = d.n_eff;
  r.num_parameters = p;
  r.baseline_kind = o.baseline;
  r.iterations = best.summary.num_successful_steps + best.summary.num_unsuccessful_steps;
  r.message = best.summary.message;
  switch (best.summary.termination_type) {
    case ceres::CONVERGENCE:
      r.termination = FitTermination::kConverged;
      break;
    case ceres::NO_CONVERGENCE:
      r.termination = FitTermination::kNoConvergence;
      break;
    default:
      r.termination = FitTermination::kFailure;
      break;
  }
  if (!best.finite) r.termination = FitTermination::kFailure;

  std::vector<double> params = peak_fit_detail::ToOriginal(o.baseline, K, d.nz, best.theta, nullptr);
  if (!std::all_of(params.begin(), params.end(), [](double v) { return std::isfinite(v); })) {
    // E.g. an exponential baseline whose scale overflows at x = 0: report the start instead.
    r.termination = FitTermination::kFailure;
    r.message = "parameters not representable in the original units (overflow); " + r.message;
    best.theta = best.start;
    params = peak_fit_detail::ToOriginal(o.baseline, K, d.nz, best.theta, nullptr);
    for (double& v : params)
      if (!std::isfinite(v)) v = 0.0;
  }
  r.converged = r.termination == FitTermination::kConverged;
  r.start_used = peak_fit_detail::ToOriginal(o.baseline, K, d.nz, best.start, nullptr);
  r.rss = best.rss_n * d.nz.ys * d.nz.ys;
  r.residual_variance = d.n_eff > p ? r.rss / (d.n_eff - p) : 0.0;
  ComputeCovariance(d, o, best, r);

  // Sort peaks by center; permute parameters and covariance alike.
  std::vector<int> perm(K);
  std::iota(perm.begin(), perm.end(), 0);
  std::stable_sort(perm.begin(), perm.end(),
                   [&](int a, int c) { return params[b + 3 * a + 1] < params[b + 3 * c + 1]; });
  std::vector<int> idx(p);
  for (int i = 0; i < b; ++i) idx[i] = i;
  for (int k = 0; k < K; ++k)
    for (int j = 0; j < 3; ++j) idx[b + 3 * k + j] = b + 3 * perm[k] + j;
  r.parameters.resize(p);
  Eigen::MatrixXd cov(p, p);
  for (int i = 0; i < p; ++i) {
    r.parameters[i] = params[idx[i]];
    for (int j = 0; j < p; ++j) cov(i, j) = r.covariance(idx[i], idx[j]);
  }
  std::vector<double> start_sorted(p);
  for (int i = 0; i < p; ++i) start_sorted[i] = r.start_used[idx[i]];
  r.start_used = start_sorted;
  r.covariance = cov;
  auto err = [&](int i) { return r.covariance_ok ? std::sqrt(std::max(0.0, cov(i, i))) : cov(i, i); };
  for (int i = 0; i < b; ++i) {
    r.baseline.push_back(r.parameters[i]);
    r.baseline_err.push_back(err(i));
  }
  for (int k = 0; k < K; ++k) {
    const int i = b + 3 * k;
    r.peaks.push_back({r.parameters[i], r.parameters[i + 1], r.parameters[i + 2]});
    r.peak_errs.push_back({err(i), err(i + 1), err(i + 2)});
  }
  return r;
}

double MaxJacobianMismatch(Baseline baseline, int num_peaks, std::span<const double> params,
                           std::span<const double> x) {
  const Normalisation nz;  // identity: internal = original except log(sigma)
  std::vector<double> t = peak_fit_detail::ToInternal(baseline, num_peaks, nz, params);
  const int p = static_cast<int>(t.size());
  double worst = 0.0;
  for (double xi : x) {
    std::unique_ptr<ceres::CostFunction> a(MakeResidual(Derivatives::kAnalytic, baseline, num_peaks, xi, 0.0, 1.0));
    std::unique_ptr<ceres::CostFunction> au(MakeResidual(Derivatives::kAutomatic, baseline, num_peaks, xi, 0.0, 1.0));
    std::vector<double> ja(p), jb(p);
    double ra = 0, rb = 0;
    const double* pp[] = {t.data()};
    double* jpa[] = {ja.data()};
    double* jpb[] = {jb.data()};
    a->Evaluate(pp, &ra, jpa);
    au->Evaluate(pp, &rb, jpb);
    worst = std::max(worst, std::abs(ra - rb) / std::max(1.0, std::abs(rb)));
    for (int i = 0; i < p; ++i) worst = std::max(worst, std::abs(ja[i] - jb[i]) / std::max(1.0, std::abs(jb[i])));
  }
  return worst;
}

}  // namespace tumbler::core
