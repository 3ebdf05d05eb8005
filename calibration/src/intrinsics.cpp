#include "tumbler/calibration/intrinsics.h"

#include <cmath>
#include <fstream>

#include <Eigen/LU>
#include <nlohmann/json.hpp>

#include "tumbler/core/error.h"
#include "tumbler/core/input_file.h"

namespace tumbler::calibration {

Intrinsics Intrinsics::Ideal(int width, int height, double focal_px) {
  Intrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = focal_px;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

bool Intrinsics::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (width <= 0 || height <= 0) return fail("image size must be positive");
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(fx) || !std::isfinite(fy))
    return fail("focal lengths must be positive and finite");
  if (!std::isfinite(cx) || !std::isfinite(cy)) return fail("principal point must be finite");
  for (double d : distortion)
    if (!std::isfinite(d)) return fail("distortion coefficients must be finite");
  return true;
}

bool Intrinsics::HasDistortion() const {
  for (double d : distortion)
    if (d != 0.0) return true;
  return false;
}

Eigen::Vector2d Intrinsics::ProjectNormalized(const Eigen::Vector2d& xn) const {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const auto& [k1, k2, p1, p2, k3] = distortion;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

Eigen::Vector2d Intrinsics::UnprojectToNormalized(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d target((pixel.x() - cx) / fx, (pixel.y() - cy) / fy);
  if (!HasDistortion()) return target;
  // Fixed-point iteration as in OpenCV's undistortPoints, then Newton polish on the exact model.
  Eigen::Vector2d xn = target;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d p = ProjectNormalized(xn);
    const Eigen::Vector2d r((p.x() - cx) / fx - target.x(), (p.y() - cy) / fy - target.y());
    if (r.norm() < 1e-15) break;
    // Numerical Jacobian of the distortion map (2x2), well conditioned for sane lenses.
    const double h = 1e-7;
    Eigen::Matrix2d J;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d d = xn;
      d[c] += h;
      const Eigen::Vector2d q = ProjectNormalized(d);
      J(0, c) = ((q.x() - cx) / fx - (p.x() - cx) / fx) / h;
      J(1, c) = ((q.y() - cy) / fy - (p.y() - cy) / fy) / h;
    }
    xn -= J.partialPivLu().solve(r);
  }
  return xn;
}

Eigen::Vector2d Intrinsics::Project(const Eigen::Vector3d& p) const {
  return ProjectNormalized(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
}

Eigen::Vector3d Intrinsics::Ray(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d xn = UnprojectToNormalized(pixel);
  return Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
}

Intrinsics LoadIntrinsics(const std::filesystem::path& file) {
  CheckInputFile(file, "a calibration file (JSON from `tumbler calibrate`)");
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open calibration file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file.string() + ": not valid JSON (byte " + std::to_string(e.byte) +
                     "): expected a calibration file written by `tumbler calibrate`");
  }
  auto need = [&](const char* key) -> const nlohmann::json& {
    if (!j.contains(key)) throw InputError(file.string() + ": missing key '" + key + "'");
    return j[key];
  };
  Intrinsics k;
  try {
    const auto& size = need("image_size");
    k.width = size.at(0).get<int>();
    k.height = size.at(1).get<int>();
    const auto& m = need("camera_matrix");
    k.fx = m.at(0).at(0).get<double>();
    k.cx = m.at(0).at(2).get<double>();
    k.fy = m.at(1).at(1).get<double>();
    k.cy = m.at(1).at(2).get<double>();
    const auto& d = need("distortion");
    for (size_t i = 0; i < 5 && i < d.size(); ++i) k.distortion[i] = d.at(i).get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string() + ": malformed calibration (" + e.what() +
                     "): expected image_size [w,h], camera_matrix 3x3, distortion [k1,k2,p1,p2,k3]");
  }
  std::string why;
  if (!k.IsValid(&why)) throw InputError(file.string() + ": " + why);
  return k;
}

}  // namespace tumbler::calibration
