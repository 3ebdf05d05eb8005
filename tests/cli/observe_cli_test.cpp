// `tumbler observe` end to end: sim a tiny scene with snapshots, observe it (from the stored
// scene's [observe], or from options; in place or to -o), tables present; a bad file gives one
// line on stderr, exit 2, and nothing written.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"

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
  EXPECT_EQ(j["frames_used"]["residence"].get<int>(), 11);    // wants T/200: every snapshot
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
  const fs::path run2 = SimTiny(d2, "[observe]\npasses = true\nresidence = true\n");
  r = RunCli("observe '" + run2.string() + "' -o '" + (d2 / "obs.h5").string() + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("/observations/passes"), std::string::npos) << r.out;
  const tumbler::StoreReader ro(d2 / "obs.h5");
  EXPECT_FALSE(ro.has_snapshots());
  EXPECT_TRUE(ro.has_table("passes"));
  EXPECT_TRUE(ro.has_table("residence"));  // the scene asks for it and has a tracer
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

// Observe works on a LIGGGHTS-imported run unchanged. The "LIGGGHTS" dump is
// written here from a tumbler run's own snapshots (%.17g: the same numbers), beside the files
// `tumbler export liggghts` leaves (scene.toml, tumbler_export.json, rotation_start.txt); the
// import must carry the tumbler keys and the observations must equal those of the original run.
TEST(ObserveCli, ImportedLiggghtsDumpObservesLikeTheOriginalRun) {
  const fs::path d = Dir("observe_cli_liggghts");
  const fs::path run = SimTiny(d, "");
  const fs::path dumps = d / "lig";
  fs::create_directories(dumps);
  fs::copy_file(d / "tiny.toml", dumps / "scene.toml");
  {
    const tumbler::StoreReader rd(run);
    const std::int64_t start = *rd.meta().extra.at("rotation_start_step").Integer();
    std::ofstream(dumps / "tumbler_export.json") << "{\"dt\": " << rd.meta().extra.at("dt") << "}\n";
    std::ofstream(dumps / "rotation_start.txt") << start << "\n";
    std::FILE* f = std::fopen((dumps / "dump.liggghts").c_str(), "w");
    ASSERT_NE(f, nullptr);
    for (std::size_t i = 0; i < rd.frame_count(); ++i) {
      const tumbler::Frame fr = rd.ReadFrame(i);
      std::fprintf(f, "ITEM: TIMESTEP\n%lld\nITEM: NUMBER OF ATOMS\n%zu\n", static_cast<long long>(fr.step - start),
                   fr.particles());
      std::fprintf(f, "ITEM: BOX BOUNDS ff ff ff\n-0.02 0.02\n-0.02 0.02\n-0.02 0.02\n");
      std::fprintf(f, "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius\n");
      for (std::size_t a = 0; a < fr.particles(); ++a) {
        const int sp = fr.species[a];
        const int type = sp == 0 ? 1 : sp == -1 ? 2 : sp == 1 ? 3 : 4;
        std::fprintf(f, "%zu %d", a + 1, type);
        for (int c = 0; c < 3; ++c) std::fprintf(f, " %.17g", fr.position[3 * a + c]);
        for (int c = 0; c < 3; ++c) std::fprintf(f, " %.17g", fr.velocity[3 * a + c]);
        for (int c = 0; c < 3; ++c) std::fprintf(f, " %.17g", fr.angular_velocity[3 * a + c]);
        std::fprintf(f, " %.17g\n", 0.5 * fr.diameter[a]);
      }
    }
    std::fclose(f);
  }
  auto r =
      RunCli("import liggghts '" + (dumps / "dump.liggghts").string() + "' -o '" + (d / "imp.h5").string() + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  {
    const tumbler::StoreReader ri(d / "imp.h5");
    const auto keys = tumbler::ReadTumblerKeys(ri.meta());
    ASSERT_TRUE(keys.has_value()) << "import wrote no tumbler keys";
    EXPECT_EQ(keys->tumbler.diameter, 0.02);
    EXPECT_EQ(keys->fill, 0.3);
    EXPECT_EQ(keys->rpm, 30.0);
    EXPECT_EQ(keys->particle_diameter, 0.002);
  }
  const std::string what = " --passes --residence --repose -q -o ";
  ASSERT_EQ(
      RunCli("observe '" + (d / "imp.h5").string() + "'" + what + "'" + (d / "imp_obs.h5").string() + "'").exit_code,
      0);
  ASSERT_EQ(RunCli("observe '" + run.string() + "'" + what + "'" + (d / "run_obs.h5").string() + "'").exit_code, 0);
  const tumbler::StoreReader a(d / "imp_obs.h5"), b(d / "run_obs.h5");
  for (const char* name : {"passes", "residence", "free_surface"}) {
    ASSERT_TRUE(a.has_table(name) && b.has_table(name)) << name;
    const tumbler::ObservationTable ta = a.ReadTable(name), tb = b.ReadTable(name);
    ASSERT_EQ(ta.rows(), tb.rows()) << name;
    ASSERT_EQ(ta.columns.size(), tb.columns.size()) << name;
    for (std::size_t c = 0; c < ta.columns.size(); ++c) {
      EXPECT_EQ(ta.columns[c].integer, tb.columns[c].integer) << name << "/" << ta.columns[c].name;
      for (std::size_t i = 0; i < ta.columns[c].real.size(); ++i) {
        const double x = ta.columns[c].real[i], y = tb.columns[c].real[i];
        if (std::isnan(x) && std::isnan(y)) continue;
        EXPECT_NEAR(x, y, 1e-9 * (1 + std::abs(y))) << name << "/" << ta.columns[c].name << " row " << i;
      }
    }
  }
  EXPECT_GT(a.ReadTable("free_surface").rows(), 0u);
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
  // `trajectory` on a file without a field (and on a non-HDF5 file): one line, nothing written
  r = RunCli("trajectory '" + (d / "two.h5").string() + "' -o '" + (d / "traj.h5").string() + "' -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_EQ(FileCount(d), with_run);
  r = RunCli("trajectory '" + (d / "not.h5").string() + "' -o '" + (d / "traj.h5").string() + "' -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_EQ(FileCount(d), with_run);
}

}  // namespace
