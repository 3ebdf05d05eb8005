// The paper's Sec. IV B recipe on normalised coordinates, through the core statistics.
#include "drift_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <boost/math/distributions/normal.hpp>
#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/stats.h"

namespace tumbler::report::detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

core::PolynomialFit WeightedFit(const std::vector<double>& x, const std::vector<double>& y, int degree,
                                const core::BinOptions& bins) {
  return core::FitPolynomial(x, y, degree, core::SamplingWeights(x, bins));
}

double Quantile(std::vector<double> v, double q) {  // linear interpolation between order statistics
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  return i + 1 < v.size() ? v[i] + (pos - i) * (v[i + 1] - v[i]) : v.back();
}

// The fit's interior maximum on (0, hi), and its percentile interval from `replicas` bootstrap
// resamples of the passes (each refitted with its own sampling weights). The replicas' seed is
// fixed: the same passes give the same interval.
DriftPeak PeakOf(const core::PolynomialFit& fit, const std::vector<double>& x, const std::vector<double>& y, double hi,
                 const core::BinOptions& bins, int degree, int replicas, double confidence) {
  DriftPeak peak;
  const core::InteriorPeak p = core::InteriorMaximum(fit, 0.0, hi);
  peak.found = p.found;
  peak.z_over_w = p.found ? p.z : kNaN;
  peak.dz_over_d = p.found ? p.value : kNaN;
  peak.z_lo = peak.z_hi = peak.dz_lo = peak.dz_hi = kNaN;
  if (!p.found) peak.note = "the fitted curve has no interior maximum on z > 0 (monotone there, or a minimum only)";
  if (p.found && p.value < 0.0)
    peak.note = "the fitted curve's interior maximum lies below zero: a local maximum, not a poleward drift";
  if (replicas <= 0) return peak;
  std::mt19937_64 rng(20130712);
  std::uniform_int_distribution<std::size_t> pick(0, x.size() - 1);
  std::vector<double> zs, dzs, rx(x.size()), ry(y.size());
  for (int r = 0; r < replicas; ++r) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const std::size_t k = pick(rng);
      rx[i] = x[k];
      ry[i] = y[k];
    }
    try {
      const core::InteriorPeak q = core::InteriorMaximum(WeightedFit(rx, ry, degree, bins), 0.0, hi);
      if (q.found) zs.push_back(q.z), dzs.push_back(q.value);
    } catch (const InputError&) {  // a replica with too few distinct positions: no peak
    }
  }
  peak.replicas = replicas;
  peak.replicas_with_peak = static_cast<int>(zs.size());
  if (zs.size() >= 10) {
    const double a = 0.5 * (1.0 - confidence);
    peak.z_lo = Quantile(zs, a), peak.z_hi = Quantile(zs, 1.0 - a);
    peak.dz_lo = Quantile(dzs, a), peak.dz_hi = Quantile(dzs, 1.0 - a);
  }
  if (peak.replicas_with_peak < (1.0 - 0.5 * (1.0 - confidence)) * replicas)
    peak.note += fmt::format("{}only {} of {} bootstrap replicas have an interior maximum: the peak is not certain",
                             peak.note.empty() ? "" : "; ", peak.replicas_with_peak, replicas);
  return peak;
}

}  // namespace

