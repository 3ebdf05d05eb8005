#pragma once
// Pinhole camera intrinsics with OpenCV's distortion model, shared by every camera of the
// project (top view, wall camera, section photos, the renderer).
//
// Pixel convention (OpenCV): x to the right, y down, the centre of the top-left pixel at (0, 0).
// A point in camera coordinates (X, Y, Z), Z > 0 forward, projects to
//   (x', y') = (X/Z, Y/Z) -> distorted (x'', y'') with k1, k2, p1, p2, k3 -> u = fx x'' + cx, v = fy y'' + cy.
//
// The calibration file (JSON) written by `tumbler calibrate chessboard`:
//   { "image_size": [width, height],             // pixels
//     "camera_matrix": [[fx,0,cx],[0,fy,cy],[0,0,1]],  // pixels
//     "distortion": [k1, k2, p1, p2, k3],        // OpenCV order, dimensionless
//     "rms": 0.31,                                // reprojection RMS of the calibration, pixels
//     ... further keys (views, per-view errors) are ignored when reading }
#include <array>
#include <filesystem>
#include <string>

#include <Eigen/Core>

namespace tumbler::calibration {

struct Intrinsics {
  int width = 0;                                    // pixels
  int height = 0;                                   // pixels
  double fx = 1.0, fy = 1.0;                        // focal lengths, pixels
  double cx = 0.0, cy = 0.0;                        // principal point, pixels
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1, k2, p1, p2, k3

  // An ideal camera (no distortion) of the given size and focal length.
  static Intrinsics Ideal(int width, int height, double focal_px);

  bool IsValid(std::string* why) const;
  bool HasDistortion() const;

  // Normalised image coordinates (X/Z, Y/Z) -> distorted pixel.
  Eigen::Vector2d ProjectNormalized(const Eigen::Vector2d& xn) const;
  // Distorted pixel -> normalised image coordinates (iterative inverse of the distortion).
  Eigen::Vector2d UnprojectToNormalized(const Eigen::Vector2d& pixel) const;
  // A camera-frame point -> pixel (Z must be > 0).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const;
  // Pixel -> unit ray direction in the camera frame.
  Eigen::Vector3d Ray(const Eigen::Vector2d& pixel) const;
};

// Reads a calibration JSON file (format above). Throws InputError naming file and key.
Intrinsics LoadIntrinsics(const std::filesystem::path& file);

}  // namespace tumbler::calibration
