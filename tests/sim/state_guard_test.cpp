// StateGuard (state_guard.h): passes ordinary states, and names the step, the particle and the
// cause of the first non-finite or non-integrable one.
#include "tumbler/sim/state_guard.h"

#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine_fixtures.h"
#include "tumbler/core/error.h"

namespace tumbler::sim {
namespace {

using namespace testing;
using ::testing::HasSubstr;

struct Pair {
  Model m;
  State s;
};

Pair TwoBeads(double v0) {
  Pair p;
  p.m = MaterialModel(0.9, 0.0, 2e-6);
  AddSphere(p.m, kD, kRho);
  AddSphere(p.m, kD, kRho);
  ValidateModel(p.m);
  p.s = MakeState(p.m, {-kD, 0, 0, kD, 0, 0}, {v0, 0, 0, -v0, 0, 0});
  return p;
}

std::string Refusal(StateGuard& g, const State& s) {
  try {
    g.Check(s, "scene.toml", "; nothing was written");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StateGuard, PassesACollision) {
  Pair p = TwoBeads(0.5);
  StateGuard g(p.m);
  for (int k = 0; k < 20; ++k) {
    StepN(p.m, p.s, 100);
    EXPECT_EQ(Refusal(g, p.s), "") << "step " << p.s.step;
  }
}

TEST(StateGuard, NamesStepParticleAndQuantity) {
  Pair p = TwoBeads(0.5);
  StateGuard g(p.m);
  StepN(p.m, p.s, 10);
  EXPECT_EQ(Refusal(g, p.s), "");
  StepN(p.m, p.s, 10);
  p.s.v[3 * p.s.slot_of[1] + 2] = std::nan("");
  const std::string why = Refusal(g, p.s);
  EXPECT_THAT(why, HasSubstr("scene.toml: step 20 (all finite at step 10): particle 1: velocity is"));
  EXPECT_THAT(why, HasSubstr("nothing was written"));
  p.s.v[3 * p.s.slot_of[1] + 2] = 0.0;
  p.s.x[3 * p.s.slot_of[0]] = INFINITY;
  EXPECT_THAT(Refusal(g, p.s), HasSubstr("particle 0: position is [inf"));
}

TEST(StateGuard, TooFastToIntegrateIsCaughtBeforeItOverflows) {
  Pair p = TwoBeads(0.5);
  StateGuard g(p.m);
  p.s.v[3 * p.s.slot_of[0]] = 2.0 * kD / p.m.dt;  // two diameters per step: finite, not integrable
  const std::string why = Refusal(g, p.s);
  EXPECT_THAT(why, HasSubstr("particle 0: speed"));
  EXPECT_THAT(why, HasSubstr("2 diameters in one step"));
  EXPECT_THAT(why, HasSubstr("cause: velocity"));
  p.s.v[3 * p.s.slot_of[0]] = 0.4 * kD / p.m.dt;  // under one diameter: fine
  EXPECT_EQ(Refusal(g, p.s), "");
}

TEST(StateGuard, HugeGravityIsNamed) {
  Pair p = TwoBeads(0.0);
  p.m.gravity = Eigen::Vector3d(0, -1e308, 0);
  StateGuard g(p.m);
  StepN(p.m, p.s, 3);
  EXPECT_THAT(Refusal(g, p.s), HasSubstr("cause: gravity"));
}

}  // namespace
}  // namespace tumbler::sim
