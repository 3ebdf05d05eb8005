#include "tumbler/core/band_peak.h"

#include <algorithm>
#include <numeric>
#include <vector>

#include <fmt/format.h>

namespace tumbler::core {

BandPeak SelectBandPeak(const PeakFitResult& f, std::span<const double> x) {
  BandPeak b;
  if (f.peaks.empty()) {
    b.message = "fit failed: " + f.message;
    return b;
  }
  for (std::size_t i = 1; i < f.peaks.size(); ++i)
    if (f.peaks[i].amplitude > f.peaks[b.index].amplitude) b.index = i;
  const GaussianPeak& p = f.peaks[b.index];
  b.center = p.center;
  b.sigma = p.sigma;
  b.amplitude = p.amplitude;
  if (f.peak_errs.size() > b.index) {
    b.center_err = f.peak_errs[b.index].center;
    b.sigma_err = f.peak_errs[b.index].sigma;
  }
  b.message = f.BriefReport();
  b.ok = f.converged && f.covariance_ok;
  if (!(b.amplitude > 0)) {
    b.ok = false;
    b.message = "no band: fitted peak amplitude <= 0; " + b.message;
    return b;
  }
  if (x.empty()) return b;
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  const double span = *hi - *lo;
  if (!(b.center > *lo && b.center < *hi)) {
    b.ok = false;
    b.message = fmt::format(
        "no band: the fitted centre {:.6g} lies outside the measured profile [{:.6g}, {:.6g}] "
        "(band dispersed?); {}",
        b.center, *lo, *hi, b.message);
  } else if (!(b.sigma < 0.5 * span)) {
    b.ok = false;
    b.message = fmt::format(
        "no band: the fitted width sigma = {:.6g} is over half the measured profile ({:.6g}) "
        "(band dispersed?); {}",
        b.sigma, span, b.message);
  }
  return b;
}

BandFit FitBandProfile(std::span<const double> x, std::span<const double> fraction, std::span<const double> counts,
                       const PeakFitOptions& options) {
  std::vector<double> w(counts.size());
  const double mean = std::accumulate(counts.begin(), counts.end(), 0.0) / counts.size();
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = counts[i] / mean;
  BandFit b;
  b.fit = FitPeaks(x, fraction, options, w);
  b.peak = SelectBandPeak(b.fit, x);
  return b;
}

}  // namespace tumbler::core
