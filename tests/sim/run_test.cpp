// RunScene on tiny inline scenes: the collision realises e, snapshots land where asked, /meta
// says what was active and which contact pair was used, bad options leave nothing behind.
#include "tumbler/sim/run.h"

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/scene_loader.h"
#include "tumbler/sim/step.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

std::string TwoSpheres(double friction) {
  return "gravity = [0.0, 0.0, 0.0]\n[material]\ndensity = 1308.0\nfriction = " + std::to_string(friction) +
         "\nrestitution = 0.87\ncollision_time = 1e-4\n[integration]\nsteps_per_collision = 50\n"
         "duration = 0.004\n[[particle]]\nposition = [-0.0015, 0.0, 0.0]\nvelocity = [0.5, 0.0, 0.0]\n"
         "diameter = 0.002\n[[particle]]\nposition = [0.0015, 0.0, 0.0]\nvelocity = [-0.5, 0.0, 0.0]\n"
         "diameter = 0.002\n[output]\nsnapshot_interval = 5e-4\n";
}

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Run, HeadOnCollisionRealisesRestitution) {
  const Scene scene = ParseScene(TwoSpheres(0.0), "two.toml");
  RunOptions opt;
  opt.output = Dir("run_two") / "two.h5";
  State st;
  const RunSummary s = RunScene(scene, opt, &st);
  ASSERT_TRUE(s.completed);
  EXPECT_EQ(s.steps, 2000);
  EXPECT_EQ(s.particles, 2);
  EXPECT_EQ(s.warnings.total(), 0);
  const Eigen::Vector3d v0 = ById(st, st.v, 0), v1 = ById(st, st.v, 1);
  // Rebound at e x approach speed; momentum zero. (The engine's own tests hold the issue's
  // 0.5 % at dt = t_c/50; through the run we allow 1 %: this checks the scene -> model path.)
  EXPECT_NEAR((v1.x() - v0.x()) / 1.0, 0.87, 0.87 * 0.01);
  EXPECT_NEAR(v0.x() + v1.x(), 0.0, 1e-15);
  // snapshots at t = 0, every 5e-4 s, the last at 0.004 s: 9 frames
  StoreReader rd(opt.output);
  EXPECT_EQ(rd.frame_count(), 9u);
  EXPECT_NEAR(rd.times().back(), 0.004, 1e-12);
  EXPECT_EQ(rd.steps().back(), 2000);
  EXPECT_EQ(rd.meta().source, scene.source_text);
  const auto& ex = rd.meta().extra;
  ASSERT_TRUE(ex.count("contact_source"));
  EXPECT_EQ(ex.at("contact_source"), "collision_time+restitution");
  for (const std::string& e : rd.meta().effects) EXPECT_NE(e, "tangential_history");
  EXPECT_TRUE(fs::exists(fs::path(opt.output).replace_extension(".xdmf")));
}

TEST(Run, FrictionSwitchesTheHistoryOn) {
  RunOptions opt;
  opt.output = Dir("run_two_mu") / "two.h5";
  const RunSummary s = RunScene(ParseScene(TwoSpheres(0.5), "two.toml"), opt);
  bool history = false;
  for (const std::string& e : s.effects) history |= e == "tangential_history";
  EXPECT_TRUE(history);
}

TEST(Run, BadOptionsLeaveNoFile) {
  const Scene scene = ParseScene(TwoSpheres(0.0), "two.toml");
  const fs::path d = Dir("run_bad");
  RunOptions opt;
  opt.output = d / "two.h5";
  opt.threads = 0;
  EXPECT_THROW(RunScene(scene, opt), InputError);
  opt.threads = 1;
  opt.output = d / "no_such_folder" / "two.h5";
  EXPECT_THROW(RunScene(scene, opt), InputError);
  EXPECT_TRUE(fs::is_empty(d));
}

TEST(Run, ProgressIsReported) {
  const Scene scene = ParseScene(TwoSpheres(0.0), "two.toml");
  RunOptions opt;
  opt.output = Dir("run_progress") / "two.h5";
  opt.progress_interval = 1e-6;
  int calls = 0;
  double last_time = -1;
  opt.progress = [&](const Progress& p) {
    ++calls;
    EXPECT_GE(p.time, last_time);
    last_time = p.time;
    EXPECT_FALSE(p.Line().empty());
  };
  RunScene(scene, opt);
  EXPECT_GT(calls, 2);
}

}  // namespace
}  // namespace tumbler::sim
