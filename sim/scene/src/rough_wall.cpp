// Rough walls: a monolayer of fixed particles on a wall of revolution (rough_wall.h).
#include "tumbler/sim/rough_wall.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler::sim {
namespace {

struct Meridian {
  std::vector<double> rho, z, s;  // dense polyline (rho, z) and cumulative arc length
  void Add(double r, double zz) {
    if (!rho.empty()) {
      const double ds = std::hypot(r - rho.back(), zz - z.back());
      if (ds <= 0.0) return;
      s.push_back(s.back() + ds);
    } else {
      s.push_back(0.0);
    }
    rho.push_back(r);
    z.push_back(zz);
  }
  void Segment(double r0, double z0, double r1, double z1, int pieces) {
    for (int k = 0; k <= pieces; ++k) {
      const double t = static_cast<double>(k) / pieces;
      Add(r0 + t * (r1 - r0), z0 + t * (z1 - z0));
    }
  }
  void At(double arc, double& r, double& zz) const {
    const auto it = std::lower_bound(s.begin(), s.end(), arc);
    std::size_t k = static_cast<std::size_t>(it - s.begin());
    if (k == 0) {
      r = rho[0];
      zz = z[0];
      return;
    }
    if (k >= s.size()) k = s.size() - 1;
    const double t = (arc - s[k - 1]) / (s[k] - s[k - 1]);
    r = rho[k - 1] + t * (rho[k] - rho[k - 1]);
    zz = z[k - 1] + t * (z[k] - z[k - 1]);
  }
};

}  // namespace

bool RoughWallOptions::IsValid(std::string* why) const {
  if (!(diameter > 0.0)) {
    if (why) *why = fmt::format("diameter: expected a positive wall-particle diameter (m), got {:g}", diameter);
    return false;
  }
  if (!(spacing >= 1.0)) {
    if (why) *why = fmt::format("spacing: expected >= 1 (diameters), got {:g}", spacing);
    return false;
  }
  return true;
}

std::vector<Eigen::Vector3d> RoughWallPositions(const Wall& wall, const RoughWallOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("rough wall: " + why);
  Meridian m;
  const int fine = 2000;
  switch (wall.geometry) {
    case WallGeometry::kPlane:
      throw InputError("rough wall: a plane has no rough-wall placement (sphere, cylinder or double-cone)");
    case WallGeometry::kSphere:
      for (int k = 0; k <= fine; ++k) {
        const double th = std::numbers::pi * k / fine;
        m.Add(wall.radius * std::sin(th), wall.radius * std::cos(th));
      }
      break;
    case WallGeometry::kCylinder:
      m.Segment(0.0, wall.half_width, wall.radius, wall.half_width, fine);
      m.Segment(wall.radius, wall.half_width, wall.radius, -wall.half_width, fine);
      m.Segment(wall.radius, -wall.half_width, 0.0, -wall.half_width, fine);
      break;
    case WallGeometry::kDoubleCone:
      m.Segment(0.0, wall.half_width, wall.pole_radius, wall.half_width, fine);
      m.Segment(wall.pole_radius, wall.half_width, wall.radius, 0.0, fine);
      m.Segment(wall.radius, 0.0, wall.pole_radius, -wall.half_width, fine);
      m.Segment(wall.pole_radius, -wall.half_width, 0.0, -wall.half_width, fine);
      break;
  }
  const double a = o.spacing * o.diameter;
  const double h = 0.5 * std::sqrt(3.0) * a;  // ring spacing of a triangular lattice
  const double length = m.s.back();
  const int rings = std::max(2, static_cast<int>(std::lround(length / h)) + 1);
  std::vector<Eigen::Vector3d> out;
  for (int k = 0; k < rings; ++k) {
    double r, z;
    m.At(length * k / (rings - 1), r, z);
    const int count = static_cast<int>(std::floor(2.0 * std::numbers::pi * r / a));
    if (count < 2) {
      out.emplace_back(0.0, 0.0, z);
      continue;
    }
    const double phase = (k % 2) ? std::numbers::pi / count : 0.0;
    for (int q = 0; q < count; ++q) {
      const double phi = phase + 2.0 * std::numbers::pi * q / count;
      out.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
  }
  return out;
}

Wall BackstopWall(const Wall& wall, double offset) {
  Wall b = wall;
  switch (wall.geometry) {
    case WallGeometry::kPlane:
      b.point = wall.point - offset * wall.normal.normalized();
      break;
    case WallGeometry::kSphere:
      b.radius = wall.radius + offset;
      break;
    case WallGeometry::kCylinder:
      b.radius = wall.radius + offset;
      b.half_width = wall.half_width + offset;
      break;
    case WallGeometry::kDoubleCone: {
      const double s = (wall.radius - wall.pole_radius) / wall.half_width;
      const double grow = offset * std::sqrt(1.0 + s * s);
      b.radius = wall.radius + grow;
      b.half_width = wall.half_width + offset;
      b.pole_radius = b.radius - s * b.half_width;
      break;
    }
  }
  return b;
}

}  // namespace tumbler::sim
