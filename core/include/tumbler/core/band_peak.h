#pragma once
// Which peak of a profile fit is the band, and whether it is one: THE rule both band
// measurements use (imaging/src/band.cpp on top-view photos, sim/measure/src/surface_band.cpp on the
// simulated free surface), so the experiment and the simulation accept and reject bands alike.
//
// The band is the fitted peak of largest amplitude. It is a band (ok) when the fit converged
// with a covariance, its amplitude is > 0, its centre lies strictly inside the profile's range
// [min x, max x] and its sigma is under half that range. A band dispersed over many rotations
// leaves a profile without a peak, and the fit then puts a wide Gaussian at or beyond an end
// of the data: that is "no band", not a position.
#include <cstddef>
#include <limits>
#include <span>
#include <string>

#include "tumbler/core/peak_fit.h"

namespace tumbler::core {

struct BandPeak {
  bool ok = false;
  std::size_t index = 0;                                        // into fit.peaks (valid when the fit has peaks)
  double center = 0.0, sigma = 0.0, amplitude = 0.0;            // units of x, x, y
  double center_err = std::numeric_limits<double>::infinity();  // standard errors (+inf when
  double sigma_err = std::numeric_limits<double>::infinity();   // undetermined)
  std::string message;  // the fit's BriefReport, prefixed "no band: <why>; " when !ok
};

// x: the profile's positions the fit was made on.
BandPeak SelectBandPeak(const PeakFitResult& fit, std::span<const double> x);

// The band fit both measurements make: the light fraction per bin along the axis, each bin
// weighted by its count (pixels or beads averaged in it) over the mean count, fitted with
// `options` (FitPeaks), and the band chosen from that fit (SelectBandPeak).
struct BandFit {
  PeakFitResult fit;
  BandPeak peak;
};
BandFit FitBandProfile(std::span<const double> x, std::span<const double> fraction, std::span<const double> counts,
                       const PeakFitOptions& options);

}  // namespace tumbler::core
