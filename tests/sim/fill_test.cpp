// Filling: N from f, phi and the volumes; sites without overlaps inside the tumbler; tracer,
// band, rough wall only when asked; a settled bed's level against core geometry.
#include "tumbler/sim/fill.h"

#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/sim/scene_loader.h"
#include "tumbler/sim/step.h"

namespace tumbler::sim {
namespace {

constexpr double kPi = std::numbers::pi;

std::string Scene2cm(const std::string& extra_particles = "", const std::string& wall = "smooth", double mu = 0.7) {
  return "seed = 2\n[material]\ndensity = 1308.0\nfriction = " + std::to_string(mu) +
         "\nrestitution = 0.87\ncollision_time = 1e-4\n[tumbler]\nshape = \"sphere\"\ndiameter = "
         "0.02\nrpm = 30.0\nfill = 0.3\nwall = \"" +
         wall + "\"\n[particles]\ndiameter = 0.002\n" + extra_particles +
         "[fill]\nsettle_speed = 0.01\nsettle_max_time = 0.3\n[integration]\n"
         "steps_per_collision = 10\nduration = 0.01\n";
}

double MinDistance(const std::vector<Eigen::Vector3d>& p) {
  double m = 1e300;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) m = std::min(m, (p[i] - p[j]).norm());
  return m;
}

TEST(Fill, SitesInsideWithoutOverlapForEveryShape) {
  const double d = 0.002;
  TumblerGeometry sphere;
  sphere.shape = TumblerShape::kSphere;
  sphere.diameter = 0.04;
  // N = f phi V / Vp = 0.3 * 0.6 * (0.04 / 0.002)^3 = 1440
  const auto s = LatticeSites(sphere, d, 0.55 * d, 1440, 1, nullptr);
  ASSERT_EQ(s.size(), 1440u);
  for (const auto& p : s) EXPECT_LE(p.norm(), 0.02 - 0.55 * d + 1e-15);
  EXPECT_GE(MinDistance(s), d);

  TumblerGeometry cone;
  cone.shape = TumblerShape::kDoubleCone;
  cone.equator_diameter = 0.05;
  cone.pole_diameter = 0.02;
  cone.width = 0.04;
  const auto c = LatticeSites(cone, d, 0.55 * d, 1000, 1, nullptr);
  ASSERT_EQ(c.size(), 1000u);
  const double W = 0.02, re = 0.025, rp = 0.01, slope = (re - rp) / W;
  for (const auto& p : c) {
    EXPECT_LE(std::abs(p.z()), W - 0.55 * d + 1e-15);
    const double r = std::hypot(p.x(), p.y());
    // perpendicular distance to the cone surface >= margin
    EXPECT_GE((re - slope * std::abs(p.z()) - r) / std::sqrt(1 + slope * slope), 0.55 * d - 1e-15);
  }
  EXPECT_GE(MinDistance(c), d);

  TumblerGeometry cyl;
  cyl.shape = TumblerShape::kCylinder;
  cyl.diameter = 0.03;
  cyl.width = 0.02;
  const auto y = LatticeSites(cyl, d, 0.55 * d, 500, 1, nullptr);
  for (const auto& p : y) {
    EXPECT_LE(std::hypot(p.x(), p.y()), 0.015 - 0.55 * d + 1e-15);
    EXPECT_LE(std::abs(p.z()), 0.01 - 0.55 * d + 1e-15);
  }
  EXPECT_GE(MinDistance(y), d);
  // Lowest sites first: the bed starts at the bottom.
  EXPECT_LT(s.front().y(), -0.015);
  // Too many beads: a clear error, not an overlapping pack.
  EXPECT_THROW(LatticeSites(sphere, d, 0.55 * d, 7000, 1, nullptr), InputError);
}

TEST(Fill, EffectsOnlyWhenAsked) {
  const BuiltScene plain = BuildScene(ParseScene(Scene2cm(), "s.toml"), 1);
  EXPECT_EQ(plain.n_bed, 180);  // 0.3 * 0.6 * 1000
  EXPECT_EQ(plain.n_wall_particles, 0);
  EXPECT_EQ(plain.tracer_id, -1);
  for (const std::string& e : plain.effects) {
    EXPECT_NE(e, "band");
    EXPECT_NE(e, "tracer");
    EXPECT_NE(e, "rough_wall");
  }
  const BuiltScene frictionless = BuildScene(ParseScene(Scene2cm("", "smooth", 0.0), "s.toml"), 1);
  for (const std::string& e : frictionless.effects) EXPECT_NE(e, "tangential_history");

  const BuiltScene t = BuildScene(ParseScene(Scene2cm("tracer_diameter = 0.003\n", "rough"), "s.toml"), 1);
  EXPECT_EQ(t.n_bed, 181);
  ASSERT_GE(t.tracer_id, 0);
  EXPECT_EQ(t.model.species[t.tracer_id], kSpeciesTracer);
  EXPECT_DOUBLE_EQ(t.model.radius[t.tracer_id], 0.0015);
  EXPECT_GT(t.n_wall_particles, 100);
  EXPECT_EQ(t.model.fixed[t.model.n - 1], 1);
  // No initial overlap between moving beads (tracer included).
  for (int i = 0; i < t.n_bed; ++i)
    for (int j = i + 1; j < t.n_bed; ++j) {
      const Eigen::Vector3d a(&t.x0[3 * i]), b(&t.x0[3 * j]);
      EXPECT_GE((a - b).norm(), t.model.radius[i] + t.model.radius[j]) << i << " " << j;
    }
}

// A rough wall of half-size beads: their radius, about 4x as many (spacing one wall-bead
// diameter on the same wall area), the backstop half a wall bead out, and no bed bead overlapping
// one; the key is refused on a smooth wall.
TEST(Fill, RoughWallOfSmallerBeads) {
  const BuiltScene dflt = BuildScene(ParseScene(Scene2cm("", "rough"), "s.toml"), 1);
  std::string text = Scene2cm("", "rough");
  text.replace(text.find("wall = \"rough\"\n"), 15, "wall = \"rough\"\nwall_bead_diameter = 0.001\n");
  const BuiltScene half = BuildScene(ParseScene(text, "s.toml"), 1);
  ASSERT_GT(dflt.n_wall_particles, 100);
  const double ratio = static_cast<double>(half.n_wall_particles) / dflt.n_wall_particles;
  EXPECT_GT(ratio, 3.5);
  EXPECT_LT(ratio, 4.6);
  EXPECT_DOUBLE_EQ(half.model.radius[half.model.n - 1], 0.0005);
  EXPECT_DOUBLE_EQ(dflt.model.radius[dflt.model.n - 1], 0.001);
  EXPECT_EQ(half.n_bed, dflt.n_bed);
  for (int i = 0; i < half.n_bed; ++i)
    for (int j = half.n_bed; j < half.model.n; ++j) {
      const Eigen::Vector3d a(&half.x0[3 * i]), b(&half.x0[3 * j]);
      ASSERT_GE((a - b).norm(), half.model.radius[i] + half.model.radius[j]) << i << " " << j;
    }
  std::string smooth = Scene2cm("", "smooth");
  smooth.replace(smooth.find("wall = \"smooth\"\n"), 16, "wall = \"smooth\"\nwall_bead_diameter = 0.001\n");
  try {
    ParseScene(smooth, "s.toml");
    ADD_FAILURE() << "a smooth wall with wall_bead_diameter was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("s.toml:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("wall_bead_diameter"), std::string::npos) << e.what();
  }
}

