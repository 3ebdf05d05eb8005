#pragma once
// The wall camera: a camera below the tumbler looking up through the clear acrylic shell at
// the beads touching the inner wall (paper Sec. IV B). It maps a pixel to the point of the
// inner wall it sees, (z, phi), and back.
//
// Model: pinhole + OpenCV distortion (Intrinsics, pixel centre convention of intrinsics.h:
// the centre of the top-left pixel is (0, 0)), a rigid pose cam_from_tumbler
// (point_in_cam = rotation * point_in_tumbler + translation, COLMAP naming), and a spherical
// shell centred on the tumbler origin: inner radius Ri, thickness t (outer radius Ro = Ri + t),
// refractive index n_shell (acrylic 1.49), the medium outside (air, n_outside = 1) and inside
// (air by default; set medium_index for water or an index-matching liquid).
//
// A pixel's ray leaves the camera centre, refracts at the outer surface (outside -> shell,
// Snell's law in vector form), travels through the shell and meets the inner surface; that
// point is the wall point. The ray must also be able to leave the shell into the medium there
// (else total internal reflection: the camera sees a reflection, not the bead).
//
// Wall coordinates (tumbler frame, paper axes: z the rotation axis, gravity along -y):
//   point_in_tumbler = (r sin(phi), -r cos(phi), z),   r = sqrt(Ri^2 - z^2),
// phi = 0 at the bottom of the slice (straight below the axis), positive toward +x; phi in
// (-pi, pi]. z and the point are in metres.
//
// Failures are flagged, never NaN: a grazing ray (|cos incidence| below a threshold), a ray
// that misses the shell or crosses it without meeting the inner wall, total internal
// reflection, a wall point the camera cannot see (behind the inner surface's near side or the
// camera) all give a status other than kOk.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tumbler/calibration/intrinsics.h"

namespace tumbler::calibration {

struct Shell {
  double inner_radius = 0.07;      // Ri, m (D = 14 cm tumbler of the paper)
  double thickness = 0.003;        // m
  double refractive_index = 1.49;  // acrylic (PMMA)
  double outside_index = 1.0;      // medium around the tumbler (air)
  double medium_index = 1.0;       // medium inside the tumbler, between the beads (air)
  // A ray whose cosine of incidence (at the outer or inner surface) is below this is
  // "grazing": its wall point is too ill-conditioned to use.
  double min_cos_incidence = 1e-3;

  double outer_radius() const { return inner_radius + thickness; }
  bool IsValid(std::string* why) const;
};

// cam_from_tumbler: point_in_cam = rotation * point_in_tumbler + translation (m).
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return rotation * p + translation; }
  Pose Inverse() const;
  // Camera centre in the tumbler frame.
  Eigen::Vector3d Center() const { return -rotation.transpose() * translation; }
  // Rotation from/to an angle-axis vector (rad).
  static Pose FromAngleAxis(const Eigen::Vector3d& angle_axis, const Eigen::Vector3d& translation);
  Eigen::Vector3d AngleAxis() const;
};

enum class WallStatus {
  kOk,
  kMissesShell,              // the ray passes beside the tumbler
  kGrazing,                  // incidence too close to tangent (see Shell::min_cos_incidence)
  kMissesWall,               // the ray crosses the shell only, never meets the inner wall
  kTotalInternalReflection,  // cannot leave the shell into the medium at the inner wall
  kNotVisible,               // (inverse) no ray through the shell reaches this wall point first
  kCameraInsideShell,        // invalid pose: the camera centre is not outside the shell
};
const char* ToString(WallStatus status);

struct WallPoint {
  double z = 0.0;                                              // m
  double phi = 0.0;                                            // rad, (-pi, pi]
  Eigen::Vector3d point_in_tumbler = Eigen::Vector3d::Zero();  // m, on the inner surface
};

struct WallHit {
  WallStatus status = WallStatus::kMissesShell;
  WallPoint wall;  // valid iff status == kOk
  bool ok() const { return status == WallStatus::kOk; }
};

struct PixelHit {
  WallStatus status = WallStatus::kNotVisible;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // valid iff status == kOk (may lie outside the image)
  int iterations = 0;                               // Newton iterations of the inverse
  bool ok() const { return status == WallStatus::kOk; }
};

