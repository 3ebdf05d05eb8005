// Passes observer on synthetic frames with a known truth: beads moved by hand in solid-body
// rotation through the bed arc, then a prescribed jump dz(z) along the surface chord (the
// "flowing layer"); the observer must give back exactly z, dz and n = 1 per consecutive stay,
// and nothing for a bead deeper than 0.75 d from the wall or for a wall particle.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/observe_synthetic.h"
#include "tumbler/core/geometry.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim {
namespace {

constexpr double kR = 0.02, kd = 0.002, kFill = 0.3;
constexpr double kOmega = std::numbers::pi;  // 30 rpm, T = 2 s
constexpr double kT = 2.0;

ObserverContext Context() { return synthetic::SphereContext(kR, kd, kFill); }

double Dz(double z) { return -0.2 * z + 0.001; }  // m: poleward/equatorward by position

// `fixed_bead`: a wall particle, centre ON the sphere's wall (the start of a rough wall): the
// beads touch its inner surface, d/2 further in.
synthetic::Beads MakeBeads(const ObserverContext& ctx, double t_end, bool fixed_bead = true) {
  synthetic::Beads s;
  const double zs[] = {-0.012, -0.006, 0.0, 0.004, 0.010};
  for (int i = 0; i < 5; ++i)  // at the wall: centre 0.4 d from it
    s.Add(synthetic::MakePath(kR, ctx.level, kOmega, zs[i], -0.3 + 0.2 * i, 0.4 * kd, 0.1 * kT, Dz, t_end),
          i == 2 ? kSpeciesLight : kSpeciesDark);
  // Deeper bead (1.5 d from the wall): stays and flows, but is not a surface particle.
  s.Add(synthetic::MakePath(kR, ctx.level, kOmega, 0.003, 0.1, 1.5 * kd, 0.1 * kT, Dz, t_end), kSpeciesDark);
  // Wall particle (species -1): fixed on the wall, rotating with it; must be ignored.
  if (fixed_bead)
    s.Add(synthetic::MakePath(kR, ctx.level, kOmega, -0.002, 0.0, 0.0, 0.1 * kT, Dz, t_end), kSpeciesWall);
  return s;
}

TEST(ObservePasses, ExactDzZAndOnePassPerConsecutiveStay) {
  const ObserverContext ctx = Context();
  ASSERT_LT(ctx.level, 0.0);
  const double t_end = 5 * kT;
  const synthetic::Beads s = MakeBeads(ctx, t_end);
  auto obs = MakePassesObserver(ctx);
  EXPECT_EQ(obs->name(), "passes");
  EXPECT_NEAR(obs->sampling().interval, 0.02 * kT, 1e-12);
  const double dt = kT / 100;
  synthetic::Feed(*obs, s, dt, t_end);
  const Observations out = obs->Finish();
  ASSERT_GE(out.tables.size(), 1u);
  const ObservationTable& t = out.tables[0];
  std::string why;
  ASSERT_TRUE(t.IsValid(&why)) << why;
  EXPECT_EQ(t.name, "passes");
  // The schema `tumbler track` writes (imaging PassesTable), in order, then the slide in the bed.
  const char* cols[] = {"z", "dz", "n_passes", "t_first", "t_second", "id", "cycles", "dz_stay"};
  ASSERT_EQ(t.columns.size(), 8u);
  for (int c = 0; c < 8; ++c) EXPECT_EQ(t.columns[c].name, cols[c]);
  EXPECT_EQ(t.Find("z")->unit, "m");
  EXPECT_EQ(t.Find("n_passes")->type, ColumnType::kInt64);
  // The wall the beads touch: the fixed bead's centre is on the geometric wall (wall distance
  // 0) and, with no diameters stored, its radius is d/2: the inner surface is 0.5 d = 1 mm in.
  ASSERT_TRUE(t.attributes.count("wall_offset"));
  EXPECT_NEAR(std::stod(t.attributes.at("wall_offset")), 0.5 * kd, 1e-15);

  // Truth: for each wall bead, every pair of consecutive complete stays. A stay completes when
  // a flowing sample follows it before t_end; the first one (under way at t = 0) is unseen.
  std::size_t expected_rows = 0;
  for (int i = 0; i < 5; ++i) {
    std::vector<const synthetic::Segment*> st = s.paths[i].CompleteStays(t_end - dt);
    ASSERT_GE(st.size(), 3u);
    expected_rows += st.size() - 1;
    for (std::size_t k = 0; k + 1 < st.size(); ++k) {
      bool found = false;
      for (std::size_t r = 0; r < t.rows(); ++r) {
        if (t.Integer("id")[r] != i || std::abs(t.Real("t_first")[r] - st[k]->t0) > dt) continue;
        found = true;
        EXPECT_DOUBLE_EQ(t.Real("z")[r], st[k]->z) << "bead " << i << " pass " << k;
        EXPECT_NEAR(t.Real("dz")[r], Dz(st[k]->z), 1e-15) << "bead " << i << " pass " << k;
        EXPECT_NEAR(t.Real("dz")[r], st[k + 1]->z - st[k]->z, 1e-15);
        EXPECT_NEAR(t.Real("dz_stay")[r], 0.0, 1e-15);  // the synthetic bed holds z during a stay
        EXPECT_EQ(t.Integer("n_passes")[r], 1);
        EXPECT_NEAR(t.Real("t_second")[r], st[k + 1]->t0, dt);
        // cycles ~ (stay + flow) / tau; the flow adds t_fl / tau
        EXPECT_GT(t.Real("cycles")[r], 1.0);
        EXPECT_LT(t.Real("cycles")[r], 1.6);
      }
      EXPECT_TRUE(found) << "bead " << i << " pass " << k;
    }
  }
  EXPECT_EQ(t.rows(), expected_rows);
  // wall_residence: every complete wall stay followed by another: tau/T = phi_b / pi of its
  // slice, tau_fl/T = 0.1, each within one sample (midpoint boundaries)
  ASSERT_EQ(out.tables.size(), 2u);
  const ObservationTable& wr = out.tables[1];
  EXPECT_EQ(wr.name, "wall_residence");
  EXPECT_EQ(wr.rows(), expected_rows + 5);  // every closed stay; the last of each bead: no tau_fl
  int no_next = 0;
  for (std::size_t r = 0; r < wr.rows(); ++r) {
    const double z = wr.Real("z")[r];
    const double rho = std::sqrt((kR - 0.4 * kd) * (kR - 0.4 * kd) - z * z);
    EXPECT_NEAR(wr.Real("tau_over_T")[r], TauOverT(rho, ctx.level), dt / kT + 1e-12) << "row " << r;
    if (std::isnan(wr.Real("tau_fl_over_T")[r])) {
      ++no_next;
      continue;
    }
    EXPECT_NEAR(wr.Real("tau_fl_over_T")[r], 0.1, dt / kT + 1e-12) << "row " << r;
    EXPECT_LT(wr.Integer("id")[r], 5);
  }
  EXPECT_EQ(no_next, 5);
  std::printf("passes observer: %zu rows (truth %zu) from 5 wall beads over 5 rotations\n", t.rows(), expected_rows);
  for (std::int64_t id : t.Integer("id")) EXPECT_LT(id, 5) << "deep bead or wall particle counted";
}

TEST(ObservePasses, WithoutVelocitiesFromDisplacements) {
  // Imported dumps may lack velocities: the solid-body test falls back to the displacement
  // between frames (rotation by omega dt); the same truth comes out.
  const ObserverContext ctx = Context();
  const double t_end = 4 * kT, dt = kT / 100;
  const synthetic::Beads s = MakeBeads(ctx, t_end);
  auto obs = MakePassesObserver(ctx);
  synthetic::Feed(*obs, s, dt, t_end, /*with_velocity=*/false);
  const ObservationTable t = obs->Finish().tables.at(0);
  ASSERT_GT(t.rows(), 8u);
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const double z = t.Real("z")[r];
    // entry z is taken at the first in-bed sample; with displacements that sample may be the
    // one after the entry, still in the same stay (z constant in solid-body rotation)
    EXPECT_NEAR(t.Real("dz")[r], Dz(z), 1e-12) << "row " << r;
  }
}

