// Free-surface fit (free_surface.h) on synthetic tilted beds: beads on a fine lattice inside a
// sphere below the plane y = h + tan(beta) x + s z; the fit must return beta and s, and the
// observer the angle in the sense of the rotation.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/sim/free_surface.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim {
namespace {

constexpr double kR = 0.02, kd = 0.002, kPi = std::numbers::pi;

struct Bed {
  std::vector<double> x, v;
  std::vector<std::int32_t> species;
};

// Lattice of spacing d/4 (points, not packed beads: the fit only looks at centres).
Bed TiltedBed(double h, double beta, double slope_z, double vx) {
  Bed b;
  const double a = kd / 4;
  for (double x = -kR; x <= kR; x += a)
    for (double y = -kR; y <= kR; y += a)
      for (double z = -kR; z <= kR; z += a) {
        if (x * x + y * y + z * z > (kR - kd / 2) * (kR - kd / 2)) continue;
        if (y > h + std::tan(beta) * x + slope_z * z) continue;
        b.x.insert(b.x.end(), {x, y, z});
        b.v.insert(b.v.end(), {vx, 0.0, 0.0});
        b.species.push_back(0);
      }
  // a wall particle above the surface: must be ignored
  b.x.insert(b.x.end(), {0.0, 0.018, 0.0});
  b.v.insert(b.v.end(), {0.0, 0.0, 0.0});
  b.species.push_back(-1);
  return b;
}

FreeSurfaceFitOptions Options(double h) {
  FreeSurfaceFitOptions o;
  o.tumbler.shape = TumblerShape::kSphere;
  o.tumbler.diameter = 2 * kR;
  o.particle_diameter = kd;
  o.level = h;
  return o;
}

TEST(FreeSurface, RecoversTheTiltOfASyntheticBed) {
  for (double beta_deg : {0.0, 23.0, 30.0, -12.0}) {
    const double beta = beta_deg * kPi / 180, h = -0.004;
    const Bed b = TiltedBed(h, beta, 0.05, -0.1);
    FrameView f;
    f.position = b.x;
    f.velocity = b.v;
    f.species = b.species;
    const FreeSurfaceFit fit = FitFreeSurface(f, Options(h));
    ASSERT_TRUE(fit.ok);
    // The top lattice point lies within one lattice step (d/4) below the plane in every column:
    // slope error ~ (d/4) / (chord) -> well under half a degree.
    EXPECT_NEAR(fit.angle * 180 / kPi, beta_deg, 0.5) << "beta " << beta_deg;
    EXPECT_NEAR(fit.slope_z, 0.05, 0.02) << "beta " << beta_deg;
    EXPECT_NEAR(fit.height, h, kd / 4) << "beta " << beta_deg;
    EXPECT_GT(fit.columns, 20);
    EXPECT_DOUBLE_EQ(fit.mean_vx, -0.1);
    EXPECT_LT(fit.rms, kd / 4);
  }
}

TEST(FreeSurface, BadOptionsAreInputErrors) {
  FrameView f;
  FreeSurfaceFitOptions o = Options(0.0);
  o.particle_diameter = 0;
  EXPECT_THROW(FitFreeSurface(f, o), InputError);
  const FreeSurfaceFit empty = FitFreeSurface(f, Options(0.0));
  EXPECT_FALSE(empty.ok);
  EXPECT_EQ(empty.columns, 0);
}

TEST(FreeSurface, ObserverReportsTheAngleInTheSenseOfRotation) {
  for (double rpm : {30.0, -30.0}) {
    TumblerKeys k;
    k.tumbler.shape = TumblerShape::kSphere;
    k.tumbler.diameter = 2 * kR;
    k.fill = 0.3;
    k.rpm = rpm;
    k.particle_diameter = kd;
    const ObserverContext ctx = ObserverContext::FromKeys(k, 1e-5, {});
    // omega > 0 raises the bed at +x; omega < 0 at -x
    const double beta = (rpm > 0 ? 1 : -1) * 25.0 * kPi / 180;
    const Bed b = TiltedBed(ctx.level, beta, 0.0, rpm > 0 ? -0.1 : 0.1);
    auto obs = MakeFreeSurfaceObserver(ctx);
    EXPECT_NEAR(obs->sampling().interval, 0.1, 1e-12);  // T/20 at 30 rpm
    for (int i = 0; i < 3; ++i) {
      ObservedFrame of;
      of.time = 0.1 * i;
      of.frame.position = b.x;
      of.frame.velocity = b.v;
      of.frame.species = b.species;
      obs->Observe(of);
    }
    const ObservationTable t = obs->Finish().tables.at(0);
    EXPECT_EQ(t.name, "free_surface");
    ASSERT_EQ(t.rows(), 3u);
    for (std::size_t r = 0; r < 3; ++r) {
      EXPECT_NEAR(t.Real("angle")[r], 25.0 * kPi / 180, 0.5 * kPi / 180) << "rpm " << rpm;
      EXPECT_NEAR(t.Real("surface_vx")[r], -0.1, 1e-12) << "downhill is negative in both senses";
      EXPECT_NEAR(t.Real("height")[r], ctx.level + kd / 2, kd / 4);
    }
  }
}

}  // namespace
}  // namespace tumbler::sim