DriftStats ComputeDriftStats(const std::vector<double>& x, const std::vector<double>& y, double bin_width,
                             const CompareOptions& options) {
  DriftStats out;
  core::DriftAnalysisOptions ao;
  ao.bins.width = bin_width;
  ao.bins.origin = 0.0;  // an edge at the equator: bins never straddle z = 0
  ao.bins.confidence = options.confidence;
  ao.degree = options.fit_degree;
  ao.alpha = options.lack_of_fit_alpha;
  const core::BinOptions& bo = ao.bins;
  out.fit.degree = options.fit_degree;
  const core::DriftAnalysis a = core::AnalyzeDrift(x, y, ao);

  for (const core::Bin& b : a.bins) {
    DriftBin d;
    d.lo = b.lower;
    d.hi = b.upper;
    d.center = b.center;
    d.n = static_cast<std::size_t>(b.count);
    d.mean = b.mean;
    d.std_error = b.count >= 2 ? b.std_error : kNaN;
    d.ci_half = b.count >= 2 ? b.ci_half_width : kNaN;
    out.bins.push_back(d);
  }

  // Weighted polynomial with sampling weights N/n, lack of fit against the bins' pure error.
  if (!a.fit_ok) {
    out.fit.ok = false;
    out.fit.note = a.fit_message;
    out.master.note = "no fit";
    return out;
  }
  const core::PolynomialFit& fit = a.fit;
  const core::LackOfFitTest& lof = a.lack_of_fit;
  out.fit.ok = true;
  out.fit.coefficients.assign(fit.coefficients.data(), fit.coefficients.data() + fit.coefficients.size());
  out.fit.f_statistic = lof.f_statistic;
  out.fit.df_lack_of_fit = lof.df_lack_of_fit;
  out.fit.df_pure_error = lof.df_pure_error;
  out.fit.p_value = lof.p_value;
  out.fit.accepted = lof.valid && lof.fit_accepted;
  if (!lof.valid) out.fit.note = "lack-of-fit test not possible: " + lof.message;

  // Master curve on the z > 0 half (paper Figs. 9b and 13): bin means normalised by the fitted
  // maximum.
  std::vector<double> bx, by, bci;
  for (const DriftBin& b : out.bins) {
    if (b.center > 0.0) {
      bx.push_back(b.center);
      by.push_back(b.mean);
      bci.push_back(b.ci_half);
    }
  }
  const double hi = x.empty() ? 0.0 : *std::max_element(x.begin(), x.end());
  if (bx.empty() || !(hi > 0.0)) {
    out.master.note = "no passes at z > 0";
    return out;
  }
  out.peak = PeakOf(fit, x, y, hi, bo, options.fit_degree, options.peak_replicas, options.confidence);
  const core::MasterCurve m = core::NormaliseByMaximum(fit, 0.0, hi, bx, by);
  if (!m.valid) {
    out.master.note = m.message.empty() ? "the fitted curve has no positive maximum" : m.message;
    return out;
  }
  out.master.ok = true;
  out.master.z_max_over_w = m.z_max;
  out.master.dz_max_over_d = m.dz_max;
  out.master.x = m.z_normalised;
  out.master.y = m.dz_normalised;
  for (double c : bci) out.master.ci_half.push_back(c / std::abs(m.dz_max));
  const int n = 100;
  for (int i = 0; i <= n; ++i) {
    const double z = hi * i / n;
    out.master.fit_x.push_back(z / m.z_max);
    out.master.fit_y.push_back(fit.Evaluate(z) / m.dz_max);
  }
  const char* extremum = m.by_minimum ? "minimum" : "maximum";
  if (m.by_minimum) {
    out.master.note = fmt::format(
        "the drift is mostly negative (toward the equator on z > 0): normalised by the "
        "fitted minimum, dz/d = {:.3f} at z/w = {:.3f}",
        m.dz_max, m.z_max);
  }
  if (m.at_boundary) {
    out.master.note += fmt::format(
        "{}the fitted {} lies at the end of the measured range "
        "(z/w = {:.3f}): z_max is a bound, not a peak",
        out.master.note.empty() ? "" : "; ", extremum, m.z_max);
  }
  return out;
}

Summary Summarize(const std::vector<double>& values) {
  Summary s;
  if (values.empty()) return s;
  // One bin holding every value: the core binning gives mean, sd (n - 1) and standard error.
  const std::vector<double> zero(values.size(), 0.0);
  core::BinOptions bo;
  bo.width = 1.0;
  bo.origin = -0.5;
  const std::vector<core::Bin> bins = core::BinByPosition(zero, values, bo);
  s.n = values.size();
  s.mean = bins.front().mean;
  s.sd = s.n >= 2 ? bins.front().std_dev : kNaN;
  s.std_error = s.n >= 2 ? bins.front().std_error : kNaN;
  return s;
}

double TwoSidedNormalQuantile(double confidence) {
  const boost::math::normal_distribution<double> normal(0.0, 1.0);
  return boost::math::quantile(normal, 0.5 + 0.5 * confidence);
}

}  // namespace tumbler::report::detail
