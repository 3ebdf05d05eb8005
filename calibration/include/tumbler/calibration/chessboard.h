#pragma once
// Camera intrinsics from chessboard photos (`tumbler calibrate chessboard`).
//
// Each view: OpenCV findChessboardCorners (adaptive threshold + normalised image), then
// cornerSubPix (11x11 window, as OpenCV's calibration sample) on the grey image. All views with
// a board go to calibrateCamera; then views whose reprojection RMS exceeds
// `outlier_factor` x the median over the used views are dropped and the calibration is redone,
// until no view is dropped. Views without a board and outliers are reported, not errors;
// fewer than `min_views` usable views is an InputError.
//
// Per-view error: sqrt(sum_i |x_i - proj_i|^2 / n) over the view's n corners (px); `rms` is
// the RMS over all corners of the used views (what calibrateCamera returns), px.
//
// The calibration file (JSON) is the format of intrinsics.h (image_size, camera_matrix,
// distortion, rms) plus: views_used (int), pattern [cols, rows] (inner corners),
// square_size (m), fix_aspect_ratio (bool), and views: list of
// {file, found (board detected), used, error_px (null when not found), reason ("" when used)}.
#include <filesystem>
#include <string>
#include <vector>

#include "tumbler/calibration/intrinsics.h"

namespace tumbler::calibration {

struct ChessboardOptions {
  int pattern_cols = 9;           // inner corners per row
  int pattern_rows = 6;           // inner corners per column
  double square_size = 0.025;     // side of one square, m
  double outlier_factor = 3.0;    // drop views with error > factor x median (0 = keep all)
  int min_views = 3;              // fewer usable views is an error
  bool fix_aspect_ratio = false;  // fx = fy (OpenCV CALIB_FIX_ASPECT_RATIO with ratio 1)
  bool zero_tangential = false;   // p1 = p2 = 0 (CALIB_ZERO_TANGENT_DIST)
  int subpix_window = 11;         // cornerSubPix window half size, px (OpenCV winSize; >= 2)
  bool IsValid(std::string* why) const;
};

struct ChessboardView {
  std::string file;
  bool found = false;     // board detected
  bool used = false;      // in the final calibration
  double error_px = 0.0;  // reprojection RMS of this view (valid when found), px
  std::string reason;     // why not used ("no board found", "outlier: ...", "")
};

struct ChessboardCalibration {
  Intrinsics intrinsics;
  double rms = 0.0;  // px, over the used views' corners
  int views_used = 0;
  std::vector<ChessboardView> views;  // one per input file, in input order
  ChessboardOptions options;          // as used
  // The calibration file text (JSON, format above).
  std::string ToJson() const;
  // "calibrate chessboard: 12/13 views used, rms 0.21 px, fx 536.1 fy 536.1 cx ... ".
  std::string BriefReport() const;
};

// Calibrates from image files. Throws InputError for unreadable images, different image
// sizes, or fewer than options.min_views usable views.
ChessboardCalibration CalibrateChessboard(const std::vector<std::filesystem::path>& images,
                                          const ChessboardOptions& options);

// Writes calibration.ToJson() atomically (AtomicFile).
void WriteCalibration(const ChessboardCalibration& calibration, const std::filesystem::path& file);

}  // namespace tumbler::calibration