TEST(ObservePasses, SmoothWallMeasuresFromTheGeometricWall) {
  // The same beads without the fixed one: nothing to touch but the geometric wall, offset 0;
  // the 0.4 d beads are still within 0.75 d of it, so the same passes come out.
  const ObserverContext ctx = Context();
  const double t_end = 3 * kT, dt = kT / 100;
  auto obs = MakePassesObserver(ctx);
  synthetic::Feed(*obs, MakeBeads(ctx, t_end, /*fixed_bead=*/false), dt, t_end);
  const ObservationTable t = obs->Finish().tables.at(0);
  ASSERT_TRUE(t.attributes.count("wall_offset"));
  EXPECT_EQ(std::stod(t.attributes.at("wall_offset")), 0.0);
  std::size_t expected_rows = 0;
  const synthetic::Beads truth = MakeBeads(ctx, t_end, false);
  for (int i = 0; i < 5; ++i) expected_rows += truth.paths[i].CompleteStays(t_end - dt).size() - 1;
  EXPECT_EQ(t.rows(), expected_rows);
  for (std::int64_t id : t.Integer("id")) EXPECT_LT(id, 5) << "the 1.5 d bead counted";
}

TEST(ObservePasses, WallDistanceOfEachShape) {
  TumblerGeometry s;
  s.shape = TumblerShape::kSphere;
  s.diameter = 0.04;
  EXPECT_NEAR(WallDistance(s, 0.0, -0.019, 0.0), 0.001, 1e-15);
  EXPECT_NEAR(WallDistance(s, 0.0, 0.0, 0.015), 0.005, 1e-15);
  TumblerGeometry c;
  c.shape = TumblerShape::kCylinder;
  c.diameter = 0.04;
  c.width = 0.1;
  EXPECT_NEAR(WallDistance(c, 0.0, -0.018, 0.0), 0.002, 1e-15);
  EXPECT_NEAR(WallDistance(c, 0.0, 0.0, 0.049), 0.001, 1e-15);
  TumblerGeometry k;  // slope (De - Dp)/(2W) = 1: the cone's normal is at 45 deg
  k.shape = TumblerShape::kDoubleCone;
  k.equator_diameter = 0.1;
  k.pole_diameter = 0.02;
  k.width = 0.08;
  // at z = 0.01, r = 0.05 - 0.01 = 0.04; a point at rho = 0.03 is 0.01 / sqrt(2) from the cone
  EXPECT_NEAR(WallDistance(k, 0.03, 0.0, 0.01), 0.01 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(WallDistance(k, 0.0, 0.0, 0.039), 0.001, 1e-15);
}

}  // namespace
}  // namespace tumbler::sim
