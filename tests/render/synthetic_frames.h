#pragma once
// Test support: SYNTHETIC snapshots (tumbler::Frame) with known geometry, built by hand — a
// hexagonal layer of beads touching the inner wall of a sphere with a tracer at a known (z, phi),
// a flat free-surface layer with a band of light beads, a planar packing for sections.
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tumbler/core/store.h"

namespace tumbler::render::testing {

inline void AddParticle(Frame* f, const Eigen::Vector3d& c, double d, int species) {
  f->position.insert(f->position.end(), {c.x(), c.y(), c.z()});
  f->diameter.push_back(d);
  f->species.push_back(species);
}

// The frame turned rigidly about the z axis (the tumbler's axis) by angle a: the wall's motion in
// the fixed bed.
inline Frame RotatedAboutAxis(const Frame& f, double a) {
  Frame g = f;
  const double c = std::cos(a), s = std::sin(a);
  for (std::size_t i = 0; i < g.particles(); ++i) {
    const double x = f.position[3 * i], y = f.position[3 * i + 1];
    g.position[3 * i] = c * x - s * y;
    g.position[3 * i + 1] = s * x + c * y;
  }
  return g;
}

// Wall point direction of (z, phi) scaled to radius rho: (r sin phi, -r cos phi, z) with
// r = sqrt(rho^2 - z^2) (same convention as calibration::MakeWallPoint).
inline Eigen::Vector3d OnSphere(double rho, double z, double phi) {
  const double r = std::sqrt(std::max(0.0, rho * rho - z * z));
  return {r * std::sin(phi), -r * std::cos(phi), z};
}

// Beads of diameter d touching the inner wall (centres at Ri - d/2) in a hexagonal layer over
// |z| <= z_max, |phi| <= phi_max (spacing `spacing` d); the tracer's centre lies on the same
// sphere at (z_t, phi_t) in WALL coordinates (its radial projection on the wall), and beads closer
// than one spacing to it are left out. Returns the tracer index.
inline std::int64_t WallLayer(Frame* f, double ri, double d, double z_max, double phi_max, double z_t, double phi_t,
                              double spacing = 1.04, int species = 0, bool tracer = true) {
  const double rc = ri - 0.5 * d, a = spacing * d, row = a * std::sqrt(3.0) / 2;
  const Eigen::Vector3d t = OnSphere(ri, z_t, phi_t).normalized() * rc;
  int j = 0;
  for (double z = -z_max; z <= z_max; z += row, ++j) {
    const double rz = std::sqrt(rc * rc - z * z);
    const double dphi = a / rz;
    const double off = (j & 1) ? 0.5 * dphi : 0.0;
    for (double phi = -phi_max + off; phi <= phi_max; phi += dphi) {
      const Eigen::Vector3d c(rz * std::sin(phi), -rz * std::cos(phi), z);
      if (tracer && (c - t).norm() < a) continue;
      AddParticle(f, c, d, species);
    }
  }
  if (!tracer) return -1;
  AddParticle(f, t, d, 2);
  return static_cast<std::int64_t>(f->diameter.size()) - 1;
}

// A flat layer of beads on the plane y = level inside the sphere, hexagonal in (x, z); a bead is
// light (species 1) when a stratified draw falls below exp(-(z - zc)^2 / (2 s^2)).
inline void SurfaceLayer(Frame* f, double ri, double d, double level, double zc, double s, double spacing = 1.05) {
  const double a = spacing * d, row = a * std::sqrt(3.0) / 2;
  const double rs = std::sqrt(ri * ri - level * level) - 0.6 * d;
  int j = 0;
  for (double x = -rs; x <= rs; x += row, ++j) {
    int i = 0;
    for (double z = -rs + ((j & 1) ? 0.5 * a : 0.0); z <= rs; z += a, ++i) {
      if (x * x + z * z > rs * rs) continue;
      const double p = std::exp(-0.5 * (z - zc) * (z - zc) / (s * s));
      const double u = std::fmod(0.5 + j * 0.6180339887498949 + i * 0.7548776662466927, 1.0);
      AddParticle(f, {x, level, z}, d, u < p ? 1 : 0);
    }
  }
}

// Beads in the plane x = x0 (centres in it, so their cuts have the full radius), hexagonal in
// (z, y) below y = level inside the sphere; light where z1 < z < z2.
inline void PlanarBed(Frame* f, double ri, double d, double x0, double level, double z1, double z2,
                      double spacing = 1.12) {
  const double a = spacing * d, row = a * std::sqrt(3.0) / 2;
  const double rs = std::sqrt(ri * ri - x0 * x0) - 0.55 * d;
  int j = 0;
  for (double y = level; y >= -rs; y -= row, ++j)
    for (double z = -rs + ((j & 1) ? 0.5 * a : 0.0); z <= rs; z += a)
      if (y * y + z * z <= rs * rs) AddParticle(f, {x0, y, z}, d, (z > z1 && z < z2) ? 1 : 0);
}

}  // namespace tumbler::render::testing
