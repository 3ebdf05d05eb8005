#include "tumbler/calibration/circle_fit.h"

#include <cmath>
#include <memory>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler::calibration {
namespace {

ceres::LossFunction* MakeLoss(const CircleFitOptions& o) {
  switch (o.loss) {
    case RobustKind::kHuber:
      return new ceres::HuberLoss(o.loss_scale_px);
    case RobustKind::kCauchy:
      return new ceres::CauchyLoss(o.loss_scale_px);
    case RobustKind::kNone:
      break;
  }
  return nullptr;
}

struct CircleCost {
  explicit CircleCost(const Eigen::Vector2d& p) : x(p.x()), y(p.y()) {}
  template <typename T>
  bool operator()(const T* c, T* r) const {
    const T dx = T(x) - c[0], dy = T(y) - c[1];
    r[0] = ceres::sqrt(dx * dx + dy * dy + T(1e-300)) - c[2];
    return true;
  }
  double x, y;
};

// params: cx, cy, log a, log b, angle
struct EllipseCost {
  explicit EllipseCost(const Eigen::Vector2d& p) : x(p.x()), y(p.y()) {}
  template <typename T>
  bool operator()(const T* e, T* r) const {
    const T dx = T(x) - e[0], dy = T(y) - e[1];
    const T ca = ceres::cos(e[4]), sa = ceres::sin(e[4]);
    const T u = ca * dx + sa * dy, v = -sa * dx + ca * dy;
    const T a = ceres::exp(e[2]), b = ceres::exp(e[3]);
    const T q = (u / a) * (u / a) + (v / b) * (v / b);
    r[0] = (ceres::sqrt(q + T(1e-300)) - T(1)) * ceres::sqrt(a * b);
    return true;
  }
  double x, y;
};

void Solve(ceres::Problem& problem, int max_iterations, CircleFitResult* out) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out->converged = summary.termination_type == ceres::CONVERGENCE;
  out->message = summary.message;
}

template <typename F>
void CountInliers(std::span<const Eigen::Vector2d> pts, double inlier_px, F residual, CircleFitResult* out) {
  double ss = 0;
  int n = 0;
  for (const auto& p : pts) {
    const double r = residual(p);
    if (std::abs(r) <= inlier_px) {
      ss += r * r;
      ++n;
    }
  }
  out->num_points = static_cast<int>(pts.size());
  out->num_inliers = n;
  out->rms_inliers_px = n ? std::sqrt(ss / n) : 0.0;
}

}  // namespace

bool CircleFitOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(loss_scale_px > 0) || !std::isfinite(loss_scale_px)) return fail("loss_scale_px must be > 0");
  if (!(inlier_px > 0) || !std::isfinite(inlier_px)) return fail("inlier_px must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  return true;
}

std::string CircleFitResult::BriefReport() const {
  return fmt::format(
      "FitCircle: {}, centre ({:.2f}, {:.2f}) px, r = {:.2f} px, inliers {}/{}, "
      "rms {:.3f} px",
      converged ? "converged" : "not converged", circle.cx, circle.cy, circle.r, num_inliers, num_points,
      rms_inliers_px);
}

double CircleResidual(const Circle& c, const Eigen::Vector2d& p) {
  return std::hypot(p.x() - c.cx, p.y() - c.cy) - c.r;
}

double EllipseResidual(const Ellipse& e, const Eigen::Vector2d& p) {
  const double dx = p.x() - e.cx, dy = p.y() - e.cy;
  const double ca = std::cos(e.angle), sa = std::sin(e.angle);
  const double u = ca * dx + sa * dy, v = -sa * dx + ca * dy;
  const double q = (u / e.a) * (u / e.a) + (v / e.b) * (v / e.b);
  return (std::sqrt(q) - 1.0) * std::sqrt(e.a * e.b);
}

