// Bins + Student-t intervals, sampling weights, QR polynomial fits, lack-of-fit F-test, master
// curves (the paper's Sec. IV B).
#include "tumbler/core/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <utility>

#include <Eigen/QR>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <boost/math/tools/minima.hpp>
#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void CheckSameLength(std::span<const double> a, std::span<const double> b, const char* what) {
  if (a.size() != b.size())
    throw InputError(fmt::format("{}: expected arrays of the same length, got {} and {}", what, a.size(), b.size()));
}

void CheckFinite(std::span<const double> v, const char* what, const char* name) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw InputError(fmt::format("{}: {}[{}]: expected a finite number, got {}", what, name, i, v[i]));
}

double Binomial(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

}  // namespace

bool BinOptions::IsValid(std::string* why) const {
  if (!(width > 0) || !std::isfinite(width)) {
    if (why) *why = fmt::format("bin width: expected a finite number > 0, got {}", width);
    return false;
  }
  if (!std::isfinite(origin)) {
    if (why) *why = fmt::format("bin origin: expected a finite number, got {}", origin);
    return false;
  }
  if (!(confidence > 0 && confidence < 1)) {
    if (why) *why = fmt::format("confidence: expected a number in (0, 1), got {}", confidence);
    return false;
  }
  return true;
}

long BinIndex(double position, const BinOptions& o) {
  return static_cast<long>(std::floor((position - o.origin) / o.width));
}

double StudentTQuantile(double confidence, double dof) {
  boost::math::students_t dist(dof);
  return boost::math::quantile(boost::math::complement(dist, 0.5 * (1.0 - confidence)));
}

double FisherFUpperTail(double f, double d1, double d2) {
  if (!(f > 0)) return 1.0;
  if (!std::isfinite(f)) return 0.0;
  boost::math::fisher_f dist(d1, d2);
  return boost::math::cdf(boost::math::complement(dist, f));
}

std::vector<Bin> BinByPosition(std::span<const double> position, std::span<const double> value, const BinOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("binning: " + why);
  CheckSameLength(position, value, "binning");
  CheckFinite(position, "binning", "position");
  CheckFinite(value, "binning", "value");
  std::map<long, std::vector<size_t>> members;
  for (size_t i = 0; i < position.size(); ++i) members[BinIndex(position[i], o)].push_back(i);
  std::vector<Bin> bins;
  for (const auto& [k, idx] : members) {
    Bin b;
    b.index = k;
    b.lower = o.origin + k * o.width;
    b.upper = b.lower + o.width;
    b.center = 0.5 * (b.lower + b.upper);
    b.count = static_cast<int>(idx.size());
    double sp = 0, sv = 0;
    for (size_t i : idx) {
      sp += position[i];
      sv += value[i];
    }
    b.mean_position = sp / b.count;
    b.mean = sv / b.count;
    double ss = 0;
    for (size_t i : idx) ss += (value[i] - b.mean) * (value[i] - b.mean);
    if (b.count > 1) {
      b.std_dev = std::sqrt(ss / (b.count - 1));
      b.std_error = b.std_dev / std::sqrt(static_cast<double>(b.count));
      b.ci_half_width = StudentTQuantile(o.confidence, b.count - 1) * b.std_error;
    } else {
      b.ci_half_width = kInf;
    }
    bins.push_back(b);
  }
  return bins;
}

std::vector<double> SamplingWeights(std::span<const double> position, const BinOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("sampling weights: " + why);
  CheckFinite(position, "sampling weights", "position");
  std::map<long, int> count;
  for (double p : position) ++count[BinIndex(p, o)];
  const double N = static_cast<double>(position.size());
  std::vector<double> w;
  w.reserve(position.size());
  for (double p : position) w.push_back(N / count[BinIndex(p, o)]);
  return w;
}

// ---- polynomial fits ---------------------------------------------------------------------

double PolynomialFit::Evaluate(double x) const {
  const double s = (x - x_center) / x_scale;
  double v = 0.0;
  for (int k = degree; k >= 0; --k) v = v * s + scaled_coefficients(k);
  return v;
}

double PolynomialFit::Derivative(double x) const {
  const double s = (x - x_center) / x_scale;
  double v = 0.0;
  for (int k = degree; k >= 1; --k) v = v * s + k * scaled_coefficients(k);
  return v / x_scale;
}

