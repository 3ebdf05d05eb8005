#include "tumbler/core/geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include <boost/math/quadrature/tanh_sinh.hpp>
#include <boost/math/tools/roots.hpp>
#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler {

namespace {

constexpr double kPi = std::numbers::pi;

// Lengths of a tumbler: positive, and within what keeps every volume and area of the formulas
// finite and meaningful (a 1e308 m diameter overflowed the volume to inf and the level to NaN).
constexpr double kMinLength = 1e-6, kMaxLength = 1e3;  // m
bool PositiveLength(double v) { return std::isfinite(v) && v >= kMinLength && v <= kMaxLength; }
// The most profile points a solve gives (each is a few doubles).
constexpr std::size_t kMaxPoints = 1000000;

std::string Bad(const char* field, const char* expected, double got) {
  return fmt::format("{}: expected {}, got {}", field, expected, got);
}

}  // namespace

const char* ToString(TumblerShape shape) {
  switch (shape) {
    case TumblerShape::kSphere:
      return "sphere";
    case TumblerShape::kDoubleCone:
      return "double-cone";
    case TumblerShape::kCylinder:
      return "cylinder";
  }
  return "?";
}

bool ParseTumblerShape(std::string_view text, TumblerShape* shape) {
  if (text == "sphere") {
    *shape = TumblerShape::kSphere;
  } else if (text == "double-cone" || text == "double_cone") {
    *shape = TumblerShape::kDoubleCone;
  } else if (text == "cylinder") {
    *shape = TumblerShape::kCylinder;
  } else {
    return false;
  }
  return true;
}

bool TumblerGeometry::IsValid(std::string* why) const {
  std::string m;
  switch (shape) {
    case TumblerShape::kSphere:
      if (!PositiveLength(diameter)) m = Bad("diameter", "a positive length in m, in [1e-06, 1000]", diameter);
      break;
    case TumblerShape::kCylinder:
      if (!PositiveLength(diameter))
        m = Bad("diameter", "a positive length in m, in [1e-06, 1000]", diameter);
      else if (!PositiveLength(width))
        m = Bad("width", "a positive length (the cylinder length) in m, in [1e-06, 1000]", width);
      break;
    case TumblerShape::kDoubleCone:
      if (!PositiveLength(equator_diameter)) {
        m = Bad("equator_diameter", "a positive length in m, in [1e-06, 1000]", equator_diameter);
      } else if (!PositiveLength(pole_diameter)) {
        m = Bad("pole_diameter", "a positive length in m, in [1e-06, 1000]", pole_diameter);
      } else if (pole_diameter > equator_diameter) {
        m = fmt::format("pole_diameter: expected at most equator_diameter = {}, got {}", equator_diameter,
                        pole_diameter);
      } else if (!PositiveLength(width)) {
        m = Bad("width", "a positive length (total axial width 2W) in m, in [1e-06, 1000]", width);
      }
      break;
  }
  if (m.empty()) return true;
  if (why != nullptr) *why = m;
  return false;
}

Tumbler::Tumbler(const TumblerGeometry& geometry) : geometry_(geometry) {
  std::string why;
  if (!geometry.IsValid(&why)) throw InputError(why);
  switch (geometry.shape) {
    case TumblerShape::kSphere:
      max_radius_ = half_width_ = geometry.diameter / 2.0;
      break;
    case TumblerShape::kCylinder:
      max_radius_ = geometry.diameter / 2.0;
      half_width_ = geometry.width / 2.0;
      break;
    case TumblerShape::kDoubleCone:
      max_radius_ = geometry.equator_diameter / 2.0;
      half_width_ = geometry.width / 2.0;
      break;
  }
}

Tumbler Tumbler::Sphere(double diameter) {
  TumblerGeometry o;
  o.shape = TumblerShape::kSphere;
  o.diameter = diameter;
  return Tumbler(o);
}

