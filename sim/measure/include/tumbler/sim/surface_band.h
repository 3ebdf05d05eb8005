#pragma once
// The band on the free surface (paper Sec. III, Fig. 5): the light-particle
// fraction in the top layer of the bed vs z, fitted with the same peak fitter the imaging side
// uses (core::FitPeaks: one Gaussian + constant baseline), so simulation and experiment give
// the same numbers for the same bed.
//
// MeasureSurfaceBand(frame, options):
//  1. Moving beads only (species >= 0; fixed wall particles, species -1, ignored).
//  2. Free surface: unless `surface` is kGiven (the plane y = level), the plane
//     y = a + b x + c z is fitted to the column tops: the bed is cut into vertical columns of
//     `column` x `column` in (x, z); the highest bead centre of each column with at least
//     `min_column_beads` beads is a top; a least-squares plane through the tops is refitted
//     5 times without the tops farther than max(0.5 d, 3 x 1.4826 MAD) from it (columns at the
//     wall, where the bed is thinner, and beads in flight above the bed drop out).
//  3. Top layer: beads whose centre is less than `layer_depth` below the plane (and any above
//     it), i.e. what a camera looking down at the surface sees.
//  4. Streamwise averaging as in imaging::MeasureBand: per z bin (`z_bin`), only the central
//     `streamwise_fraction` of the layer's x extent in that bin; light fraction = (sum of d^2
//     over species 1) / (sum of d^2 over all), the projected-area fraction (a tracer counts as
//     not light). Bins with fewer than 3 beads or fewer than `min_bin_fraction` x the fullest
//     bin's beads are dropped (as imaging drops thin columns).
//  5. FitPeaks(z, fraction, options.fit, weights = beads in the bin / mean) — exactly the call
//     imaging::MeasureBand makes with its pixel counts; the band is the peak of largest
//     amplitude; ok = converged && covariance available && amplitude > 0.
// Failure tiers: bad options / a frame without diameters when `diameter` = 0 throw InputError;
// an empty frame, no light beads in the top layer, a profile too short or a failed fit give
// ok = false with a message. No NaN anywhere: errors that the fit cannot give are +inf (as
// core::FitPeaks reports them).
#include <string>
#include <vector>

#include "tumbler/core/band_peak.h"
#include "tumbler/core/observations.h"
#include "tumbler/core/peak_fit.h"
#include "tumbler/core/store.h"

namespace tumbler::sim {

enum class SurfaceMode {
  kFit,    // fit the plane to the column tops (step 2 above)
  kGiven,  // the horizontal plane y = level
};

struct SurfaceBandOptions {
  double diameter = 0.0;  // bead diameter d, m; 0 = median of the frame's moving beads
  SurfaceMode surface = SurfaceMode::kFit;
  double level = 0.0;                // kGiven: free-surface height y, m
  double layer_depth = 0.0;          // top layer: centres less than this below the surface, m; 0 = 1 d
  double column = 0.0;               // column width for the surface fit, m; 0 = 2 d
  int min_column_beads = 3;          // columns with fewer beads are not used for the fit, >= 1
  double z_bin = 0.0;                // profile bin width along z, m; 0 = d
  double streamwise_fraction = 0.8;  // central fraction of the x extent averaged, (0, 1]
  double min_bin_fraction = 0.1;     // bins with fewer beads than this x the fullest are dropped, [0, 1)
  double rotations = 0.0;            // the rotation number this frame is at (copied to the table), 1
  core::PeakFitOptions fit;          // one Gaussian + constant baseline by default (as imaging)
  bool IsValid(std::string* why) const;
};

struct SurfaceProfile {
  std::vector<double> z;         // (bins), m: mean z of the beads in the bin
  std::vector<double> fraction;  // (bins), 1: light area fraction
  std::vector<double> beads;     // (bins), number of beads averaged
};

struct SurfaceBand {
  // The band along z, by the rule the photos use too (core/band_peak.h): peak.ok = a band was
  // fitted; peak.message = why not, or the fitter's BriefReport; peak.center, sigma = z of the
  // band centre on the surface and its width, m; peak.center_err, sigma_err = their standard
  // errors, m (+inf when undetermined); peak.amplitude = light fraction above the baseline, 1.
  core::BandPeak peak;
  double rotations = 0.0;  // from the options, 1
  double baseline = 0.0;   // constant baseline (first baseline parameter), 1
  // Surface plane y = a + b x + c z (m, 1, 1); for kGiven a = level, b = c = 0.
  double surface_a = 0.0, surface_b = 0.0, surface_c = 0.0;
  int surface_columns = 0;  // column tops used in the final plane fit
  double diameter = 0.0;    // d used, m
  int layer_beads = 0;      // beads in the top layer
  int light_beads = 0;      // of which light (species 1)
  SurfaceProfile profile;
  core::PeakFitResult fit;  // the full fit (when one was made)
  // Table "band" (observations.h): rotations [1], center [m], sigma [m], center_err [m],
  // plus sigma_err [m], amplitude [1], layer_beads [1] (int); one row (none if !ok: see
  // MakeSurfaceBandTable).
  ObservationTable ToTable() const;
  std::string BriefReport() const;
};

// Throws InputError if !options.IsValid or the frame lacks what the options need.
SurfaceBand MeasureSurfaceBand(const FrameView& frame, const SurfaceBandOptions& options);

// Table "band" with one row per measured result (ok ones, in the given order; the rotations of
// those not measured are listed in the attribute "not_measured" with their messages).
ObservationTable MakeSurfaceBandTable(const std::vector<SurfaceBand>& results);

}  // namespace tumbler::sim
