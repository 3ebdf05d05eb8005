#include "tumbler/sim/free_surface.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/species.h"

namespace tumbler::sim {

bool FreeSurfaceFitOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  std::string w;
  if (!tumbler.IsValid(&w)) return fail("tumbler: " + w);
  if (!(particle_diameter > 0) || !std::isfinite(particle_diameter))
    return fail(fmt::format("particle diameter: expected > 0 m, got {}", particle_diameter));
  if (!std::isfinite(level)) return fail("level: expected a finite height, m");
  if (!(cell > 0) || !std::isfinite(cell)) return fail(fmt::format("cell: expected > 0 diameters, got {}", cell));
  if (!(axial_fraction > 0 && axial_fraction <= 1))
    return fail(fmt::format("axial fraction: expected in (0, 1], got {}", axial_fraction));
  if (!(chord_fraction > 0 && chord_fraction <= 1))
    return fail(fmt::format("chord fraction: expected in (0, 1], got {}", chord_fraction));
  return true;
}

FreeSurfaceFit FitFreeSurface(const FrameView& f, const FreeSurfaceFitOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("free surface: " + why);
  const Tumbler tumbler(o.tumbler);
  const double R = tumbler.max_radius();
  const double cellw = o.cell * o.particle_diameter;
  const double zlim = o.axial_fraction * tumbler.half_width();
  const int nz = std::max(1, static_cast<int>(std::floor(2 * zlim / cellw)));
  const int nx = std::max(1, static_cast<int>(std::floor(2 * R / cellw)));
  const std::size_t n = f.position.size() / 3;
  const bool has_species = f.species.size() == n;
  const bool has_v = f.velocity.size() == 3 * n;
  std::vector<long> top(static_cast<std::size_t>(nx) * nz, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (has_species && IsWallSpecies(f.species[i])) continue;
    const double x = f.position[3 * i], y = f.position[3 * i + 1], z = f.position[3 * i + 2];
    if (!(std::abs(z) < zlim) || !(std::abs(x) < R)) continue;
    const double r = tumbler.Radius(z);
    const double half_chord = std::sqrt(std::max(0.0, r * r - o.level * o.level));
    if (std::abs(x) > o.chord_fraction * half_chord) continue;
    const int ix = static_cast<int>((x + R) / cellw), iz = static_cast<int>((z + zlim) / cellw);
    if (ix < 0 || ix >= nx || iz < 0 || iz >= nz) continue;
    long& t = top[static_cast<std::size_t>(ix) * nz + iz];
    if (t < 0 || y > f.position[3 * t + 1]) t = static_cast<long>(i);
  }
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  FreeSurfaceFit out;
  double vx = 0.0;
  for (long t : top) {
    if (t < 0) continue;
    const Eigen::Vector3d row(1.0, f.position[3 * t], f.position[3 * t + 2]);
    A += row * row.transpose();
    rhs += row * f.position[3 * t + 1];
    if (has_v) vx += f.velocity[3 * t];
    ++out.columns;
  }
  out.mean_vx = has_v && out.columns > 0 ? vx / out.columns : std::numeric_limits<double>::quiet_NaN();
  if (out.columns < 3) return out;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || !(std::abs(A.determinant()) > 0)) return out;
  const Eigen::Vector3d p = ldlt.solve(rhs);
  if (!p.allFinite()) return out;
  out.ok = true;
  out.height = p[0];
  out.slope_x = p[1];
  out.slope_z = p[2];
  out.angle = std::atan(p[1]);
  double ss = 0.0;
  for (long t : top) {
    if (t < 0) continue;
    const double r = f.position[3 * t + 1] - (p[0] + p[1] * f.position[3 * t] + p[2] * f.position[3 * t + 2]);
    ss += r * r;
  }
  out.rms = std::sqrt(ss / out.columns);
  return out;
}

}  // namespace tumbler::sim