Circle FitCircleAlgebraic(std::span<const Eigen::Vector2d> pts) {
  if (pts.size() < 3) throw InputError("circle fit: need at least 3 edge points, got " + std::to_string(pts.size()));
  // Centre the data for conditioning; solve x^2 + y^2 + D x + E y + F = 0.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::MatrixXd A(pts.size(), 3);
  Eigen::VectorXd b(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d q = pts[i] - mean;
    A(i, 0) = q.x();
    A(i, 1) = q.y();
    A(i, 2) = 1.0;
    b(i) = -(q.x() * q.x() + q.y() * q.y());
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
  Circle c;
  c.cx = -0.5 * s(0) + mean.x();
  c.cy = -0.5 * s(1) + mean.y();
  const double r2 = 0.25 * (s(0) * s(0) + s(1) * s(1)) - s(2);
  c.r = r2 > 0 ? std::sqrt(r2) : 0.0;
  return c;
}

CircleFitResult FitCircle(std::span<const Eigen::Vector2d> pts, const CircleFitOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("circle fit options: " + why);
  const Circle start = FitCircleAlgebraic(pts);
  double c[3] = {start.cx, start.cy, start.r};
  ceres::Problem problem;
  for (const auto& p : pts)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CircleCost, 1, 3>(new CircleCost(p)), MakeLoss(options),
                             c);
  CircleFitResult out;
  Solve(problem, options.max_iterations, &out);
  out.circle = {c[0], c[1], std::abs(c[2])};
  out.ellipse = {c[0], c[1], std::abs(c[2]), std::abs(c[2]), 0.0};
  CountInliers(
      pts, options.inlier_px, [&](const Eigen::Vector2d& p) { return CircleResidual(out.circle, p); }, &out);
  return out;
}

CircleFitResult FitEllipse(std::span<const Eigen::Vector2d> pts, const CircleFitOptions& options) {
  if (pts.size() < 5) throw InputError("ellipse fit: need at least 5 edge points, got " + std::to_string(pts.size()));
  const CircleFitResult circle = FitCircle(pts, options);
  // Start: the circle, with the axes from the second moments of the inlier points.
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  int n = 0;
  for (const auto& p : pts) {
    if (std::abs(CircleResidual(circle.circle, p)) > 4 * options.inlier_px + 0.1 * circle.circle.r) continue;
    const Eigen::Vector2d d(p.x() - circle.circle.cx, p.y() - circle.circle.cy);
    cov += d * d.transpose();
    ++n;
  }
  double angle = 0, ra = circle.circle.r, rb = circle.circle.r;
  if (n >= 5) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov / n);
    const Eigen::Vector2d major = es.eigenvectors().col(1);
    angle = std::atan2(major.y(), major.x());
    // Points on an ellipse: second moments a^2/2, b^2/2.
    ra = std::sqrt(2 * std::max(es.eigenvalues()(1), 1e-12));
    rb = std::sqrt(2 * std::max(es.eigenvalues()(0), 1e-12));
  }
  double e[5] = {circle.circle.cx, circle.circle.cy, std::log(ra), std::log(rb), angle};
  ceres::Problem problem;
  for (const auto& p : pts)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EllipseCost, 1, 5>(new EllipseCost(p)), MakeLoss(options),
                             e);
  CircleFitResult out;
  Solve(problem, options.max_iterations, &out);
  out.circle = circle.circle;
  Ellipse el{e[0], e[1], std::exp(e[2]), std::exp(e[3]), e[4]};
  if (el.b > el.a) {
    std::swap(el.a, el.b);
    el.angle += M_PI / 2;
  }
  el.angle = std::remainder(el.angle, M_PI);  // (-pi/2, pi/2]
  if (el.angle <= -M_PI / 2) el.angle += M_PI;
  out.ellipse = el;
  CountInliers(
      pts, options.inlier_px, [&](const Eigen::Vector2d& p) { return EllipseResidual(out.ellipse, p); }, &out);
  return out;
}

}  // namespace tumbler::calibration
