#pragma once
// The dynamic angle of repose from a photo along the rotation axis: the bed seen end on, dark
// against a bright (backlit) background, e.g. through a flat endwall or an acrylic sphere from
// the pole (`tumbler render --view end` makes such pictures with their truth).
//
// Per image: the bed is the largest connected component of the pixels darker than an Otsu
// threshold of the grey image; its upper edge in each column is located to sub-pixel (where the
// grey profile crosses the threshold); a line y = a + b x is fitted (Huber-weighted least
// squares, scale 1.345 x the residuals' MAD-sigma) to the central `chord_fraction` of the columns
// the bed spans, away from the wall; the angle is atan(-b) (image y points down), positive when
// the bed rises toward `rises` (the side the bottom of the tumbler moves to). Its standard error
// comes from the fit, with the columns' residuals treated as an AR(1) series (neighbouring
// columns see the same beads: n_eff = n (1 - rho1) / (1 + rho1)).
//
// Not a measurement (ok = false, `note` says why; the angle is NaN): no bed (empty or uniform
// frame), a bed that touches the left or right image border (its chord is cut), too few
// columns in the central part, a degenerate fit.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tumbler/calibration/intrinsics.h"
#include "tumbler/calibration/raster.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/store.h"

namespace tumbler::imaging {

enum class RisingSide { kRight, kLeft };

struct ReposeOptions {
  double chord_fraction = 0.6;  // central fraction of the bed's columns that is fitted, (0, 1]
  RisingSide rises = RisingSide::kRight;
  int min_columns = 10;  // fewer fitted columns -> not a measurement
  // The camera's intrinsics (`tumbler calibrate chessboard`): the photo is undistorted first, so
  // a straight free surface is straight again (radial distortion bends it about its point
  // nearest the image centre, which leaves the fitted slope nearly alone but not the residuals
  // the error comes from). Checked against the image size. The view itself is taken as along the
  // axis (a flat endwall, or the sphere's pole: its refraction is not modelled here).
  std::optional<calibration::Intrinsics> intrinsics;
  bool IsValid(std::string* why) const;
};

struct ReposeMeasurement {
  bool ok = false;
  std::string note;                      // why not ok ("" when ok)
  double angle = 0.0;                    // rad (NaN when not ok)
  double angle_se = 0.0;                 // rad
  int columns = 0;                       // fitted columns
  double rms_px = 0.0;                   // residual scatter of the edge about the line, px
  double left_px = 0.0, right_px = 0.0;  // the bed's extent in x, px
  double threshold = 0.0;                // grey level separating bed and background
};

// Throws InputError only for invalid options; an image without a usable bed is a flagged result.
ReposeMeasurement MeasureRepose(const calibration::Raster& image, const ReposeOptions& options = {});

// Where the photos came from, for the store's /meta.
struct ReposeSource {
  FileKind kind = FileKind::kExperiment;  // kSimulation: a run's pictures measured like photos
  std::string author;
  std::vector<std::string> images;                        // file names, in order
  std::vector<double> times;                              // s, one per image
  std::optional<TumblerGeometry> geometry;                // the tumbler, when given (tumbler keys)
  double fill = 0.0, rpm = 0.0, particle_diameter = 0.0;  // 0 = not given
  int image_width = 0, image_height = 0;                  // of the photos, px (0 = not known)
  ReposeOptions options;                                  // how they were measured
};

// Writes `file` (H5MD, kind experiment) with the table free_surface: time [s], angle [rad],
// angle_se [rad], columns, rms_px [px], ok, image (index) -- the columns the simulation's free
// surface observer writes, so compare and fit-material read both alike -- its attributes
// (source "tumbler repose ...", image_width, image_height, chord_fraction, rises) say how the
// photos were measured, so a simulation can be pictured and measured the same way, and the
// tumbler keys that were given.
void WriteReposeStore(const std::filesystem::path& file, const std::vector<ReposeMeasurement>& measurements,
                      const ReposeSource& source);

}  // namespace tumbler::imaging
