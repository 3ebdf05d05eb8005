#pragma once
// The band of light beads on the free surface in a top view (paper Sec. II, Fig. 5): the
// streamwise-averaged light-bead fraction along the rotation axis, fitted with the core Gaussian
// peak fitter; centre, width and their standard errors in pixels and, with the rim scale, in
// metres along the axis (z = 0 at the rim centre, +z toward +x or +y of the image).
//
// Pipeline (MeasureBand):
//  1. With intrinsics the image is undistorted first (same camera matrix); all pixel results are
//     then in undistorted pixels.
//  2. Region: the rim (calibration::CalibrateTopView) and, inside it, the free surface = the
//     largest textured region (local grey-level standard deviation above an Otsu threshold,
//     closed, holes filled, eroded by a margin); or the given ROI (intersected with nothing).
//  3. Light-bead map robust to uneven illumination and glare: the grey level L (weighted sum
//     of the 8-bit channels: an illumination factor scales it, unlike Lab L*, whose offset
//     division would not cancel) smoothed at the bead scale (`smoothing_px`); glare = blobs of
//     pixels with a channel >= saturation_level larger than a speck, dilated by the blob's
//     radius, excluded (saturated specks are light beads' highlights and stay);
//     q = log(1 + L) - B(u, v) where B is a low-order 2-D polynomial (illumination) fitted
//     robustly (iterative clipping, light beads are positive outliers) over the region; light
//     pixels are those above a threshold (automatic: half the light beads' median q, at least
//     4 robust sigmas of the dark level); the light map is linear in the lightness,
//     (L/B - 1) / (L_light/B - 1) with L_light/B the light pixels' median, clamped to
//     [-0.5, 1.5] (or, with `binary_map`, 1 above the threshold and 0 below).
//  4. Streamwise averaging: per image column (axis = x; rows for axis = y) the light fraction
//     over the central `streamwise_fraction` of the region's streamwise extent, in bins of
//     `bin_px` columns; weights = pixel counts.
//  5. Fit: core::FitPeaks with `fit` (default: 1 Gaussian + constant baseline).
#include <filesystem>
#include <string>
#include <vector>

#include "tumbler/calibration/intrinsics.h"
#include "tumbler/calibration/raster.h"
#include "tumbler/calibration/top_view.h"
#include "tumbler/core/band_peak.h"
#include "tumbler/core/observations.h"
#include "tumbler/core/peak_fit.h"

namespace tumbler::imaging {

struct BandOptions {
  calibration::ImageAxis axis = calibration::ImageAxis::kX;  // image direction of the axis
  // Region of interest, px. roi_width = 0: automatic (the free surface inside the rim).
  int roi_x = 0, roi_y = 0, roi_width = 0, roi_height = 0;
  double streamwise_fraction = 0.8;      // central fraction of the streamwise extent averaged, (0, 1]
  int bin_px = 1;                        // columns per profile point
  int saturation_level = 250;            // 8-bit level from which a pixel counts as glare
  int background_order = 2;              // polynomial order of the illumination model, 0..3
  double light_threshold = 0.0;          // threshold on q (log lightness ratio); 0 = automatic
  bool binary_map = false;               // thresholded light map instead of the linear one
  double smoothing_px = 0.0;             // Gaussian sigma on the lightness before classification, px
                                         // (0 = automatic: 0.006 x the rim radius, about a bead radius)
  double margin_fraction = 0.015;        // region eroded by this x the rim radius (px) at its edge
  double min_column_fraction = 0.1;      // columns with fewer pixels than this x the most are dropped
  core::PeakFitOptions fit;              // Gaussian(s) + baseline of the profile
  calibration::TopViewOptions top_view;  // rim detection and scale (diameter, corrections)
  bool IsValid(std::string* why) const;
};

struct BandProfile {
  std::vector<double> position_px;  // bin centre along the axis (image coordinate), px
  std::vector<double> fraction;     // light-bead fraction in the bin, 1
  std::vector<double> pixels;       // pixels averaged in the bin
};

struct BandResult {
  // The band along the axis in PIXELS, by the rule the simulated band uses too (core/band_peak.h):
  // peak.ok = a band was fitted (fit converged, covariance available, amplitude > 0, centre inside
  // the measured profile, sigma < half its span); peak.message = why not, or the fit's brief
  // report; peak.center, sigma, center_err, sigma_err in px (errors +inf when undetermined);
  // peak.amplitude = light fraction at the peak above the baseline, 1.
  core::BandPeak peak;
  bool has_scale = false;                                               // the rim was found: metres available
  double center_m = 0, sigma_m = 0, center_err_m = 0, sigma_err_m = 0;  // z on the surface, m
  double metres_per_px = 0;                                             // along the axis, m/px
  bool rim_found = false;
  calibration::Circle rim;                                  // px
  int roi_x = 0, roi_y = 0, roi_width = 0, roi_height = 0;  // bounding box of the region, px
  double light_threshold = 0;                               // threshold used on q
  double light_fraction = 0;                                // of the region's valid pixels
  long long glare_pixels = 0;                               // excluded as glare
  core::PeakFitResult fit;
  BandProfile profile;
  std::string BriefReport() const;
};

// Throws InputError for bad options, or when there is neither a rim nor an ROI. A region with no
// light beads gives ok = false with a message.
BandResult MeasureBand(const calibration::Raster& image, const BandOptions& options,
                       const calibration::Intrinsics* intrinsics = nullptr, const std::string& what = "image");

// The number of rotations from a file name: the last group of digits in the stem
// ("rot_004.png" -> 4, "band-25rot.jpg" -> 25). False when there is none.
bool RotationsFromFileName(const std::string& path, double* rotations);

// Observation table `band` (observations.h): rotations [1], center [m], sigma [m],
// center_err [m], plus center_px, sigma_px, center_err_px [px]. Needs has_scale for every
// result (InputError otherwise).
ObservationTable MakeBandTable(const std::vector<double>& rotations, const std::vector<BandResult>& results);

// Where a band series came from, for the experiment file's /meta.
struct BandSource {
  std::string calib_text;  // the calibration JSON the images were undistorted with, or ""
  std::string calib_name;  // its file, or ""
  std::string author;      // /h5md/author; "" = core DefaultAuthor()
  double diameter = 0.0;   // the tumbler (rim) diameter of the metre scale, m
};

// Writes `file` (H5MD, kind experiment): /meta and the band table of (rotations, results).
void WriteBandStore(const std::filesystem::path& file, const std::vector<double>& rotations,
                    const std::vector<BandResult>& results, const BandSource& source);

}  // namespace tumbler::imaging