TEST(Fill, MeasureLevelOfAKnownFlatBed) {
  // A cubic lattice of spacing d whose top bead centres sit at y = -0.004: level = -0.004 + d/2.
  Model m;
  std::vector<double> x;
  const double d = 0.002;
  for (int i = -6; i <= 6; ++i)
    for (int k = -6; k <= 6; ++k)
      for (int j = 0; j < 3; ++j) {
        AddSphere(m, d, 1000.0);
        x.insert(x.end(), {i * d, -0.004 - j * d, k * d});
      }
  State s;
  s.n = s.n_moving = m.n;
  s.x = x;
  s.radius = m.radius;
  TumblerGeometry sphere;
  sphere.shape = TumblerShape::kSphere;
  sphere.diameter = 0.04;
  EXPECT_NEAR(MeasureLevel(s, s.n_moving, sphere, d), -0.004 + d / 2, 1e-15);
}

TEST(Fill, SettledBedMatchesGeometryAndBandCounts) {
  const Scene scene = ParseScene(Scene2cm("band = [-0.003, 0.001]\n"), "s.toml");
  BuiltScene b = BuildScene(scene, 1);
  State st = MakeState(b.model, b.x0, b.v0, b.w0);
  const SettleSummary ss = Settle(scene, b, st, {});
  EXPECT_TRUE(ss.converged);
  EXPECT_LT(ss.kinetic_per_particle, ss.threshold);
  EXPECT_EQ(st.warnings.total(), 0) << st.warnings.Describe();
  // core geometry's level for f = 0.3 in a 2 cm sphere (an independent computation)
  FreeSurfaceOptions fo;
  fo.fill = 0.3;
  EXPECT_DOUBLE_EQ(ss.predicted_level, SolveFreeSurface(Tumbler::Sphere(0.02), fo).level);
  // The bed's level is within 1.5 bead diameters of it (the settled packing of a 10-bead-wide
  // bed is not exactly phi = 0.6, and the measured level is the envelope of the top beads).
  EXPECT_NEAR(ss.level, ss.predicted_level, 1.5 * 0.002);
  // Band: exactly the beads with -0.003 < z < 0.001.
  int expect = 0;
  for (int s = 0; s < st.n_moving; ++s) expect += (st.x[3 * s + 2] > -0.003 && st.x[3 * s + 2] < 0.001);
  EXPECT_EQ(AssignBand(b.model, st, -0.003, 0.001), expect);
  EXPECT_GT(expect, 20);
}

