// `tumbler observe` end to end: sim a tiny scene with snapshots, observe it (from the stored
// scene's [observe], or from options; in place or to -o), tables present; a bad file gives one
// line on stderr, exit 2, and nothing written.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"
#include "tumbler/core/store.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::LineCount;
using tumbler::testing::RunCli;

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Scene(const std::string& observe) {
  return "seed = 3\n[material]\ndensity = 1308.0\nfriction = 0.5\nrestitution = 0.87\ncollision_time = 1e-4\n"
         "[tumbler]\nshape = \"sphere\"\ndiameter = 0.02\nrpm = 30.0\nfill = 0.3\n"
         "[particles]\ndiameter = 0.002\ntracer_diameter = 0.003\n"
         "[fill]\nsettle_speed = 0.02\nsettle_max_time = 0.15\n"
         "[integration]\nsteps_per_collision = 10\nduration = 0.2\n" +
         observe + "[output]\nsnapshot_interval = 0.02\n";
}

fs::path SimTiny(const fs::path& d, const std::string& observe) {
  std::ofstream(d / "tiny.toml") << Scene(observe);
  const auto r = RunCli("sim '" + (d / "tiny.toml").string() + "' -o '" + (d / "run.h5").string() + "' -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return d / "run.h5";
}

int FileCount(const fs::path& d) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    (void)e;
    ++n;
  }
  return n;
}

TEST(ObserveCli, OptionsInPlaceThenTheScenesObserveToAnotherFile) {
  const fs::path d = Dir("observe_cli");
  const fs::path run = SimTiny(d, "");
  {
    const tumbler::StoreReader rd(run);
    EXPECT_TRUE(rd.table_names().empty());  // no [observe]: sim computed nothing
  }
  // nothing asked, nothing in the scene: an error, and the file untouched
  auto r = RunCli("observe '" + run.string() + "' -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("[observe]"), std::string::npos) << r.err;

  r = RunCli("observe '" + run.string() + "' --passes --residence --repose --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"].get<int>(), 11);
  EXPECT_EQ(j["observers"].size(), 3u);
  EXPECT_EQ(j["frames_used"]["residence"].get<int>(), 11);  // wants T/200: every snapshot
  EXPECT_EQ(j["frames_used"]["free_surface"].get<int>(), 3);  // T/20 = 0.1 s over 0.2 s
  // residence wants T/200 = 0.01 s at most T/50 = 0.04 s apart: 0.02 s is fine -> no warning
  for (const auto& w : j["warnings"]) EXPECT_EQ(w.get<std::string>().find("residence"), std::string::npos) << w;
  {
    const tumbler::StoreReader rd(run);
    EXPECT_TRUE(rd.has_table("passes"));
    EXPECT_TRUE(rd.has_table("residence"));
    EXPECT_TRUE(rd.has_table("free_surface"));
    EXPECT_EQ(rd.frame_count(), 11u);  // snapshots kept
    EXPECT_EQ(rd.meta().extra.at("observers"), "passes,residence,free_surface");
    EXPECT_EQ(rd.meta().extra.at("tumbler.shape"), "sphere");
  }
  EXPECT_FALSE(fs::exists(d / "run.h5.partial"));

  // A scene with [observe]: `tumbler observe` reads it from /meta; -o writes meta + tables only.
  const fs::path d2 = Dir("observe_cli_scene");
  const fs::path run2 = SimTiny(d2, "[observe]\npasses = true\n");
  r = RunCli("observe '" + run2.string() + "' -o '" + (d2 / "obs.h5").string() + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("/observations/passes"), std::string::npos) << r.out;
  const tumbler::StoreReader ro(d2 / "obs.h5");
  EXPECT_FALSE(ro.has_snapshots());
  EXPECT_TRUE(ro.has_table("passes"));
  EXPECT_TRUE(ro.has_table("residence"));  // the scene has a tracer
  EXPECT_EQ(ro.meta().extra.at("tumbler.fill"), tumbler::StoreReader(run2).meta().extra.at("tumbler.fill"));
}

TEST(ObserveCli, CoarseSnapshotsAreWarnedAbout) {
  const fs::path d = Dir("observe_cli_coarse");
  std::string s = Scene("");
  s.replace(s.find("snapshot_interval = 0.02"), 24, "snapshot_interval = 0.15");
  std::ofstream(d / "tiny.toml") << s;
  ASSERT_EQ(RunCli("sim '" + (d / "tiny.toml").string() + "' -o '" + (d / "run.h5").string() + "' -q").exit_code, 0);
  const auto r = RunCli("observe '" + (d / "run.h5").string() + "' --passes --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_FALSE(j["warnings"].empty());
  EXPECT_NE(j["warnings"][0].get<std::string>().find("passes: snapshots"), std::string::npos) << j["warnings"];
}

TEST(ObserveCli, BadFileOneLineExitTwoNothingWritten) {
  const fs::path d = Dir("observe_cli_bad");
  std::ofstream(d / "not.h5") << "this is not HDF5\n";
  const int before = FileCount(d);
  auto r = RunCli("observe '" + (d / "not.h5").string() + "' --passes -o '" + (d / "out.h5").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("not.h5"), std::string::npos) << r.err;
  EXPECT_EQ(FileCount(d), before);
  r = RunCli("observe '" + (d / "missing.h5").string() + "' --passes -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_EQ(FileCount(d), before);
  // a store without tumbler keys (an explicit scene) and no --shape: one line naming the key
  ASSERT_EQ(RunCli("sim '" + std::string(TUMBLER_SOURCE_DIR) + "/data_samples/two_spheres.toml' -o '" +
                   (d / "two.h5").string() + "' -q")
                .exit_code,
            0);
  const int with_run = FileCount(d);
  r = RunCli("observe '" + (d / "two.h5").string() + "' --passes -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("tumbler.shape"), std::string::npos) << r.err;
  EXPECT_EQ(FileCount(d), with_run);
}

}  // namespace
