// The paper's Sec. IV B recipe on normalised coordinates, through the core statistics.
#include "drift_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <boost/math/distributions/normal.hpp>
#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/stats.h"

namespace tumbler::report::detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

DriftStats AnalyzeDrift(const std::vector<double>& x, const std::vector<double>& y, double bin_width,
                        const CompareOptions& options) {
  DriftStats out;
  core::BinOptions bo;
  bo.width = bin_width;
  bo.origin = 0.0;  // an edge at the equator: bins never straddle z = 0
  bo.confidence = options.confidence;
  out.fit.degree = options.fit_degree;

  for (const core::Bin& b : core::BinByPosition(x, y, bo)) {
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
  core::PolynomialFit fit;
  try {
    const std::vector<double> weights = core::SamplingWeights(x, bo);
    fit = core::FitPolynomial(x, y, options.fit_degree, weights);
    std::vector<long> group(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) group[i] = core::BinIndex(x[i], bo);
    const core::LackOfFitTest lof = core::TestLackOfFit(fit, x, y, weights, group, options.lack_of_fit_alpha);
    out.fit.ok = true;
    out.fit.coefficients.assign(fit.coefficients.data(), fit.coefficients.data() + fit.coefficients.size());
    out.fit.f_statistic = lof.f_statistic;
    out.fit.df_lack_of_fit = lof.df_lack_of_fit;
    out.fit.df_pure_error = lof.df_pure_error;
    out.fit.p_value = lof.p_value;
    out.fit.accepted = lof.valid && lof.fit_accepted;
    if (!lof.valid) out.fit.note = "lack-of-fit test not possible: " + lof.message;
  } catch (const InputError& e) {
    out.fit.ok = false;
    out.fit.note = e.what();
    out.master.note = "no fit";
    return out;
  }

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
