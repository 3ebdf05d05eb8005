#pragma once
// Robust circle and ellipse fits to edge points (Ceres, Huber or Cauchy loss), used to find the
// tumbler rim in top views and the tumbler outline in cross-section photos.
//
// Pixel convention (OpenCV): x to the right, y down, the centre of the top-left pixel at (0, 0).
//
// Circle: residual_i = |p_i - c| - r (geometric distance), started from the algebraic (Kasa)
// fit. Ellipse: centre (cx, cy), semi-axes a >= b > 0, angle of the a-axis from +x (rad);
// residual_i = (sqrt((u/a)^2 + (v/b)^2) - 1) * sqrt(a b) with (u, v) the point in the ellipse
// frame, a first-order geometric distance; started from the circle fit.
// Robust losses down-weight points off the outline (e.g. the bed's edge inside the rim).
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tumbler::calibration {

enum class RobustKind { kNone, kHuber, kCauchy };

struct CircleFitOptions {
  RobustKind loss = RobustKind::kHuber;  // robust loss on the geometric residual
  double loss_scale_px = 1.5;            // residual (px) beyond which a point counts as an outlier
  double inlier_px = 3.0;                // |residual| <= this counts as an inlier in the result
  int max_iterations = 100;              // Ceres iterations
  bool IsValid(std::string* why) const;
};

struct Circle {
  double cx = 0.0, cy = 0.0;  // centre, px
  double r = 0.0;             // radius, px
};

struct Ellipse {
  double cx = 0.0, cy = 0.0;  // centre, px
  double a = 0.0, b = 0.0;    // semi-axes, px, a >= b
  double angle = 0.0;         // of the a-axis from +x toward +y, rad, in (-pi/2, pi/2]
};

struct CircleFitResult {
  bool converged = false;
  Circle circle;    // the circle fit (also set for an ellipse fit: its start)
  Ellipse ellipse;  // the ellipse fit (a = b = r for a circle fit)
  int num_points = 0;
  int num_inliers = 0;        // |residual| <= inlier_px
  double rms_inliers_px = 0;  // RMS residual over inliers, px
  std::string message;
  double inlier_fraction() const { return num_points ? double(num_inliers) / num_points : 0.0; }
  std::string BriefReport() const;
};

// Algebraic least-squares circle (Kasa). Needs >= 3 non-collinear points.
Circle FitCircleAlgebraic(std::span<const Eigen::Vector2d> points);
// Robust geometric circle fit. Throws InputError with fewer than 3 points.
CircleFitResult FitCircle(std::span<const Eigen::Vector2d> points, const CircleFitOptions& options);
// Robust ellipse fit (5 parameters). Throws InputError with fewer than 5 points.
CircleFitResult FitEllipse(std::span<const Eigen::Vector2d> points, const CircleFitOptions& options);

// Geometric residual of a point to the circle / ellipse (px, signed: > 0 outside).
double CircleResidual(const Circle& c, const Eigen::Vector2d& p);
double EllipseResidual(const Ellipse& e, const Eigen::Vector2d& p);

}  // namespace tumbler::calibration
