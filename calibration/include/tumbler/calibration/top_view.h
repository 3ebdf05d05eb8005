#pragma once
// Top view of the free surface: pixel -> tumbler coordinates (x, z) on the free surface.
//
// The rim (the tumbler's outline seen from above, a great circle of diameter D) is found with
// FindOutline; its centre is the equator/axis point, D / (2 r_px) the scale at the rim plane.
// The rotation axis z runs along the image direction `axis` (+z to +x or +y of the image);
// x (streamwise, horizontal across the axis) along the other image direction.
// Corrections (both off by default):
//  - camera at a finite distance H above the axis (`camera_distance`): the free surface at
//    height h (`surface_height`, < 0 below the axis) appears magnified by H / (H - h) relative to
//    the rim plane, so metres per pixel on the surface = rim scale x (H - h) / H;
//  - the surface is tilted by the repose angle beta about the z axis: streamwise distances on
//    the surface are the horizontal ones / cos(beta).
// With intrinsics, pixels are undistorted first (the rim is fitted in undistorted pixels).
#include <string>

#include <Eigen/Core>

#include "tumbler/calibration/intrinsics.h"
#include "tumbler/calibration/outline.h"
#include "tumbler/calibration/raster.h"

namespace tumbler::calibration {

enum class ImageAxis { kX, kY };  // image direction of the rotation axis

struct TopViewOptions {
  double diameter = 0.14;  // tumbler (rim) diameter, m
  ImageAxis axis = ImageAxis::kX;
  double surface_height = 0.0;   // free-surface height relative to the axis, m (< 0 below)
  double camera_distance = 0.0;  // camera to the axis, m; 0 = distant camera (orthographic)
  double repose_angle = 0.0;     // surface tilt about z, rad, in [0, pi/2)
  OutlineOptions outline;        // rim detection
  bool IsValid(std::string* why) const;
};

// The mapping (a value: copy it freely).
struct TopView {
  Circle rim;  // px, undistorted when has_intrinsics
  ImageAxis axis = ImageAxis::kX;
  double metres_per_px_axial = 0.0;       // along z on the free surface, m/px
  double metres_per_px_streamwise = 0.0;  // along x on the free surface, m/px
  bool has_intrinsics = false;
  Intrinsics intrinsics;

  // Recorded pixel -> (x, z) on the free surface, m.
  Eigen::Vector2d SurfaceFromPixel(const Eigen::Vector2d& pixel) const;
  // (x, z) on the free surface, m -> recorded pixel.
  Eigen::Vector2d PixelFromSurface(const Eigen::Vector2d& xz) const;
  // Axial pixel offset along the axis direction from the rim centre (undistorted px) -> z, m.
  double AxialMetres(double axial_px_from_centre) const { return axial_px_from_centre * metres_per_px_axial; }
};

struct TopViewResult {
  TopView view;
  Outline outline;
  std::string BriefReport() const;
};

// Finds the rim and builds the mapping. Throws InputError when there is no rim.
TopViewResult CalibrateTopView(const Raster& image, const TopViewOptions& options,
                               const Intrinsics* intrinsics = nullptr, const std::string& what = "image");

// Builds the mapping from a known rim circle (undistorted px when intrinsics are given).
TopView MakeTopView(const Circle& rim, const TopViewOptions& options, const Intrinsics* intrinsics = nullptr);

}  // namespace tumbler::calibration
