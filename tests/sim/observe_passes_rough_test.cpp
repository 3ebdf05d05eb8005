// Passes observer at a ROUGH wall (a monolayer of fixed beads, species kSpeciesWall, centres on
// the geometric wall): the paper's surface particles are the beads whose centres lie within
// 0.75 d of the wall they touch, i.e. of the monolayer's inner surface, d/2 inside the
// geometric wall. Synthetic truth (beads moved by hand, tests/sim/observe_synthetic.h): a bead
// resting on the monolayer (centre 1.0 d from the geometric wall = 0.5 d from the inner surface)
// is a surface particle and gives back its exact dz; a bead one layer further in (1.6 d; 1.1 d
// from the inner surface) is not. Without the wall beads (a smooth wall) the 1.0 d bead is not at
// the wall either. (Before the fix the observer measured from the geometric wall: a real
// rough-wall run, bench/drift_crosscheck.sh WALL=rough, had 0 passes.)
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/observe_synthetic.h"
#include "tumbler/core/geometry.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim {
namespace {

constexpr double kR = 0.02, kd = 0.002;
constexpr double kOmega = 3.14159265358979323846;  // 30 rpm
constexpr double kT = 2.0;

ObserverContext Context() { return synthetic::SphereContext(kR, kd, 0.3); }

double Dz(double z) { return -0.2 * z + 0.001; }  // m

// Bead 0: on the monolayer (1.0 d from the geometric wall); bead 1: 1.6 d; then, with
// `rough`, 6 wall beads on the geometric wall.
synthetic::Beads Make(const ObserverContext& ctx, bool rough, double t_end) {
  synthetic::Beads b;
  b.Add(synthetic::MakePath(kR, ctx.level, kOmega, 0.006, -0.2, 1.0 * kd, 0.1 * kT, Dz, t_end), kSpeciesDark);
  b.Add(synthetic::MakePath(kR, ctx.level, kOmega, -0.004, 0.1, 1.6 * kd, 0.1 * kT, Dz, t_end), kSpeciesDark);
  if (rough)
    for (int i = 0; i < 6; ++i)
      b.Add(synthetic::MakePath(kR, ctx.level, kOmega, -0.01 + 0.004 * i, 0.3 * i, 0.0, 0.1 * kT, Dz, t_end),
            kSpeciesWall);
  return b;
}

Observations Observe(const synthetic::Beads& b, double t_end) {
  auto obs = MakePassesObserver(Context());
  synthetic::Feed(*obs, b, kT / 100, t_end);
  return obs->Finish();
}

TEST(ObservePassesRoughWall, BeadOnTheMonolayerIsASurfaceParticle) {
  const ObserverContext ctx = Context();
  const double t_end = 5 * kT;
  const synthetic::Beads b = Make(ctx, true, t_end);
  const Observations out = Observe(b, t_end);
  ASSERT_GE(out.tables.size(), 1u);
  const ObservationTable& t = out.tables[0];
  ASSERT_EQ(t.name, "passes");
  ASSERT_TRUE(t.attributes.count("wall_offset"));
  EXPECT_NEAR(std::stod(t.attributes.at("wall_offset")), 0.5 * kd, 1e-12);  // wall beads' radius
  const std::vector<const synthetic::Segment*> st = b.paths[0].CompleteStays(t_end - kT / 100);
  ASSERT_GE(st.size(), 3u);
  ASSERT_EQ(t.rows(), st.size() - 1) << "the bead resting on the monolayer is at the wall";
  for (std::size_t r = 0; r < t.rows(); ++r) {
    EXPECT_EQ(t.Integer("id")[r], 0) << "only bead 0 (the 1.6 d bead and the wall beads are not surface particles)";
    EXPECT_DOUBLE_EQ(t.Real("z")[r], st[r]->z);
    EXPECT_NEAR(t.Real("dz")[r], Dz(st[r]->z), 1e-15);
  }
}

TEST(ObservePassesRoughWall, SmoothWallMeasuresFromTheGeometricWall) {
  const ObserverContext ctx = Context();
  const double t_end = 5 * kT;
  const Observations out = Observe(Make(ctx, false, t_end), t_end);
  const ObservationTable& t = out.tables[0];
  EXPECT_EQ(t.rows(), 0u) << "1.0 d from a smooth wall is not within 0.75 d";
  EXPECT_EQ(std::stod(t.attributes.at("wall_offset")), 0.0);
}

}  // namespace
}  // namespace tumbler::sim