// A cubic lattice of beads of diameter d (spacing d), columns at x, z = i d, k d for |i|, |k| <=
// span, `layers` layers with the top centres at y_top; `thinned` leaves out every other bead of
// the top layer.
State LatticeBed(double d, double y_top, int span, int layers, bool thinned = false) {
  Model m;
  std::vector<double> x;
  for (int i = -span; i <= span; ++i)
    for (int k = -span; k <= span; ++k)
      for (int j = 0; j < layers; ++j) {
        if (thinned && j == 0 && (i + k) % 2 != 0) continue;
        AddSphere(m, d, 1000.0);
        x.insert(x.end(), {i * d, y_top - j * d, k * d});
      }
  State s;
  s.n = s.n_moving = m.n;
  s.x = x;
  s.radius = m.radius;
  return s;
}

// The free surface the fill fraction means, on beds whose answer is known: a cubic lattice
// whose top layer's centres sit at y_t has its surface at y_t + d/2 (the layers tile the height,
// each holding pi/6 of its slab) and a packing of pi/6; the same lattice with every other bead
// of the top layer taken away holds half a layer less, so its surface is d/2 lower, while its
// bead tops (MeasureLevel) do not move.
TEST(Fill, BedLevelOfKnownLattices) {
  const double d = 0.002, y_top = -0.004;
  TumblerGeometry sphere;
  sphere.shape = TumblerShape::kSphere;
  sphere.diameter = 0.042;  // the central column |x|, |z| < R/3 = 3.5 d holds 7 x 7 lattice columns
  for (bool thinned : {false, true}) {
    const State s = LatticeBed(d, y_top, 8, 7, thinned);
    const BedLevel bl = MeasureBedLevel(s, s.n_moving, sphere, d, y_top + 0.3 * d);
    EXPECT_NEAR(bl.packing, kPi / 6.0, 0.02) << thinned;
    EXPECT_NEAR(bl.level, y_top + d / 2 - (thinned ? d / 2 : 0.0), 0.06 * d) << thinned;
    EXPECT_NEAR(bl.tops, y_top + d / 2, 1e-15) << thinned;
  }
}

// A shallow bed in a small sphere (D = 3 cm, surface 4.5 mm below the axis: f ~ 30 %): under the
// r/3 column the wall leaves the slab thinner than d, so the measure narrows the column; the level
// stays the lattice's own (y_t + d/2), not NaN.
TEST(Fill, BedLevelOfAShallowBedNarrowsTheColumn) {
  const double d = 0.002, y_top = -0.0055;
  TumblerGeometry sphere;
  sphere.shape = TumblerShape::kSphere;
  sphere.diameter = 0.03;
  const State s = LatticeBed(d, y_top, 4, 4);
  const BedLevel bl = MeasureBedLevel(s, s.n_moving, sphere, d, y_top + 0.8 * d);
  ASSERT_TRUE(std::isfinite(bl.level));
  EXPECT_LT(bl.column_half, 0.015 / 3.0 - 1e-9);
  EXPECT_GE(bl.column_half, 1.5 * d);
  // The slab over the deeper wall is 1-2 d thick, so the lattice's layers show more than in the
  // 3 d slab of the r/3 column: the level to 0.1 d (a random bed has no layers to show).
  EXPECT_NEAR(bl.level, y_top + d / 2, 0.1 * d);
  // Its 3 x 3 lattice columns (centres within |x|, |z| < a = 1.67 d) in the (2a)^2 column.
  EXPECT_NEAR(bl.packing, 9.0 * kPi / 6.0 * d * d / (4.0 * bl.column_half * bl.column_half), 0.03);
}

}  // namespace
}  // namespace tumbler::sim
