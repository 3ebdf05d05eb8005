// A full disk (a small tmpfs the test mounts; skipped where mounting is not permitted): every
// command that writes ends with one line and exit code 2 and leaves nothing in the folder, no
// crash (issue: `tumbler sim` segfaulted when H5Fclose failed).
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/harden_util.h"
#include "cli/run_cli.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::Joined;
using tumbler::testing::LineCount;
using tumbler::testing::Listing;
using tumbler::testing::RunCli;
using tumbler::testing::SmallDisk;

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A tiny tumbler whose run file (~100 snapshots of 181 beads) does not fit in 120 kB.
std::string TinyScene(bool checkpoints) {
  std::string s = R"(seed = 5
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"
diameter = 0.02
rpm = 30.0
fill = 0.3
[particles]
diameter = 0.002
band = [-0.003, 0.001]
tracer_diameter = 0.003
[fill]
settle_speed = 0.02
settle_max_time = 0.05
[integration]
steps_per_collision = 10
duration = 0.2
[output]
snapshot_interval = 0.002
)";
  if (checkpoints) s += "checkpoint_interval = 0.05\n";
  return s;
}

void ExpectCleanFailure(const tumbler::testing::CliResult& r, const fs::path& dir, const std::string& target) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr(target));
  EXPECT_THAT(r.err, ::testing::HasSubstr("No space left on device"));
  EXPECT_THAT(r.err, ::testing::Not(::testing::HasSubstr("internal error")));
  EXPECT_TRUE(Listing(dir).empty()) << Joined(Listing(dir));
}

TEST(DiskFull, SimEndsWithOneLineAndLeavesNothing) {
  SmallDisk disk("sim", "120k");
  if (!disk.ok()) GTEST_SKIP() << disk.why();
  const fs::path d = Dir("disk_full_sim");
  std::ofstream(d / "tiny.toml") << TinyScene(false);
  const fs::path out = disk.dir() / "run.h5";
  const auto r = RunCli("sim '" + (d / "tiny.toml").string() + "' -o '" + out.string() + "' -q");
  ExpectCleanFailure(r, disk.dir(), "run.h5");
}

TEST(DiskFull, CheckpointedSimEndsWithOneLine) {
  SmallDisk disk("sim_ckpt", "120k");
  if (!disk.ok()) GTEST_SKIP() << disk.why();
  const fs::path d = Dir("disk_full_sim_ckpt");
  std::ofstream(d / "tiny.toml") << TinyScene(true);
  const fs::path out = disk.dir() / "run.h5";
  const auto r = RunCli("sim '" + (d / "tiny.toml").string() + "' -o '" + out.string() + "' -q");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("run.h5"));
  EXPECT_FALSE(fs::exists(out));
  // What --resume needs may stay (run.h5.partial, run.h5.checkpoint); no hidden temporaries.
  for (const std::string& name : Listing(disk.dir()))
    EXPECT_TRUE(name == "run.h5.partial" || name == "run.h5.checkpoint") << name;
}

// The wall video, its truth files and camera (four files): all or none. OpenCV's video writer
// reports no write error, so the video is read back before it is committed.
TEST(DiskFull, RenderWallLeavesNothing) {
  SmallDisk disk("render", "120k");
  if (!disk.ok()) GTEST_SKIP() << disk.why();
  const fs::path d = Dir("disk_full_render");
  std::ofstream(d / "tiny.toml") << TinyScene(false);
  ASSERT_EQ(RunCli("sim '" + (d / "tiny.toml").string() + "' -o '" + (d / "run.h5").string() + "' -q").exit_code, 0);
  for (const char* name : {"w.mkv", "frames_%03d.png"}) {
    SCOPED_TRACE(name);
    const auto r =
        RunCli("render '" + (d / "run.h5").string() + "' --view wall --width 160 --height 120 --noise 8 -o '" +
               (disk.dir() / name).string() + "' -q");
    // The message names the file that failed: the video, or the pattern's frame it was writing.
    ExpectCleanFailure(r, disk.dir(), std::string(name).substr(0, std::string(name).find('%')));
  }
}

TEST(DiskFull, ExportAndReportLeaveNothing) {
  SmallDisk disk("export", "60k");
  if (!disk.ok()) GTEST_SKIP() << disk.why();
  const std::string samples = std::string(TUMBLER_SOURCE_DIR) + "/data_samples/";
  const auto e =
      RunCli("export liggghts '" + samples + "sphere_sample.toml' -o '" + (disk.dir() / "lig").string() + "' -q");
  ExpectCleanFailure(e, disk.dir(), "lig");
  const fs::path d = Dir("disk_full_report");
  std::ofstream(d / "tiny.toml") << TinyScene(false);
  ASSERT_EQ(RunCli("sim '" + (d / "tiny.toml").string() + "' -o '" + (d / "sim.h5").string() + "' -q").exit_code, 0);
  // Fill the disk, so that the report itself cannot be written.
  {
    std::ofstream filler(disk.dir() / "filler", std::ios::binary);
    for (int i = 0; i < 1000 && filler; ++i) filler << std::string(4096, 'x') << std::flush;
  }
  const auto r = RunCli("compare '" + samples + "rendered/results/tracks_wall.h5' '" + (d / "sim.h5").string() +
                        "' -o '" + (disk.dir() / "rep.html").string() + "' --no-figures -q");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("No space left on device"));
  EXPECT_EQ(Joined(Listing(disk.dir())), "filler");
}

}  // namespace
