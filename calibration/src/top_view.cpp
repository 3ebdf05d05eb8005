#include "tumbler/calibration/top_view.h"

#include <cmath>

#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler::calibration {

bool TopViewOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(diameter > 0) || !std::isfinite(diameter)) return fail("diameter: expected a size > 0 (m)");
  if (!(camera_distance >= 0) || !std::isfinite(camera_distance))
    return fail("camera distance: expected >= 0 (m; 0 = distant camera)");
  if (!std::isfinite(surface_height)) return fail("surface height: expected a finite value (m)");
  if (camera_distance > 0 && !(camera_distance > surface_height))
    return fail("camera distance: the camera must be above the free surface");
  if (!(repose_angle >= 0 && repose_angle < M_PI / 2)) return fail("repose angle: expected [0, pi/2) rad");
  return outline.IsValid(why);
}

TopView MakeTopView(const Circle& rim, const TopViewOptions& o, const Intrinsics* intrinsics) {
  TopView v;
  v.rim = rim;
  v.axis = o.axis;
  double scale = o.diameter / (2.0 * rim.r);  // m/px at the rim plane
  if (o.camera_distance > 0) scale *= (o.camera_distance - o.surface_height) / o.camera_distance;
  v.metres_per_px_axial = scale;
  v.metres_per_px_streamwise = scale / std::cos(o.repose_angle);
  if (intrinsics) {
    v.has_intrinsics = true;
    v.intrinsics = *intrinsics;
  }
  return v;
}

Eigen::Vector2d TopView::SurfaceFromPixel(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d u = has_intrinsics ? UndistortPixel(intrinsics, pixel) : pixel;
  const double du = u.x() - rim.cx, dv = u.y() - rim.cy;
  const double axial = axis == ImageAxis::kX ? du : dv;
  const double stream = axis == ImageAxis::kX ? dv : du;
  return {stream * metres_per_px_streamwise, axial * metres_per_px_axial};
}

Eigen::Vector2d TopView::PixelFromSurface(const Eigen::Vector2d& xz) const {
  const double axial = xz.y() / metres_per_px_axial, stream = xz.x() / metres_per_px_streamwise;
  const Eigen::Vector2d u = axis == ImageAxis::kX ? Eigen::Vector2d(rim.cx + axial, rim.cy + stream)
                                                  : Eigen::Vector2d(rim.cx + stream, rim.cy + axial);
  return has_intrinsics ? DistortPixel(intrinsics, u) : u;
}

std::string TopViewResult::BriefReport() const {
  return fmt::format(
      "top view: rim centre ({:.2f}, {:.2f}) px, r = {:.2f} px, {:.4g} mm/px along "
      "the axis, {}/{} edge points on the rim",
      view.rim.cx, view.rim.cy, view.rim.r, 1e3 * view.metres_per_px_axial, outline.fit.num_inliers,
      outline.fit.num_points);
}

TopViewResult CalibrateTopView(const Raster& image, const TopViewOptions& options, const Intrinsics* intrinsics,
                               const std::string& what) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(what + ": top view: " + why);
  TopViewResult r;
  r.outline = FindOutline(image, options.outline, intrinsics, what);
  r.view = MakeTopView(r.outline.circle, options, intrinsics);
  return r;
}

}  // namespace tumbler::calibration
