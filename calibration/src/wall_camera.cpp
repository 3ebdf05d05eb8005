#include "tumbler/calibration/wall_camera.h"

#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "wall_camera_trace.h"

namespace tumbler::calibration {

const char* ToString(WallStatus s) {
  switch (s) {
    case WallStatus::kOk:
      return "ok";
    case WallStatus::kMissesShell:
      return "misses_shell";
    case WallStatus::kGrazing:
      return "grazing";
    case WallStatus::kMissesWall:
      return "misses_wall";
    case WallStatus::kTotalInternalReflection:
      return "total_internal_reflection";
    case WallStatus::kNotVisible:
      return "not_visible";
    case WallStatus::kCameraInsideShell:
      return "camera_inside_shell";
  }
  return "unknown";
}

bool Shell::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(inner_radius > 0) || !std::isfinite(inner_radius)) return fail("shell inner_radius must be > 0 (m)");
  if (!(thickness >= 0) || !std::isfinite(thickness)) return fail("shell thickness must be >= 0 (m)");
  if (!(refractive_index >= 1) || !std::isfinite(refractive_index)) return fail("shell refractive_index must be >= 1");
  if (!(outside_index >= 1) || !std::isfinite(outside_index)) return fail("shell outside_index must be >= 1");
  if (!(medium_index >= 1) || !std::isfinite(medium_index)) return fail("shell medium_index must be >= 1");
  if (!(min_cos_incidence >= 0 && min_cos_incidence < 1)) return fail("shell min_cos_incidence must be in [0, 1)");
  return true;
}

Pose Pose::Inverse() const {
  Pose p;
  p.rotation = rotation.transpose();
  p.translation = -p.rotation * translation;
  return p;
}