Tumbler Tumbler::DoubleCone(double equator_diameter, double pole_diameter, double width) {
  TumblerGeometry o;
  o.shape = TumblerShape::kDoubleCone;
  o.equator_diameter = equator_diameter;
  o.pole_diameter = pole_diameter;
  o.width = width;
  return Tumbler(o);
}

Tumbler Tumbler::Cylinder(double diameter, double length) {
  TumblerGeometry o;
  o.shape = TumblerShape::kCylinder;
  o.diameter = diameter;
  o.width = length;
  return Tumbler(o);
}

double Tumbler::Radius(double z) const {
  const double az = std::abs(z);
  if (az > half_width_) return 0.0;
  switch (geometry_.shape) {
    case TumblerShape::kSphere:
      return std::sqrt(std::max(0.0, max_radius_ * max_radius_ - az * az));
    case TumblerShape::kCylinder:
      return max_radius_;
    case TumblerShape::kDoubleCone:
      return max_radius_ - (geometry_.equator_diameter - geometry_.pole_diameter) / 2.0 * az / half_width_;
  }
  return 0.0;
}

double Tumbler::WallSlope(double z) const {
  switch (geometry_.shape) {
    case TumblerShape::kSphere:
      // r = sqrt(R^2 - z^2): |dr/dz| = |z|/r, so theta = atan(|z|/r) = asin(|z|/R).
      return std::asin(std::min(1.0, std::abs(z) / max_radius_));
    case TumblerShape::kCylinder:
      return 0.0;
    case TumblerShape::kDoubleCone:
      // tan(theta) = (De - Dp)/2 / W = (De - Dp)/(2W).
      return std::atan((geometry_.equator_diameter - geometry_.pole_diameter) / geometry_.width);
  }
  return 0.0;
}

double Tumbler::Volume() const {
  const double R = max_radius_, W = half_width_;
  switch (geometry_.shape) {
    case TumblerShape::kSphere:
      return 4.0 / 3.0 * kPi * R * R * R;
    case TumblerShape::kCylinder:
      return kPi * R * R * 2.0 * W;
    case TumblerShape::kDoubleCone: {
      const double r2 = geometry_.pole_diameter / 2.0;
      return 2.0 * kPi * W / 3.0 * (R * R + R * r2 + r2 * r2);  // two frustums
    }
  }
  return 0.0;
}

double SegmentArea(double r, double h) {
  if (r <= 0.0 || h <= -r) return 0.0;
  if (h >= r) return kPi * r * r;
  // Area below y = h of x^2 + y^2 <= r^2: integral of 2 sqrt(r^2 - y^2) dy from -r to h
  //   = [y sqrt(r^2 - y^2) + r^2 asin(y/r)]_{-r}^{h} = h sqrt(r^2 - h^2) + r^2 (asin(h/r) + pi/2)
  //   = h sqrt(r^2 - h^2) + r^2 acos(-h/r).
  return r * r * std::acos(-h / r) + h * std::sqrt(r * r - h * h);
}

double ChordLength(double r, double h) {
  if (r <= std::abs(h)) return 0.0;
  return 2.0 * std::sqrt(r * r - h * h);
}

double TauOverT(double r, double h) {
  // At half fill (h = 0) the limit along the surface is 1/2 even where r -> 0 (the poles).
  if (h == 0.0) return 0.5;
  if (h <= -r) return 0.0;
  if (h >= r) return 1.0;
  return 0.5 + std::asin(h / r) / kPi;
}

double FreeSurfaceLevel(const Tumbler& tumbler, double fill) {
  FreeSurfaceOptions fo;
  fo.fill = fill;
  fo.points = 2;
  return SolveFreeSurface(tumbler, fo).level;
}

