#pragma once
// The ray trace through the shell, templated on the scalar so Ceres Jets give exact
// derivatives (pose fit, Newton inverse). Private to calibration/src.
#include <cmath>

#include <Eigen/Core>

#include "tumbler/calibration/wall_camera.h"

namespace tumbler::calibration::internal {

using std::sqrt;

// Unit normal n faces the incoming ray (n . d < 0); eta = n1 / n2. Writes the refracted unit
// direction; false on total internal reflection.
template <typename T>
bool Refract(const Eigen::Matrix<T, 3, 1>& d, const Eigen::Matrix<T, 3, 1>& n, double eta,
             Eigen::Matrix<T, 3, 1>* out) {
  const T cos_i = -n.dot(d);
  const T sin2_t = T(eta * eta) * (T(1.0) - cos_i * cos_i);
  if (sin2_t >= T(1.0)) return false;
  const T cos_t = sqrt(T(1.0) - sin2_t);
  *out = T(eta) * d + (T(eta) * cos_i - cos_t) * n;
  return true;
}

// Traces a ray (origin o outside the shell, unit direction d, tumbler frame) to the inner
// wall. On kOk writes the wall point.
template <typename T>
WallStatus TraceToWall(const Eigen::Matrix<T, 3, 1>& o, const Eigen::Matrix<T, 3, 1>& d, const Shell& shell,
                       Eigen::Matrix<T, 3, 1>* wall) {
  const double ro = shell.outer_radius(), ri = shell.inner_radius;
  const T c_outer = o.squaredNorm() - T(ro * ro);
  if (!(c_outer > T(0.0))) return WallStatus::kCameraInsideShell;
  const T b = o.dot(d);
  const T disc = b * b - c_outer;
  if (!(disc > T(0.0)) || !(b < T(0.0))) return WallStatus::kMissesShell;
  const T root = sqrt(disc);
  if (root / T(ro) < T(shell.min_cos_incidence)) return WallStatus::kGrazing;
  const Eigen::Matrix<T, 3, 1> p1 = o + (-b - root) * d;
  const Eigen::Matrix<T, 3, 1> n1 = p1 / T(ro);  // outward = facing the incoming ray
  Eigen::Matrix<T, 3, 1> d1;
  if (!Refract<T>(d, n1, shell.outside_index / shell.refractive_index, &d1))
    return WallStatus::kTotalInternalReflection;  // impossible for n_out < n_shell
  const T b2 = p1.dot(d1);
  const T disc2 = b2 * b2 - (T(ro * ro) - T(ri * ri));
  if (!(disc2 > T(0.0)) || !(b2 < T(0.0))) return WallStatus::kMissesWall;
  const T root2 = sqrt(disc2);
  if (root2 / T(ri) < T(shell.min_cos_incidence)) return WallStatus::kGrazing;
  const Eigen::Matrix<T, 3, 1> p2 = p1 + (-b2 - root2) * d1;
  const Eigen::Matrix<T, 3, 1> n2 = p2 / T(ri);
  Eigen::Matrix<T, 3, 1> d2;
  if (!Refract<T>(d1, n2, shell.refractive_index / shell.medium_index, &d2))
    return WallStatus::kTotalInternalReflection;
  *wall = p2;
  return WallStatus::kOk;
}

}  // namespace tumbler::calibration::internal
