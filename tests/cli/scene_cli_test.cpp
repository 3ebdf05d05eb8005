// Bad scenes through `tumbler sim`: each gives ONE clear line on stderr naming file, line and
// key, exit code 2, and leaves no output file behind (no RUN.h5, RUN.h5.partial, RUN.xdmf,
// checkpoint or hidden temporary).
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/run_cli.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using tumbler::testing::LineCount;
using tumbler::testing::RunCli;

const char* kGood = R"([material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[integration]
dt = 2e-6
duration = 0.001
[[particle]]
position = [0.0, 0.0, 0.0]
diameter = 0.002
[[wall]]
type = "plane"
point = [0.0, -0.001, 0.0]
normal = [0.0, 1.0, 0.0]
[output]
checkpoint_interval = 1e-4
)";

struct Case {
  const char* name;
  const char* from;
  const char* to;
  const char* expect;  // substring of the one stderr line
};

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

TEST(SceneCli, GoodSceneRuns) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "scene_cli_good";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "good.toml") << kGood;
  const auto r = RunCli("sim '" + (dir / "good.toml").string() + "' -o '" + (dir / "run.h5").string() + "' -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "run.h5"));
}

TEST(SceneCli, BadScenesOneLineExit2NoOutput) {
  const Case cases[] = {
      {"syntax", "density = 1308.0", "density = = 1308.0", "bad.toml:2: TOML syntax error"},
      {"unknown_key", "friction = 0.7", "friction = 0.7\nfriction_wall = 0.3",
       "bad.toml:4: [material] friction_wall: unknown key"},
      {"restitution", "restitution = 0.87", "restitution = 1.3",
       "bad.toml:4: [material] restitution: expected a number in (0, 1], got 1.3"},
      {"restitution_zero", "restitution = 0.87", "restitution = 0",
       "bad.toml:4: [material] restitution: expected a number in (0, 1], got 0"},
      {"negative_diameter", "diameter = 0.002", "diameter = -0.002",
       "bad.toml:11: [particle] diameter: expected a positive number (m), got -0.002"},
      {"dt_too_large", "dt = 2e-6", "dt = 5e-5",
       "bad.toml:7: [integration] dt: expected a time step below the collision time / 5"},
      {"missing_key", "density = 1308.0\n", "", "[material]: missing required key 'density'"},
      {"wrong_type", "duration = 0.001", "duration = \"long\"",
       "bad.toml:8: [integration] duration: expected a number (s), got a string"},
      {"outside", "position = [0.0, 0.0, 0.0]", "position = [0.0, -0.005, 0.0]",
       "bad.toml:9: [[particle]] position: [0, -0.005, 0] is outside the plane wall"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path dir = fs::path(TUMBLER_TEST_TMP) / (std::string("scene_cli_") + c.name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string text = Replace(kGood, c.from, c.to);
    ASSERT_NE(text, kGood);
    std::ofstream(dir / "bad.toml") << text;
    const auto r = RunCli("sim '" + (dir / "bad.toml").string() + "' -o '" + (dir / "run.h5").string() + "'");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(LineCount(r.err), 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.expect));
    EXPECT_THAT(r.err, ::testing::StartsWith("tumbler: "));
    EXPECT_TRUE(r.out.empty()) << r.out;
    int files = 0;
    for (const auto& e : fs::directory_iterator(dir)) files += e.path().filename() != "bad.toml";
    EXPECT_EQ(files, 0) << "output left behind";
  }
}

TEST(SceneCli, MissingSceneFile) {
  const auto r = RunCli("sim /nonexistent/scene.toml -o /tmp/never.h5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("/nonexistent/scene.toml"));
  EXPECT_FALSE(fs::exists("/tmp/never.h5"));
}

}  // namespace