double SurfaceHalfWidth(const Tumbler& t, double level) {
  const double a = std::abs(level);
  const double R = t.max_radius(), W = t.half_width();
  if (a >= R) return 0.0;
  switch (t.shape()) {
    case TumblerShape::kSphere:
      return std::sqrt(R * R - a * a);
    case TumblerShape::kCylinder:
      return W;
    case TumblerShape::kDoubleCone: {
      const double rp = t.geometry().pole_diameter / 2.0;
      if (a <= rp) return W;  // the surface meets the flat endwalls
      // r(z) = R - (R - rp) |z|/W = a.
      return W * (R - a) / (R - rp);
    }
  }
  return 0.0;
}

double Tumbler::FilledVolume(double h) const {
  const double R = max_radius_, W = half_width_;
  if (h <= -R) return 0.0;
  if (h >= R) return Volume();
  // V(h) = 2 * integral_0^W A(r(z), h) dz, split where the integrand has a kink or a
  // square-root edge: z = w (r(z) = |h|). (The cone's kink at z = 0 is an endpoint.)
  // tanh-sinh handles the sqrt behaviour at the split point to full precision.
  const double w = std::clamp(SurfaceHalfWidth(*this, h), 0.0, W);
  thread_local boost::math::quadrature::tanh_sinh<double> integrator;  // its tables grow lazily
  auto area = [this, h](double z) { return SegmentArea(Radius(z), h); };
  const double tol = std::sqrt(std::numeric_limits<double>::epsilon()) * 1e-3;  // ~1.5e-11
  double v = 0.0;
  if (w > 0.0) v += integrator.integrate(area, 0.0, w, tol);
  if (w < W) {
    if (h < 0.0) {
      // r(z) <= |h| beyond w: nothing below the level.
    } else {
      v += integrator.integrate(area, w, W, tol);  // whole discs, pi r^2
    }
  }
  return 2.0 * v;
}

bool FreeSurfaceOptions::IsValid(std::string* why) const {
  std::string m;
  if (!std::isfinite(fill) || !(fill > 0.0 && fill < 1.0)) {
    m = Bad("fill", "a volume fraction in (0, 1)", fill);
  } else if (points < 2 || points > kMaxPoints) {
    m = fmt::format("points: expected 2 to {}, got {}", kMaxPoints, points);
  }
  if (m.empty()) return true;
  if (why != nullptr) *why = m;
  return false;
}

FreeSurface SolveFreeSurface(const Tumbler& tumbler, const FreeSurfaceOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  const double R = tumbler.max_radius();
  const double total = tumbler.Volume();
  const double target = options.fill * total;
  // g is monotone increasing on [-R, R] with g(-R) = -fill < 0 < 1 - fill = g(R).
  auto g = [&](double h) { return tumbler.FilledVolume(h) / total - options.fill; };
  std::uintmax_t iterations = 200;
  boost::math::tools::eps_tolerance<double> tol(std::numeric_limits<double>::digits - 4);
  const std::pair<double, double> bracket =
      boost::math::tools::toms748_solve(g, -R, R, -options.fill, 1.0 - options.fill, tol, iterations);
  FreeSurface s;
  s.fill = options.fill;
  // Every shape is symmetric about y = 0: at half fill the level is exactly the axis.
  s.level = options.fill == 0.5 ? 0.0 : 0.5 * (bracket.first + bracket.second);
  s.iterations = static_cast<int>(iterations);
  s.filled_volume = tumbler.FilledVolume(s.level);
  s.volume_error = std::abs(s.filled_volume - target) / total;
  s.half_width = SurfaceHalfWidth(tumbler, s.level);
  s.reaches_endwalls = s.half_width >= tumbler.half_width();
  s.profile.reserve(options.points);
  for (std::size_t i = 0; i < options.points; ++i) {
    FreeSurfacePoint p;
    const double u = static_cast<double>(i) / static_cast<double>(options.points - 1);
    p.z = (i + 1 == options.points) ? s.half_width : -s.half_width + 2.0 * s.half_width * u;
    p.radius = tumbler.Radius(p.z);
    p.flowing_length = ChordLength(p.radius, s.level);
    p.tau_over_T = TauOverT(p.radius, s.level);
    s.profile.push_back(p);
  }
  return s;
}

}  // namespace tumbler
