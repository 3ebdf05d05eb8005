// --vary parsing and the scene of one evaluation.
#include "tumbler/material/vary.h"

#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::material {
namespace {

constexpr const char* kScene = R"(seed = 3
[material]
density = 1308.0
friction = 0.7   # comment
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"
diameter = 0.03
rpm = 30.0
fill = 0.3
[particles]
diameter = 0.002
[integration]
steps_per_collision = 10
duration = 1.0
)";

std::string ErrorOf(const std::string& text) {
  try {
    ParseVary(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Vary, ParsesARange) {
  const VaryRange r = ParseVary("restitution=0.4:0.95");
  EXPECT_EQ(r.key, "restitution");
  EXPECT_DOUBLE_EQ(r.lo, 0.4);
  EXPECT_DOUBLE_EQ(r.hi, 0.95);
}

TEST(Vary, RefusesWithOneLine) {
  EXPECT_NE(ErrorOf("density=1000:2000").find("not a material key a fit can vary"), std::string::npos);
  EXPECT_NE(ErrorOf("friction=0.3").find("expected KEY=LO:HI"), std::string::npos);
  EXPECT_NE(ErrorOf("friction=0.9:0.3").find("LO must be below HI"), std::string::npos);
  EXPECT_NE(ErrorOf("friction=a:1").find("'a' is not a number"), std::string::npos);
  EXPECT_NE(ErrorOf("restitution=0.4:1.2").find("outside the valid range"), std::string::npos);
  EXPECT_NE(ErrorOf("restitution=0:0.9").find("outside the valid range"), std::string::npos);
  EXPECT_NE(ErrorOf("friction=-0.1:0.5").find("outside the valid range"), std::string::npos);
  EXPECT_EQ(ErrorOf("friction=0:1"), "");
}

TEST(Vary, EvaluationSceneSetsTheKeysTheBudgetAndTheObservers) {
  EvaluationSetup setup;
  setup.rotations = 2.5;
  setup.seed = 77;
  setup.passes = true;
  setup.repose = true;
  const std::string text = EvaluationSceneText(
      kScene, "s.toml", {ParseVary("friction=0.1:1"), ParseVary("restitution=0.2:0.9")}, {0.45, 0.6}, setup);
  const sim::Scene s = sim::ParseScene(text, "s.toml");
  EXPECT_DOUBLE_EQ(s.material.contact.friction, 0.45);
  EXPECT_DOUBLE_EQ(*s.material.contact.restitution, 0.6);
  EXPECT_EQ(s.seed, 77u);
  ASSERT_TRUE(s.integration.rotations.has_value());
  EXPECT_DOUBLE_EQ(*s.integration.rotations, 2.5);
  EXPECT_FALSE(s.integration.duration.has_value());
  EXPECT_TRUE(s.observe.passes);
  EXPECT_TRUE(s.observe.repose);
  EXPECT_FALSE(s.observe.residence);  // nothing else is switched on
}

TEST(Vary, EvaluationSceneRefusesAnExplicitScene) {
  EXPECT_THROW(EvaluationSceneText("[[particle]]\nposition = [0, 0, 0]\n", "e.toml", {}, {}, {}), InputError);
  EXPECT_THROW(EvaluationSceneText("not = toml = at all", "e.toml", {}, {}, {}), InputError);
}

}  // namespace
}  // namespace tumbler::material
