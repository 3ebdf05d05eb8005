#pragma once
// Internal pieces of the peak fitter shared by peak_fit.cpp (Ceres solve) and
// peak_fit_start.cpp (automatic start). Not a public header.
#include <span>
#include <vector>

#include "tumbler/core/peak_fit.h"

namespace tumbler::core::peak_fit_detail {

// x' = (x - xc) / xs, y' = (y - yc) / ys. yc = 0 unless the baseline has a constant term.
// Internal parameters theta (packed order): baseline in primed units, then per peak
// A' = A / ys, mu' = (mu - xc) / xs, log(sigma / xs).
struct Normalisation {
  double xc = 0.0, xs = 1.0, yc = 0.0, ys = 1.0;
};

Normalisation MakeNormalisation(Baseline baseline, std::span<const double> x, std::span<const double> y);

// Original packed parameters -> internal theta (sigma must be > 0).
std::vector<double> ToInternal(Baseline baseline, int num_peaks, const Normalisation& nz,
                               std::span<const double> params);
// Internal theta -> original packed parameters; `jacobian` (p x p, row-major, optional) gets
// d(original)/d(theta).
std::vector<double> ToOriginal(Baseline baseline, int num_peaks, const Normalisation& nz, std::span<const double> theta,
                               std::vector<double>* jacobian);

// Robust noise level of y (sorted by x): 1.4826 * median |second difference| / sqrt(6).
double NoiseSigma(std::span<const double> y_sorted);

// Automatic start in internal (normalised) parameters from sorted normalised data.
std::vector<double> StartFromData(Baseline baseline, int num_peaks, int smoothing_half_width,
                                  std::span<const double> xn, std::span<const double> yn);

// Gaussian peak (amplitude, center, sigma) in normalised units.
struct PeakGuess {
  double amplitude, center, sigma;
};
// Moving average with half width h (window 2h+1, shrinking at the ends).
std::vector<double> MovingAverage(std::span<const double> v, int h);

}  // namespace tumbler::core::peak_fit_detail
