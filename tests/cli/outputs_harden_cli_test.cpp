// Outputs never destroy anything: an output that is (or resolves to) one of the command's
// inputs is refused before any work, and so is an output that exists and is not a regular file
// (a directory, a FIFO, a device node), with one line and exit code 2; the input is unchanged.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include "cli/harden_util.h"
#include "cli/run_cli.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::CliResult;
using tumbler::testing::LineCount;
using tumbler::testing::RunCli;
using tumbler::testing::Slurp;

const std::string kSamples = std::string(TUMBLER_SOURCE_DIR) + "/data_samples/";

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

// Exit 2, one line naming the input, the input byte for byte as before.
void ExpectRefusedAsInput(const CliResult& r, const fs::path& input, const std::string& before) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("is the input"));
  EXPECT_THAT(r.err, ::testing::HasSubstr(input.filename().string()));
  EXPECT_EQ(Slurp(input), before) << input << " was changed";
}

TEST(OutputIsInput, EveryCommandRefusesToOverwriteItsInput) {
  const fs::path d = Dir("outputs_is_input");
  fs::copy_file(kSamples + "two_spheres.toml", d / "s.toml");
  fs::copy_file(kSamples + "rendered/wall.mkv", d / "v.mkv");
  fs::copy_file(kSamples + "rendered/results/tracks_wall.h5", d / "exp.h5");
  fs::copy_file(kSamples + "topview/rot_000.jpg", d / "top.jpg");
  fs::copy_file(kSamples + "sections/section_clean.jpg", d / "sec.jpg");
  for (const char* v : {"left01.jpg", "left03.jpg", "left05.jpg"}) fs::copy_file(kSamples + "chessboard/" + v, d / v);
  std::ofstream(d / "d.liggghts") << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n"
                                     "-0.02 0.02\n-0.02 0.02\n-0.02 0.02\nITEM: ATOMS id type x y z radius\n"
                                     "1 1 0 0 0 0.001\n";
  ASSERT_EQ(RunCli("sim " + Q(d / "s.toml") + " -o " + Q(d / "sim.h5") + " -q").exit_code, 0);

  struct Case {
    std::string args;
    fs::path input;
  };
  const std::vector<Case> cases = {
      {"sim " + Q(d / "s.toml") + " -o " + Q(d / "s.toml"), d / "s.toml"},
      {"sim " + Q(d / "s.toml") + " -o " + Q(d / "sub/../s.toml"), d / "s.toml"},  // through ".."
      {"track " + Q(d / "v.mkv") + " -o " + Q(d / "v.mkv"), d / "v.mkv"},
      {"compare " + Q(d / "exp.h5") + " " + Q(d / "sim.h5") + " -o " + Q(d / "exp.h5") + " --no-figures", d / "exp.h5"},
      {"band " + Q(d / "top.jpg") + " -o " + Q(d / "top.jpg") + " --rotations 0", d / "top.jpg"},
      {"section " + Q(d / "sec.jpg") + " --observations " + Q(d / "sec.jpg"), d / "sec.jpg"},
      {"section " + Q(d / "sec.jpg") + " -o " + Q(d / "sec.jpg"), d / "sec.jpg"},
      {"calibrate chessboard " + Q(d / "left01.jpg") + " " + Q(d / "left03.jpg") + " " + Q(d / "left05.jpg") + " -o " +
           Q(d / "left01.jpg"),
       d / "left01.jpg"},
      {"import liggghts " + Q(d / "d.liggghts") + " -o " + Q(d / "d.liggghts") + " --dt 1e-5", d / "d.liggghts"},
      // (observe -o naming its input is its in-place mode, as without -o: not a case here.)
  };
  fs::create_directories(d / "sub");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const std::string before = Slurp(c.input);
    ExpectRefusedAsInput(RunCli(c.args + " -q"), c.input, before);
  }
}

TEST(OutputIsInput, LinksToTheInputAreRefusedToo) {
  const fs::path d = Dir("outputs_links");
  fs::copy_file(kSamples + "two_spheres.toml", d / "s.toml");
  fs::create_symlink(d / "s.toml", d / "sym.h5");
  fs::create_hard_link(d / "s.toml", d / "hard.h5");
  const std::string before = Slurp(d / "s.toml");
  for (const char* out : {"sym.h5", "hard.h5"}) {
    SCOPED_TRACE(out);
    ExpectRefusedAsInput(RunCli("sim " + Q(d / "s.toml") + " -o " + Q(d / out) + " -q"), d / "s.toml", before);
  }
  EXPECT_TRUE(fs::is_symlink(d / "sym.h5"));
}

// A long run: refused at once (before the fill), not after it.
std::string LongScene() {
  return R"(seed = 5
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
[integration]
steps_per_collision = 10
duration = 60
)";
}

TEST(NonRegularOutput, DirectoryFifoAndDeviceAreRefusedBeforeTheRun) {
  const fs::path d = Dir("outputs_nonregular");
  std::ofstream(d / "long.toml") << LongScene();
  fs::create_directories(d / "run.h5");
  ASSERT_EQ(::mkfifo((d / "fifo.h5").c_str(), 0644), 0);
  const bool device = ::mknod((d / "null.h5").c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0;  // as /dev/null
  std::vector<std::pair<std::string, std::string>> cases = {{"run.h5", "directory"}, {"fifo.h5", "FIFO"}};
  if (device) cases.push_back({"null.h5", "device"});
  for (const auto& [name, kind] : cases) {
    SCOPED_TRACE(name);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = RunCli("sim " + Q(d / "long.toml") + " -o " + Q(d / name) + " -q");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(LineCount(r.err), 1) << r.err;
    EXPECT_THAT(r.err, ::testing::HasSubstr(kind));
    EXPECT_LT(seconds, 10.0) << "refused only after the run";
  }
  EXPECT_TRUE(fs::is_directory(d / "run.h5"));
  EXPECT_TRUE(fs::is_fifo(d / "fifo.h5"));
  if (device) {
    EXPECT_TRUE(fs::is_character_file(d / "null.h5"));
  }
  // Other commands, the same check (render's truth sidecar, band's table, export's folder).
  ASSERT_EQ(::mkfifo((d / "top.h5").c_str(), 0644), 0);
  const auto b = RunCli("band '" + kSamples + "topview/rot_000.jpg' --rotations 0 -o " + Q(d / "top.h5") + " -q");
  EXPECT_EQ(b.exit_code, 2) << b.err;
  EXPECT_THAT(b.err, ::testing::HasSubstr("FIFO"));
  EXPECT_TRUE(fs::is_fifo(d / "top.h5"));
  std::ofstream(d / "plain_file") << "x";
  const auto e = RunCli("export liggghts '" + kSamples + "sphere_sample.toml' -o " + Q(d / "plain_file") + " -q");
  EXPECT_EQ(e.exit_code, 2) << e.err;
  EXPECT_THAT(e.err, ::testing::HasSubstr("not a folder"));
  EXPECT_EQ(Slurp(d / "plain_file"), "x");
}

}  // namespace
