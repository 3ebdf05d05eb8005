#pragma once
// Wall primitives: every Model wall is the intersection of simple convex constraints, each a
// primitive the wall loop evaluates on its own (a bead in a corner touches two of them):
//   plane     (x - p) . n >= 0
//   sphere    |x| <= R
//   cylinder  rho <= R                      (rho = sqrt(x^2 + y^2))
//   cone      rho <= a + b z                (one nappe of the double cone)
// sphere = {sphere}; cylinder = {cylinder, plane z <= W, plane z >= -W};
// double cone = {cone (a = R_e, b = -s), cone (a = R_e, b = +s), both endwall planes},
// s = (R_e - R_p) / W.
#include <cmath>

#include "tumbler/sim/model.h"

namespace tumbler::sim {

enum class PrimitiveKind : int { kPlane, kSphere, kCylinder, kCone };

struct WallPrimitive {
  PrimitiveKind kind = PrimitiveKind::kPlane;
  double p[3] = {0, 0, 0};  // plane: point, m
  double n[3] = {0, 1, 0};  // plane: unit normal toward the particles
  double radius = 0.0;      // sphere, cylinder: R, m
  double a = 0.0, b = 0.0;  // cone: rho <= a + b z (a in m, b dimensionless)
  double inv_norm = 1.0;    // cone: 1 / sqrt(1 + b^2)
  bool rotates = false;     // surface velocity omega z^ x c
  int wall = 0;             // index of the Model wall it belongs to
};

constexpr int kMaxPrimitives = 64;

// Fills out[0..count) with the primitives of model.walls (in wall order); returns count.
// Aborts if more than kMaxPrimitives would be needed (ValidateModel refuses such models).
int BuildPrimitives(const Model& model, WallPrimitive* out);
int PrimitiveCount(const Wall& wall);

// Gap g (m) between the centre x and the surface: positive inside (g < r: contact with
// overlap r - g). n: unit normal from the wall toward x; the surface point is x - g n.
inline double WallGap(const WallPrimitive& w, const double x[3], double n[3]) {
  switch (w.kind) {
    case PrimitiveKind::kPlane: {
      n[0] = w.n[0];
      n[1] = w.n[1];
      n[2] = w.n[2];
      return (x[0] - w.p[0]) * w.n[0] + (x[1] - w.p[1]) * w.n[1] + (x[2] - w.p[2]) * w.n[2];
    }
    case PrimitiveKind::kSphere: {
      const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
      if (r > 0.0) {
        const double inv = 1.0 / r;
        n[0] = -x[0] * inv;
        n[1] = -x[1] * inv;
        n[2] = -x[2] * inv;
      } else {
        n[0] = 0.0;
        n[1] = 1.0;
        n[2] = 0.0;
      }
      return w.radius - r;
    }
    case PrimitiveKind::kCylinder:
    case PrimitiveKind::kCone: {
      const double rho = std::sqrt(x[0] * x[0] + x[1] * x[1]);
      double ex = 1.0, ey = 0.0;
      if (rho > 0.0) {
        ex = x[0] / rho;
        ey = x[1] / rho;
      }
      if (w.kind == PrimitiveKind::kCylinder) {
        n[0] = -ex;
        n[1] = -ey;
        n[2] = 0.0;
        return w.radius - rho;
      }
      n[0] = -ex * w.inv_norm;
      n[1] = -ey * w.inv_norm;
      n[2] = w.b * w.inv_norm;
      return (w.a + w.b * x[2] - rho) * w.inv_norm;
    }
  }
  n[0] = 0.0;
  n[1] = 1.0;
  n[2] = 0.0;
  return 0.0;
}

}  // namespace tumbler::sim