Pose Pose::FromAngleAxis(const Eigen::Vector3d& aa, const Eigen::Vector3d& t) {
  Pose p;
  const double angle = aa.norm();
  p.rotation = angle > 0 ? Eigen::AngleAxisd(angle, aa / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  p.translation = t;
  return p;
}

Eigen::Vector3d Pose::AngleAxis() const {
  const Eigen::AngleAxisd aa(rotation);
  return aa.angle() * aa.axis();
}

WallPoint MakeWallPoint(double inner_radius, double z, double phi) {
  WallPoint w;
  w.z = z;
  w.phi = phi;
  const double r = std::sqrt(std::max(0.0, inner_radius * inner_radius - z * z));
  w.point_in_tumbler = Eigen::Vector3d(r * std::sin(phi), -r * std::cos(phi), z);
  return w;
}

namespace {
WallPoint FromPoint(const Eigen::Vector3d& p) {
  WallPoint w;
  w.point_in_tumbler = p;
  w.z = p.z();
  w.phi = std::atan2(p.x(), -p.y());
  return w;
}
}  // namespace

WallCamera::WallCamera(Intrinsics intrinsics, Pose cam_from_tumbler, Shell shell)
    : intrinsics_(std::move(intrinsics)), cam_from_tumbler_(cam_from_tumbler), shell_(shell) {}

WallCamera WallCamera::BelowSphere(const Intrinsics& intrinsics, const Shell& shell, double gap) {
  Pose p;
  // Rows: camera axes in the tumbler frame. X_cam = +z, Y_cam = +x, Z_cam (forward) = +y.
  p.rotation << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const Eigen::Vector3d center(0, -(shell.outer_radius() + gap), 0);
  p.translation = -p.rotation * center;
  return WallCamera(intrinsics, p, shell);
}

bool WallCamera::IsValid(std::string* why) const {
  if (!intrinsics_.IsValid(why)) return false;
  if (!shell_.IsValid(why)) return false;
  if (!cam_from_tumbler_.rotation.allFinite() || !cam_from_tumbler_.translation.allFinite() ||
      (cam_from_tumbler_.rotation * cam_from_tumbler_.rotation.transpose() - Eigen::Matrix3d::Identity()).norm() >
          1e-6 ||
      cam_from_tumbler_.rotation.determinant() < 0) {
    if (why) *why = "cam_from_tumbler rotation must be a proper rotation matrix";
    return false;
  }
  if (cam_from_tumbler_.Center().norm() <= shell_.outer_radius()) {
    if (why) *why = "the camera centre must lie outside the shell";
    return false;
  }
  return true;
}

WallHit WallCamera::WallFromPixel(const Eigen::Vector2d& pixel) const {
  WallHit hit;
  const Eigen::Vector3d d = cam_from_tumbler_.rotation.transpose() * intrinsics_.Ray(pixel);
  Eigen::Vector3d p;
  hit.status = internal::TraceToWall<double>(cam_from_tumbler_.Center(), d, shell_, &p);
  if (hit.ok()) hit.wall = FromPoint(p);
  return hit;
}

PixelHit WallCamera::PixelFromWall(double z, double phi) const {
  return PixelFromWall(MakeWallPoint(shell_.inner_radius, z, phi));
}

PixelHit WallCamera::PixelFromWall(const WallPoint& wall) const {
  using Jet = ceres::Jet<double, 2>;
  PixelHit out;
  const Eigen::Vector3d target = wall.point_in_tumbler;
  const Eigen::Vector3d start = cam_from_tumbler_ * target;
  if (!(start.z() > 0)) return out;  // kNotVisible
  const Eigen::Matrix3d rt = cam_from_tumbler_.rotation.transpose();
  const Eigen::Vector3d center = cam_from_tumbler_.Center();
  const Eigen::Matrix<Jet, 3, 1> o = center.cast<Jet>();

  // Residual and 3x2 Jacobian of the wall point with respect to the normalised coordinates.
  auto eval = [&](const Eigen::Vector2d& xn, Eigen::Vector3d* r, Eigen::Matrix<double, 3, 2>* J) {
    Eigen::Matrix<Jet, 3, 1> dc(Jet(xn.x(), 0), Jet(xn.y(), 1), Jet(1.0));
    dc /= dc.norm();
    const Eigen::Matrix<Jet, 3, 1> d = rt.cast<Jet>() * dc;
    Eigen::Matrix<Jet, 3, 1> p;
    const WallStatus s = internal::TraceToWall<Jet>(o, d, shell_, &p);
    if (s != WallStatus::kOk) return s;
    for (int i = 0; i < 3; ++i) {
      (*r)[i] = p[i].a - target[i];
      if (J) J->row(i) = p[i].v.transpose();
    }
    return s;
  };

  Eigen::Vector2d xn(start.x() / start.z(), start.y() / start.z());
  Eigen::Vector3d r;
  Eigen::Matrix<double, 3, 2> J;
  WallStatus s = eval(xn, &r, &J);
  // If the unrefracted start is not a wall ray, walk it toward the optical axis.
  for (int k = 0; k < 40 && s != WallStatus::kOk; ++k) {
    xn *= 0.8;
    s = eval(xn, &r, &J);
  }
  if (s != WallStatus::kOk) return out;
  const double tol = 1e-13 * shell_.inner_radius;
  int it = 0;
  for (; it < 60 && r.norm() > tol; ++it) {
    const Eigen::Matrix2d JtJ = J.transpose() * J;
    const Eigen::Vector2d step = -JtJ.partialPivLu().solve(J.transpose() * r);
    if (!step.allFinite()) return out;
    double lambda = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < 30; ++ls, lambda *= 0.5) {
      Eigen::Vector3d r2;
      Eigen::Matrix<double, 3, 2> J2;
      const Eigen::Vector2d x2 = xn + lambda * step;
      if (eval(x2, &r2, &J2) == WallStatus::kOk && r2.norm() < r.norm()) {
        xn = x2;
        r = r2;
        J = J2;
        accepted = true;
        break;
      }
    }
    if (!accepted) break;
  }
  out.iterations = it;
  if (!(r.norm() <= 1e-9 * shell_.inner_radius)) return out;  // no ray reaches it first
  out.pixel = intrinsics_.ProjectNormalized(xn);
  out.status = WallStatus::kOk;
  return out;
}

// --- Pose fit ------------------------------------------------------------------------------

bool PoseFitOptions::IsValid(std::string* why) const {
  if (max_iterations < 1) {
    if (why) *why = "max_iterations must be >= 1";
    return false;
  }
  if (!(function_tolerance > 0)) {
    if (why) *why = "function_tolerance must be > 0";
    return false;
  }
  return true;
}

std::string PoseFitSummary::BriefReport() const {
  return fmt::format("pose fit: {} after {} iterations, {} marks, reprojection RMS {:.4f} px ({})",
                     converged ? "converged" : "NOT converged", iterations, marks_used, rms_px, message);
}

namespace {
struct MarkResidual {
  Eigen::Vector3d ray;     // unit ray in the camera frame
  Eigen::Vector3d target;  // wall point, m
  Shell shell;
  double scale;  // 1 / inner radius

