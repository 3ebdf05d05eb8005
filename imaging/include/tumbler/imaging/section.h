#pragma once
// Gelatin cross-section photos (paper Fig. 2): light beads, dark beads and gelatin inside the
// cut shell, and the band of light beads per image row.
//
// Pipeline (SegmentSection):
//  1. Outline: calibration::FindOutline (robust circle fit); pixels farther than the radius
//     minus `rim_margin_px` from the centre are label 0 (outside).
//  2. Classes. A work copy reduced by an integer factor (block means) so that its longer side
//     is at most `max_work_side_px` (0: 2048 px) carries the clustering: Lab smoothed by
//     `blur_px` (a, b scaled by `chroma_weight`), a random sample of `kmeans_samples` inside
//     pixels:
//     kTwoStage (default): k-means (k = 2) on chroma (a, b) splits gelatin (the more coloured
//       cluster) from beads (grey). Bead size: the mean length of the horizontal runs of bead
//       pixels (pi R / 2 for disks) gives R (`bead_radius_px`). The beads' lightness is smoothed
//       over bead pixels only (normalised convolution, sigma `lightness_blur_px`, automatic
//       0.35 R: a dark bead's highlight stays dark and the gelatin around a dark bead does not
//       lighten it), and k-means (k = 2) on it splits dark from light (threshold halfway
//       between the centres). Chroma does not change with the illumination, so a lighting
//       gradient does not move gelatin into the beads. Falls back to kKmeans3 when the two
//       chroma centres are closer than 8 units.
//     kKmeans3: one k-means (k = 3, k-means++) in (L, w a, w b); clusters ordered by lightness:
//       darkest = dark beads, lightest = light beads, the middle one = gelatin.
//     Every full-resolution inside pixel then takes its class through a look-up table over its
//     colour (5 bits per channel; gelatin vs bead by the nearest chroma centre, unsmoothed, so
//     bead outlines keep full resolution) and, for a bead pixel (two-stage), the dark/light
//     decision of the work copy there; a majority (mode) filter over `mode_px` x `mode_px`
//     (automatic 3) cleans speckle.
//  3. Free surface: the first row from the top whose bead coverage (dark + light pixels over
//     inside pixels, smoothed over a few rows) reaches `surface_coverage`.
//  4. Band per row (every `row_step_px` rows below the free surface): light fraction =
//     light / (light + dark) after Gaussian smoothing of both maps (sigma `smoothing_px` along
//     the row, half that across; the maps are first reduced by block means to a quarter of
//     sigma per pixel); the band level of the row is its maximum; left/right are
//     where the fraction crosses half that level on either side of the maximum (linear
//     interpolation, px). Rows whose level is below `min_band_level` are skipped; an edge with
//     no dark beads between it and the shell (smoothed dark density < 0.25) is flagged
//     `*_at_wall`: the band runs into the wall there and the edge is the bed's end.
//  5. Scale: D / (2 r) m/px; z of an edge = (x - cx) * scale (z = 0 at the circle centre, +z
//     toward +x of the image), depth = (y - surface_y) * scale.
#include <string>
#include <vector>

#include "tumbler/calibration/circle_fit.h"
#include "tumbler/calibration/outline.h"
#include "tumbler/calibration/raster.h"
#include "tumbler/core/observations.h"

namespace tumbler::imaging {

enum class SectionMethod { kTwoStage, kKmeans3 };

struct SectionOptions {
  SectionMethod method = SectionMethod::kTwoStage;  // pixel classification (see above)
  calibration::OutlineOptions outline;              // tumbler outline detection
  double diameter = 0.14;                           // tumbler diameter (of the cut circle), m
  double rim_margin_px = 0.0;                       // inside = distance < r - margin; 0 = automatic (r / 150 + 1)
  int kmeans_samples = 20000;                       // pixels sampled for k-means
  int kmeans_attempts = 3;
  unsigned seed = 12345;          // sampling seed (results are deterministic)
  double blur_px = 0.0;           // Gaussian sigma of the work copy's Lab before clustering, px
                                  // (full-resolution px); 0 = automatic (0.7 work px)
  double lightness_blur_px = 0;   // sigma of the bead lightness used for dark vs light (kTwoStage),
                                  // full-resolution px; 0 = automatic (0.35 x the estimated bead radius)
  double chroma_weight = 2.0;     // weight of Lab a, b against L in the clustering distance
  int mode_px = 0;                // mode filter size, px (odd); 0 = automatic (3)
  double surface_coverage = 0.4;  // bead coverage that marks the free surface, 1
  double smoothing_px = 0.0;      // light-fraction smoothing sigma along rows, px; 0 = automatic (r / 40)
  double min_band_level = 0.3;    // rows whose smoothed light fraction never reaches this: no band
  int row_step_px = 0;            // rows between band samples; 0 = automatic (about 100 rows)
  double plane_x = 0.0;           // x offset of the cut plane, m (for the observations)
  int max_work_side_px = 0;       // longer side of the work copy (clustering, lightness), px; 0 = 2048
  bool IsValid(std::string* why) const;
};

struct SectionBandRow {
  double y = 0, left = 0, right = 0;  // px
  double level = 0;                   // band level of the row (max smoothed light fraction), 1
  bool left_at_wall = false;          // no dark beads beyond the edge: the band runs into
  bool right_at_wall = false;         // the wall (the edge is the bed's end, not the band's)
};

struct SectionResult {
  calibration::Circle circle;                                          // px
  double fraction_light = 0, fraction_dark = 0, fraction_gelatin = 0;  // of the inside pixels
  bool surface_found = false;
  double surface_y = 0;  // px
  double metres_per_px = 0;
  std::vector<SectionBandRow> band;  // from the surface down
  calibration::Raster labels;        // 1 channel: 0 outside, 1 gelatin, 2 dark, 3 light
  double class_lab[3][3] = {};       // cluster centres (gelatin, dark, light) in 8-bit Lab
  double bead_radius_px = 0;         // bead radius estimated from the bead runs (mean chord = pi R / 2), px
  std::string BriefReport() const;
};

// Throws InputError for bad options or a photo without a tumbler outline.
SectionResult SegmentSection(const calibration::Raster& image, const SectionOptions& options,
                             const std::string& what = "image");

// Observation table `section_band` in the one schema of core/section_band.h (plane_x, depth, y,
// left, right [m], level [1], left_at_wall, right_at_wall [1]; y is the row's height above the
// axis, the centre of the fitted circle), plus the pixel columns y_px, left_px, right_px [px].
// Needs surface_found (InputError otherwise).
ObservationTable MakeSectionBandTable(const SectionResult& result, double plane_x);

// Writes the label image as PNG atomically (cv::imencode to a buffer, then AtomicFile).
void WriteLabels(const SectionResult& result, const std::filesystem::path& file);

// Writes `file` (H5MD, kind experiment): /meta (the image, the tumbler diameter) and the
// section_band table of the result at plane_x.
void WriteSectionStore(const std::filesystem::path& file, const SectionResult& result, double plane_x,
                       const std::string& image, double diameter, const std::string& author);

}  // namespace tumbler::imaging
