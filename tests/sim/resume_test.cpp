// A run stopped right after a checkpoint without committing its output (what a kill -9 leaves:
// RUN.h5.partial + RUN.h5.checkpoint) and resumed ends BITWISE identical to an uninterrupted
// run: final engine arrays and every snapshot frame, also when the resumed part runs on another
// number of threads (the bits do not depend on it).
#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/checkpoint.h"
#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"
#include "tumbler/sim/step.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

// 180 beads in a 2 cm sphere with friction (contact histories), a band, a short rotation.
std::string TinyScene(const char* wall, const char* friction = "0.7") {
  return std::string(R"(seed = 3
[material]
density = 1308.0
friction = )") +
         friction + R"(
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"
diameter = 0.02
rpm = 30.0
fill = 0.3
wall = ")" +
         wall + R"("
[particles]
diameter = 0.002
band = [-0.003, 0.001]
[fill]
settle_speed = 0.02
settle_max_time = 0.04
[integration]
steps_per_collision = 10
duration = 0.02
[output]
snapshot_interval = 0.004
checkpoint_interval = 0.005
)";
}

bool BitwiseEqual(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void ExpectSameFrames(const fs::path& a, const fs::path& b) {
  StoreReader ra(a), rb(b);
  ASSERT_EQ(ra.frame_count(), rb.frame_count());
  EXPECT_EQ(ra.steps(), rb.steps());
  for (std::size_t i = 0; i < ra.frame_count(); ++i) {
    const Frame fa = ra.ReadFrame(i), fb = rb.ReadFrame(i);
    EXPECT_TRUE(BitwiseEqual(fa.position, fb.position)) << "frame " << i;
    EXPECT_TRUE(BitwiseEqual(fa.velocity, fb.velocity)) << "frame " << i;
    EXPECT_TRUE(BitwiseEqual(fa.angular_velocity, fb.angular_velocity)) << "frame " << i;
    EXPECT_EQ(fa.species, fb.species) << "frame " << i;
  }
}

void RunResumeCase(const char* wall, const char* friction = "0.7", int resume_threads = 1) {
  const Scene scene = ParseScene(TinyScene(wall, friction), "tiny.toml");
  const fs::path dir =
      fs::path(TUMBLER_TEST_TMP) / (std::string("resume_") + wall + friction + "_" + std::to_string(resume_threads));
  fs::remove_all(dir);
  fs::create_directories(dir);

  RunOptions full;
  full.output = dir / "full.h5";
  State a;
  const RunSummary sa = RunScene(scene, full, &a);
  ASSERT_TRUE(sa.completed);
  EXPECT_EQ(sa.warnings.total(), 0) << sa.warnings.Describe();
  EXPECT_GT(sa.band_particles, 0);
  EXPECT_TRUE(fs::exists(full.output));
  EXPECT_FALSE(fs::exists(CheckpointPath(full.output)));  // removed once complete

  RunOptions part;
  part.output = dir / "cut.h5";
  part.stop_after_checkpoints = 2;
  State cut;
  const RunSummary sb = RunScene(scene, part, &cut);
  ASSERT_FALSE(sb.completed);
  EXPECT_FALSE(fs::exists(part.output));  // nothing committed
  EXPECT_TRUE(fs::exists(StoreWriter::PartialPath(part.output)));
  EXPECT_TRUE(fs::exists(CheckpointPath(part.output)));
  EXPECT_LT(cut.step, a.step);

  RunOptions again = part;
  again.stop_after_checkpoints = -1;
  again.resume = true;
  again.threads = resume_threads;
  State c;
  const RunSummary sc = RunScene(scene, again, &c);
  ASSERT_TRUE(sc.completed);
  EXPECT_TRUE(sc.resumed);
  EXPECT_EQ(c.step, a.step);
  EXPECT_TRUE(BitwiseEqual(GatherById(a, a.x), GatherById(c, c.x)));
  EXPECT_TRUE(BitwiseEqual(GatherById(a, a.v), GatherById(c, c.v)));
  EXPECT_TRUE(BitwiseEqual(GatherById(a, a.omega), GatherById(c, c.omega)));
  EXPECT_EQ(std::memcmp(&a.wall_angle, &c.wall_angle, sizeof(double)), 0);
  EXPECT_TRUE(fs::exists(part.output));
  EXPECT_FALSE(fs::exists(StoreWriter::PartialPath(part.output)));
  EXPECT_FALSE(fs::exists(CheckpointPath(part.output)));
  ExpectSameFrames(full.output, part.output);
  // The particles actually moved between the cut and the end (the test can fail).
  EXPECT_FALSE(BitwiseEqual(GatherById(cut, cut.x), GatherById(c, c.x)));
}

TEST(Resume, SmoothWallBitwise) { RunResumeCase("smooth"); }
TEST(Resume, RoughWallBitwise) { RunResumeCase("rough"); }
// mu = 0: no contact history, the checkpoint's zeta arrays are empty.
TEST(Resume, FrictionlessBitwise) { RunResumeCase("smooth", "0.0"); }
// Cut on one thread, resumed on two: accepted, and the same bits (this scene's 180 beads make one
// force block; pair_loop_test checks the sums across blocks on several threads).
TEST(Resume, RoughWallResumedOnTwoThreadsBitwise) { RunResumeCase("rough", "0.7", 2); }

TEST(Resume, CheckpointOfAnotherSceneIsRefused) {
  const Scene scene = ParseScene(TinyScene("smooth"), "tiny.toml");
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "resume_other";
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunOptions part;
  part.output = dir / "run.h5";
  part.stop_after_checkpoints = 1;
  RunScene(scene, part);
  std::string other_text = TinyScene("smooth");
  other_text.replace(other_text.find("seed = 3"), 8, "seed = 4");
  const Scene other = ParseScene(other_text, "tiny.toml");
  RunOptions again = part;
  again.stop_after_checkpoints = -1;
  again.resume = true;
  EXPECT_THROW(RunScene(other, again), InputError);
}

}  // namespace
}  // namespace tumbler::sim