  template <typename T>
  bool operator()(const T* aa, const T* t, T* residual) const {
    const T neg_aa[3] = {-aa[0], -aa[1], -aa[2]};
    const T neg_t[3] = {-t[0], -t[1], -t[2]};
    const T ray_t[3] = {T(ray.x()), T(ray.y()), T(ray.z())};
    T o[3], d[3];
    ceres::AngleAxisRotatePoint(neg_aa, neg_t, o);  // camera centre = R^T (-t)
    ceres::AngleAxisRotatePoint(neg_aa, ray_t, d);
    const Eigen::Matrix<T, 3, 1> ov(o[0], o[1], o[2]), dv(d[0], d[1], d[2]);
    Eigen::Matrix<T, 3, 1> p;
    if (internal::TraceToWall<T>(ov, dv, shell, &p) != WallStatus::kOk) return false;
    for (int i = 0; i < 3; ++i) residual[i] = (p[i] - T(target[i])) * T(scale);
    return true;
  }
};
}  // namespace

PoseFitSummary FitPose(const Intrinsics& intrinsics, const Shell& shell, const std::vector<WallMark>& marks,
                       const Pose& start, const PoseFitOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("pose fit: " + why);
  if (!shell.IsValid(&why)) throw InputError("pose fit: " + why);
  if (marks.size() < 3) throw InputError(fmt::format("pose fit: need at least 3 wall marks, got {}", marks.size()));
  Eigen::Vector3d aa = start.AngleAxis();
  Eigen::Vector3d t = start.translation;
  ceres::Problem problem;
  for (const WallMark& m : marks) {
    auto* f = new MarkResidual{intrinsics.Ray(m.pixel), MakeWallPoint(shell.inner_radius, m.z, m.phi).point_in_tumbler,
                               shell, 1.0 / shell.inner_radius};
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<MarkResidual, 3, 3, 3>(f), nullptr, aa.data(), t.data());
  }
  ceres::Solver::Options so;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-14;
  so.linear_solver_type = ceres::DENSE_QR;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  PoseFitSummary out;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.message = summary.message;
  out.cam_from_tumbler = Pose::FromAngleAxis(aa, t);
  const WallCamera cam(intrinsics, out.cam_from_tumbler, shell);
  double sum = 0;
  for (const WallMark& m : marks) {
    const PixelHit h = cam.PixelFromWall(m.z, m.phi);
    if (!h.ok()) continue;
    sum += (h.pixel - m.pixel).squaredNorm();
    ++out.marks_used;
  }
  out.rms_px = out.marks_used > 0 ? std::sqrt(sum / out.marks_used) : 0.0;
  if (out.marks_used < 3) out.converged = false;
  return out;
}

std::optional<Eigen::Vector2d> WallDiskImageOffset(const WallCamera& camera, double z, double phi, double radius,
                                                   int rim_points) {
  const double ri = camera.shell().inner_radius;
  if (!(radius > 0) || !(radius < ri) || rim_points < 8) return std::nullopt;
  const PixelHit centre = camera.PixelFromWall(z, phi);
  if (!centre.ok()) return std::nullopt;
  // The rim: the small circle of the sphere at chord distance `radius` from q, angular radius
  // theta = 2 asin(radius / 2 Ri) about the unit vector u of q.
  const Eigen::Vector3d u = MakeWallPoint(ri, z, phi).point_in_tumbler.normalized();
  const Eigen::Vector3d e1 = u.unitOrthogonal(), e2 = u.cross(e1);
  const double theta = 2.0 * std::asin(radius / (2.0 * ri));
  std::vector<Eigen::Vector2d> rim;
  rim.reserve(static_cast<std::size_t>(rim_points));
  for (int k = 0; k < rim_points; ++k) {
    const double t = 2.0 * std::numbers::pi * k / rim_points;
    const Eigen::Vector3d p = ri * (std::cos(theta) * u + std::sin(theta) * (std::cos(t) * e1 + std::sin(t) * e2));
    const PixelHit h = camera.PixelFromWall(p.z(), std::atan2(p.x(), -p.y()));
    if (!h.ok()) return std::nullopt;
    rim.push_back(h.pixel);
  }
  // Area centroid of the rim polygon (shoelace), relative to the centre's pixel for precision.
  double area2 = 0.0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < rim.size(); ++k) {
    const Eigen::Vector2d a = rim[k] - centre.pixel, b = rim[(k + 1) % rim.size()] - centre.pixel;
    const double cross = a.x() * b.y() - b.x() * a.y();
    area2 += cross;
    c += cross * (a + b);
  }
  if (!(std::abs(area2) > 0)) return std::nullopt;
  return Eigen::Vector2d(c / (3.0 * area2));
}

}  // namespace tumbler::calibration