Eigen::VectorXd PolynomialFit::CoefficientsAbout(double x0) const {
  const double d = (x0 - x_center) / x_scale;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(degree + 1);
  for (int j = 0; j <= degree; ++j) {
    double sum = 0.0;
    for (int k = j; k <= degree; ++k) sum += scaled_coefficients(k) * Binomial(k, j) * std::pow(d, k - j);
    c(j) = sum / std::pow(x_scale, j);
  }
  return c;
}

double PolynomialFit::StandardError(double x) const {
  const double s = (x - x_center) / x_scale;
  Eigen::VectorXd v(degree + 1);
  double sk = 1.0;
  for (int k = 0; k <= degree; ++k, sk *= s) v(k) = sk;
  const double var = v.dot(scaled_covariance * v);
  return std::isfinite(var) ? std::sqrt(std::max(0.0, var)) : kInf;
}

std::string PolynomialFit::BriefReport() const {
  return fmt::format("FitPolynomial: degree {}, n={}, dof={}, rss={:.6g}, rank {}/{}", degree, num_points, dof, rss,
                     rank, degree + 1);
}

PolynomialFit FitPolynomial(std::span<const double> x, std::span<const double> y, int degree,
                            std::span<const double> weights) {
  if (degree < 1 || degree > 4)
    throw InputError(fmt::format("polynomial fit: degree: expected 1 to 4, got {}", degree));
  CheckSameLength(x, y, "polynomial fit");
  if (!weights.empty()) CheckSameLength(x, weights, "polynomial fit (weights)");
  CheckFinite(x, "polynomial fit", "x");
  CheckFinite(y, "polynomial fit", "y");
  CheckFinite(weights, "polynomial fit", "weight");
  std::vector<size_t> used;
  for (size_t i = 0; i < x.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (w < 0) throw InputError(fmt::format("polynomial fit: weight[{}]: expected >= 0, got {}", i, w));
    if (w > 0) used.push_back(i);
  }
  const int p = degree + 1;
  std::vector<double> xs;
  for (size_t i : used) xs.push_back(x[i]);
  std::sort(xs.begin(), xs.end());
  const long distinct = std::unique(xs.begin(), xs.end()) - xs.begin();
  if (distinct < p)
    throw InputError(
        fmt::format("polynomial fit: degree {} needs at least {} distinct x with "
                    "positive weight, got {}",
                    degree, p, distinct));
  PolynomialFit f;
  f.degree = degree;
  f.num_points = static_cast<int>(used.size());
  f.x_center = 0.5 * (xs.front() + xs[distinct - 1]);
  f.x_scale = 0.5 * (xs[distinct - 1] - xs.front());

  const int n = f.num_points;
  Eigen::MatrixXd A(n, p);
  Eigen::VectorXd b(n);
  for (int r = 0; r < n; ++r) {
    const size_t i = used[r];
    const double sw = std::sqrt(weights.empty() ? 1.0 : weights[i]);
    const double s = (x[i] - f.x_center) / f.x_scale;
    double sk = 1.0;
    for (int k = 0; k < p; ++k, sk *= s) A(r, k) = sw * sk;
    b(r) = sw * y[i];
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  f.rank = static_cast<int>(qr.rank());
  f.full_rank = f.rank == p;
  f.scaled_coefficients = qr.solve(b);
  f.rss = (A * f.scaled_coefficients - b).squaredNorm();
  f.dof = n - p;
  f.residual_variance = f.dof > 0 ? f.rss / f.dof : 0.0;

  // (A^T A)^{-1} = P R^{-1} R^{-T} P^T from A P = Q R.
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv = R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd P = qr.colsPermutation();
  Eigen::MatrixXd unscaled = P * (Rinv * Rinv.transpose()) * P.transpose();
  if (f.dof > 0 && f.full_rank)
    f.scaled_covariance = unscaled * f.residual_variance;
  else
    f.scaled_covariance = Eigen::MatrixXd::Constant(p, p, kInf);

  // Power basis in x: ((x - c)/h)^k = sum_j C(k, j) x^j (-c)^(k-j) / h^k.
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(p, p);
  for (int k = 0; k < p; ++k)
    for (int j = 0; j <= k; ++j) T(j, k) = Binomial(k, j) * std::pow(-f.x_center, k - j) / std::pow(f.x_scale, k);
  f.coefficients = T * f.scaled_coefficients;
  f.covariance = f.scaled_covariance.allFinite() ? Eigen::MatrixXd(T * f.scaled_covariance * T.transpose())
                                                 : Eigen::MatrixXd::Constant(p, p, kInf);
  return f;
}

// ---- lack-of-fit F-test ------------------------------------------------------------------

std::string LackOfFitTest::BriefReport() const {
  if (!valid) return "LackOfFit: not testable (" + message + ")";
  return fmt::format(
      "LackOfFit: F({}, {}) = {:.4g}, p = {:.4g}: {} at the {:g} % level", df_lack_of_fit, df_pure_error, f_statistic,
      p_value, fit_accepted ? "fit accepted (no significant lack of fit)" : "fit rejected (significant lack of fit)",
      100 * alpha);
}

LackOfFitTest TestLackOfFit(const PolynomialFit& fit, std::span<const double> x, std::span<const double> y,
                            std::span<const double> weights, std::span<const long> group, double alpha) {
  CheckSameLength(x, y, "lack-of-fit test");
  if (!weights.empty()) CheckSameLength(x, weights, "lack-of-fit test (weights)");
  if (group.size() != x.size())
    throw InputError(fmt::format("lack-of-fit test: groups: expected {} labels, got {}", x.size(), group.size()));
  if (!(alpha > 0 && alpha < 1))
    throw InputError(fmt::format("lack-of-fit test: alpha: expected (0, 1), got {}", alpha));
  CheckFinite(x, "lack-of-fit test", "x");
  CheckFinite(y, "lack-of-fit test", "y");
  LackOfFitTest t;
  t.alpha = alpha;
  std::map<long, std::pair<double, double>> acc;  // label -> (sum w, sum w y)
  int n = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w > 0)) continue;
    ++n;
    auto& a = acc[group[i]];
    a.first += w;
    a.second += w * y[i];
    const double r = y[i] - fit.Evaluate(x[i]);
    t.sse += w * r * r;
  }
  for (size_t i = 0; i < x.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w > 0)) continue;
    const auto& a = acc[group[i]];
    const double d = y[i] - a.second / a.first;
    t.ss_pure_error += w * d * d;
  }
  t.groups = static_cast<int>(acc.size());
  t.df_pure_error = n - t.groups;
  t.df_lack_of_fit = t.groups - (fit.degree + 1);
  t.ss_lack_of_fit = std::max(0.0, t.sse - t.ss_pure_error);
  if (t.df_lack_of_fit < 1) {
    t.message =
        fmt::format("{} groups for {} coefficients: no degrees of freedom for lack of fit", t.groups, fit.degree + 1);
    return t;
  }
  if (t.df_pure_error < 1) {
    t.message = "no replicates: no degrees of freedom for pure error";
    return t;
  }
  if (!(t.ss_pure_error > 0)) {
    t.message = "zero pure error (replicates identical)";
    return t;
  }
  t.f_statistic = (t.ss_lack_of_fit / t.df_lack_of_fit) / (t.ss_pure_error / t.df_pure_error);
  t.p_value = FisherFUpperTail(t.f_statistic, t.df_lack_of_fit, t.df_pure_error);
  t.valid = true;
  t.fit_accepted = t.p_value >= alpha;
  t.message = "ok";
  return t;
}