// Wall point of (z, phi) on the inner surface of radius Ri (|z| <= Ri).
WallPoint MakeWallPoint(double inner_radius, double z, double phi);

class WallCamera {
 public:
  WallCamera() = default;
  WallCamera(Intrinsics intrinsics, Pose cam_from_tumbler, Shell shell);

  // A camera straight below the sphere looking up (+y of the tumbler), its optical centre
  // `gap` metres below the outer surface at (0, -(Ro + gap), 0); image x runs along +z (the
  // axis), image y along +x (increasing phi at the bottom of the sphere).
  static WallCamera BelowSphere(const Intrinsics& intrinsics, const Shell& shell, double gap);

  const Intrinsics& intrinsics() const { return intrinsics_; }
  const Pose& cam_from_tumbler() const { return cam_from_tumbler_; }
  const Shell& shell() const { return shell_; }
  void set_intrinsics(const Intrinsics& k) { intrinsics_ = k; }
  void set_cam_from_tumbler(const Pose& p) { cam_from_tumbler_ = p; }

  bool IsValid(std::string* why) const;

  // Pixel -> the point of the inner wall the pixel sees.
  WallHit WallFromPixel(const Eigen::Vector2d& pixel) const;
  // Inverse: the pixel that sees this wall point (Newton on the ray direction, exact
  // derivatives, started from the unrefracted projection). Tolerance ~1e-12 m on the wall.
  PixelHit PixelFromWall(const WallPoint& wall) const;
  PixelHit PixelFromWall(double z, double phi) const;

 private:
  Intrinsics intrinsics_;
  Pose cam_from_tumbler_;
  Shell shell_;
};

// The image of a bead touching the wall is the image of its face on the wall: the disk of
// points of the inner surface within `radius` (m, straight-line distance) of its wall point
// (z, phi), which is how the renderer draws it (render/ wall view). Perspective and refraction
// through the curved shell put that image's area centroid beside the image of (z, phi) itself,
// by up to a few tenths of a pixel toward the image edge. Returns the centroid minus
// PixelFromWall(z, phi) (px), from the disk's rim traced into the image at `rim_points` points;
// nullopt when a rim point is not visible (the disk reaches the edge of what the camera sees).
std::optional<Eigen::Vector2d> WallDiskImageOffset(const WallCamera& camera, double z, double phi, double radius,
                                                   int rim_points = 48);

// --- Pose from marks of known wall position ------------------------------------------------

struct WallMark {
  double z = 0.0;                                   // m
  double phi = 0.0;                                 // rad
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // where it is seen, px
};

struct PoseFitOptions {
  int max_iterations = 200;
  double function_tolerance = 1e-14;
  bool IsValid(std::string* why) const;
};

struct PoseFitSummary {
  bool converged = false;
  Pose cam_from_tumbler;  // the fitted pose
  double rms_px = 0.0;    // reprojection RMS over the marks that project, px
  int marks_used = 0;     // marks whose pixel ray meets the wall at the solution
  int iterations = 0;
  std::string message;  // Ceres' termination message
  std::string BriefReport() const;
};

// Fits cam_from_tumbler (6 DoF) with Ceres (automatic derivatives through both refractions),
// minimising the distance on the wall between each mark and the wall point its pixel sees;
// the summary reports the reprojection RMS in pixels. Needs >= 3 marks and a start pose
// (e.g. BelowSphere). Throws InputError on too few marks or invalid options.
PoseFitSummary FitPose(const Intrinsics& intrinsics, const Shell& shell, const std::vector<WallMark>& marks,
                       const Pose& start, const PoseFitOptions& options = {});

// --- Files -------------------------------------------------------------------------------
// WALLCAM.json:
//   { "intrinsics": { image_size, camera_matrix, distortion } (the calibration file's keys;
//                     or "calibration": "CALIB.json", a path relative to this file),
//     "cam_from_tumbler": { "rotation": [[3x3]] or "angle_axis": [3] (rad), "translation": [3] (m) },
//     "shell": { "inner_radius": m, "thickness": m, "refractive_index": 1.49,
//                "outside_index": 1.0, "medium_index": 1.0 } }
// Throws InputError naming the file and key.
WallCamera LoadWallCamera(const std::string& file);
std::string WallCameraToJson(const WallCamera& camera);

}  // namespace tumbler::calibration
