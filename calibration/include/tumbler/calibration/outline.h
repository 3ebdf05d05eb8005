#pragma once
// The tumbler's circular outline in a photo: the rim in a top view, the cut shell in a
// cross-section photo.
//
// 1. On a copy downscaled to at most `max_side_px`: the background colour is the median Lab
//    colour of a frame along the image border; pixels whose Lab distance to it exceeds an Otsu
//    threshold are foreground; the largest foreground component (holes filled) gives a first
//    circle (robust fit to its outer contour).
// 2. Along `rays` radial lines of that circle (full resolution, grey image smoothed by
//    sigma 1 px), the outermost strong intensity step within +-`search_fraction` r is located to
//    sub-pixel (parabola through the gradient peak): these are the edge points.
// 3. With intrinsics, edge points are undistorted (ideal pinhole with the same K) before the
//    robust circle (or ellipse) fit, so the outline is in undistorted pixels.
// Edges inside the tumbler (the bed's edge, beads) lie inside the outermost step and are
// outliers to the robust loss when they are picked. No tumbler (no large round foreground
// component, or too few edge points on one circle) is an InputError.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tumbler/calibration/circle_fit.h"
#include "tumbler/calibration/intrinsics.h"
#include "tumbler/calibration/raster.h"

namespace tumbler::calibration {

struct OutlineOptions {
  int max_side_px = 1000;            // size of the copy used for the first estimate, px
  int rays = 360;                    // radial lines for the sub-pixel edge points
  double search_fraction = 0.06;     // search band along each ray, fraction of the first radius
  bool ellipse = false;              // fit an ellipse (oblique view) instead of a circle
  double min_inlier_fraction = 0.5;  // fewer inliers of the fit -> "no tumbler outline"
  double min_radius_fraction = 0.1;  // outline radius >= this x the image's shorter side
  CircleFitOptions fit;              // robust loss of the final fit
  bool IsValid(std::string* why) const;
};

struct Outline {
  Circle circle;    // px (undistorted when intrinsics were given)
  Ellipse ellipse;  // px; a = b = r for a circle fit
  CircleFitResult fit;
  std::vector<Eigen::Vector2d> points;  // the edge points used (undistorted when applicable)
  bool undistorted = false;
};

// Throws InputError("<what>: no tumbler outline found: ...") when there is none.
Outline FindOutline(const Raster& image, const OutlineOptions& options, const Intrinsics* intrinsics = nullptr,
                    const std::string& what = "image");

// Distorted pixel -> undistorted pixel of the same camera matrix (identity without distortion).
Eigen::Vector2d UndistortPixel(const Intrinsics& k, const Eigen::Vector2d& pixel);
// Undistorted pixel -> distorted (as recorded) pixel.
Eigen::Vector2d DistortPixel(const Intrinsics& k, const Eigen::Vector2d& undistorted);

}  // namespace tumbler::calibration