// ---- master curves -----------------------------------------------------------------------

namespace {

constexpr int kExtremumGrid = 2000;

// Brent's method for the maximum of sign * fit within one grid step of z (never worse than z).
std::pair<double, double> RefineMaximum(const PolynomialFit& fit, double sign, double z, double step) {
  double best_v = sign * fit.Evaluate(z);
  const auto r = boost::math::tools::brent_find_minima([&fit, sign](double zz) { return -sign * fit.Evaluate(zz); },
                                                       z - step, z + step, 52);
  if (-r.second >= best_v) return {r.first, -r.second};
  return {z, best_v};
}

}  // namespace

InteriorPeak InteriorMaximum(const PolynomialFit& fit, double lo, double hi) {
  if (!(lo < hi) || !std::isfinite(lo) || !std::isfinite(hi))
    throw InputError(fmt::format("interior maximum: range: expected lo < hi, got [{}, {}]", lo, hi));
  const double step = (hi - lo) / kExtremumGrid;
  InteriorPeak peak;
  double prev = fit.Evaluate(lo), here = fit.Evaluate(lo + step);
  for (int i = 1; i < kExtremumGrid; ++i) {
    const double next = fit.Evaluate(lo + step * (i + 1));
    if (here > prev && here >= next) {  // a local maximum strictly inside the range
      const auto [z, v] = RefineMaximum(fit, 1.0, lo + step * i, step);
      if (!peak.found || v > peak.value) peak = {true, z, v};
    }
    prev = here;
    here = next;
  }
  return peak;
}

