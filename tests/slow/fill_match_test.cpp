// [fill] match_level on a real settle (about 15 s on one thread, so in the slow suite): a D = 4 cm
// sphere half full of Table I beads.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "tumbler/sim/fill.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

// A settled bed of packing_fraction's count stands above the level the fill predicts (its real
// packing is below 0.6); with [fill] match_level the refill puts the achieved fill within
// [fill] fill_tolerance (0.01) of the requested one (at D = 4 cm a settle-to-settle spread of
// ~0.007 in fill: 0.2 mm of level).
TEST(Fill, MatchLevelRefillsToThePredictedLevel) {
  const std::string base =
      "seed = 3\n[material]\ndensity = 1308.0\nfriction = 0.7\nrestitution = 0.87\ncollision_time = 1e-4\n"
      "[tumbler]\nshape = \"sphere\"\ndiameter = 0.04\nrpm = 30.0\nfill = 0.5\n[particles]\ndiameter = 0.002\n"
      "[integration]\nsteps_per_collision = 10\nduration = 0.01\n[fill]\nsettle_speed = 0.02\n"
      "settle_max_time = 0.4\n";
  const double d = 0.002;
  const FilledBed plain = SettleToFill(ParseScene(base, "s.toml"), 1, {});
  EXPECT_EQ(plain.fill.settles, 1);
  EXPECT_EQ(plain.fill.beads, plain.fill.initial_beads);
  EXPECT_GT(plain.fill.level - plain.fill.predicted_level, 0.25 * d);  // the bed stands higher
  EXPECT_GT(plain.fill.achieved_fill, 0.51);
  EXPECT_LT(plain.fill.packing, 0.6);
  EXPECT_GT(plain.fill.tops, plain.fill.level);  // the bead tops overstate the surface

  const FilledBed matched = SettleToFill(ParseScene(base + "match_level = true\n", "s.toml"), 1, {});
  std::printf("packing count %zu beads: achieved fill %.4f (packing %.3f); matched: %zu beads after %d settles: %.4f\n",
              plain.fill.beads, plain.fill.achieved_fill, plain.fill.packing, matched.fill.beads, matched.fill.settles,
              matched.fill.achieved_fill);
  EXPECT_TRUE(matched.fill.within_tolerance);
  EXPECT_GE(matched.fill.settles, 2);
  EXPECT_LT(matched.fill.beads, matched.fill.initial_beads);
  EXPECT_NEAR(matched.fill.achieved_fill, 0.5, 0.01);
  EXPECT_NEAR(matched.fill.level, matched.fill.predicted_level, 0.2 * d);
  EXPECT_EQ(matched.state.n_moving, static_cast<int>(matched.fill.beads));
  EXPECT_EQ(matched.state.warnings.total(), 0) << matched.state.warnings.Describe();
}

}  // namespace
}  // namespace tumbler::sim