MasterCurve NormaliseByMaximum(const PolynomialFit& fit, double lo, double hi, std::span<const double> z,
                               std::span<const double> dz) {
  CheckSameLength(z, dz, "master curve");
  if (!(lo < hi) || !std::isfinite(lo) || !std::isfinite(hi))
    throw InputError(fmt::format("master curve: range: expected lo < hi, got [{}, {}]", lo, hi));
  MasterCurve m;
  // The extremum of sign * fit on [lo, hi]: a grid, then Brent's method around the best node.
  const int N = kExtremumGrid;
  const double step = (hi - lo) / N;
  auto extremum = [&](double sign, bool* at_boundary) {
    int best = 0;
    double best_v = -kInf;
    for (int i = 0; i <= N; ++i) {
      const double v = sign * fit.Evaluate(lo + step * i);
      if (v > best_v) {
        best_v = v;
        best = i;
      }
    }
    double zb = lo + step * best;
    *at_boundary = best == 0 || best == N;
    if (!*at_boundary) std::tie(zb, best_v) = RefineMaximum(fit, sign, zb, step);
    return std::pair<double, double>{zb, sign * best_v};
  };
  bool max_edge = false, min_edge = false;
  const auto [z_hi, v_hi] = extremum(1.0, &max_edge);
  const auto [z_lo, v_lo] = extremum(-1.0, &min_edge);
  m.by_minimum = v_lo < 0.0 && -v_lo > std::max(v_hi, 0.0);
  m.z_max = m.by_minimum ? z_lo : z_hi;
  m.dz_max = m.by_minimum ? v_lo : v_hi;
  m.at_boundary = m.by_minimum ? min_edge : max_edge;
  m.valid = std::isfinite(m.z_max) && std::isfinite(m.dz_max) && m.z_max != 0.0 && m.dz_max != 0.0;
  m.message = !m.valid        ? "z_max or dz_max is zero: cannot normalise"
              : m.by_minimum  ? (m.at_boundary ? "normalised by the minimum (the curve lies below zero), "
                                                 "at an end of the range"
                                               : "normalised by the minimum (the curve lies below zero)")
              : m.at_boundary ? "maximum at an end of the range"
                              : "ok";
  if (m.valid) {
    for (size_t i = 0; i < z.size(); ++i) {
      m.z_normalised.push_back(z[i] / m.z_max);
      m.dz_normalised.push_back(dz[i] / m.dz_max);
    }
  }
  return m;
}

// ---- the whole recipe --------------------------------------------------------------------

bool DriftAnalysisOptions::IsValid(std::string* why) const {
  if (!bins.IsValid(why)) return false;
  if (degree < 1 || degree > 4) {
    if (why) *why = fmt::format("degree: expected 1 to 4, got {}", degree);
    return false;
  }
  if (!(alpha > 0 && alpha < 1)) {
    if (why) *why = fmt::format("alpha: expected a number in (0, 1), got {}", alpha);
    return false;
  }
  return true;
}

std::string DriftAnalysis::BriefReport() const {
  if (!fit_ok) return fmt::format("{} bins; no fit: {}", bins.size(), fit_message);
  return fmt::format("{} bins; {}; {}", bins.size(), fit.BriefReport(), lack_of_fit.BriefReport());
}

DriftAnalysis AnalyzeDrift(std::span<const double> z, std::span<const double> dz, const DriftAnalysisOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("drift analysis: " + why);
  CheckSameLength(z, dz, "drift analysis");
  DriftAnalysis a;
  a.bins = BinByPosition(z, dz, o.bins);
  try {
    a.weights = SamplingWeights(z, o.bins);
    a.fit = FitPolynomial(z, dz, o.degree, a.weights);
    std::vector<long> group;
    group.reserve(z.size());
    for (double zi : z) group.push_back(BinIndex(zi, o.bins));
    a.lack_of_fit = TestLackOfFit(a.fit, z, dz, a.weights, group, o.alpha);
    a.fit_ok = true;
  } catch (const InputError& e) {
    a.weights.clear();
    a.fit_message = e.what();
  }
  return a;
}

}  // namespace tumbler::core
