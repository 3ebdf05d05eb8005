// `tumbler sim` end to end: the JSON contract (README.md, "Commands") on an explicit and a tumbler scene,
// the physics of the sample collision against e, and a real kill -9 + --resume that ends
// bitwise identical to an uninterrupted run.
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli/run_cli.h"
#include "tumbler/core/store.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::RunCli;

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void ExpectContractKeys(const nlohmann::json& j) {
  for (const char* k :
       {"steps", "particles", "wall_seconds", "particle_steps_per_second", "timing", "warnings", "effects", "contact"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"pair", "wall", "integrate", "neighbor", "observe", "output"})
    EXPECT_TRUE(j["timing"].contains(k)) << k;
  EXPECT_GT(j["particle_steps_per_second"].get<double>(), 0.0);
}

TEST(SimCli, ExplicitSampleJsonAndRestitution) {
  const fs::path d = Dir("sim_cli_explicit");
  const auto r = RunCli("sim '" + std::string(TUMBLER_SOURCE_DIR) + "/data_samples/two_spheres.toml' -o '" +
                        (d / "run.h5").string() + "' --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ExpectContractKeys(j);
  EXPECT_EQ(j["particles"], 2);
  EXPECT_EQ(j["steps"], 2000);  // 0.004 s / 2e-6 s
  EXPECT_EQ(j["warnings"]["total"], 0);
  EXPECT_EQ(j["contact"]["source"], "collision_time+restitution");
  // appendix B by hand: k_n = m/2 [(pi/t_c)^2 + (ln e / t_c)^2] = 2709.06 N/m, wall twice that
  EXPECT_NEAR(j["contact"]["particle_particle"]["stiffness"].get<double>(), 2709.06, 0.05);
  EXPECT_NEAR(j["contact"]["particle_wall"]["stiffness"].get<double>(), 5418.12, 0.1);
  const auto effects = j["effects"].dump();
  EXPECT_EQ(effects.find("tangential_history"), std::string::npos);  // mu = 0: none built
  EXPECT_EQ(effects.find("band"), std::string::npos);
  EXPECT_TRUE(fs::exists(d / "run.h5"));
  EXPECT_TRUE(fs::exists(d / "run.xdmf"));
  // The two beads approached at 2 x 0.5 m/s; after the collision they separate at e times that.
  tumbler::StoreReader rd(d / "run.h5");
  EXPECT_EQ(rd.meta().kind, tumbler::FileKind::kSimulation);
  const tumbler::Frame last = rd.ReadFrame(rd.frame_count() - 1);
  const double sep = last.velocity[3] - last.velocity[0];
  EXPECT_NEAR(sep / 1.0, 0.87, 0.87 * 0.01);
}

// A tiny tumbler scene; `duration` of rotation.
std::string Tiny(double duration) {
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
band = [-0.003, 0.001]
tracer_diameter = 0.003
[fill]
settle_speed = 0.02
settle_max_time = 0.05
[integration]
steps_per_collision = 10
duration = )" +
         std::to_string(duration) + R"(
[output]
snapshot_interval = 0.01
checkpoint_interval = 0.01
)";
}

TEST(SimCli, TumblerSceneJson) {
  const fs::path d = Dir("sim_cli_tumbler");
  std::ofstream(d / "tiny.toml") << Tiny(0.02);
  const auto r = RunCli("sim '" + (d / "tiny.toml").string() + "' -o '" + (d / "run.h5").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ExpectContractKeys(j);
  // N = f phi (D/d)^3 = 0.3 * 0.6 * 1000 = 180 beads + 1 tracer
  EXPECT_EQ(j["particles"], 181);
  EXPECT_TRUE(j.contains("settled_level"));
  EXPECT_TRUE(j.contains("predicted_level"));
  EXPECT_GT(j["band_particles"].get<int>(), 0);
  const auto effects = j["effects"].dump();
  for (const char* e : {"band", "tracer", "rotation", "tangential_history", "smooth_wall"})
    EXPECT_NE(effects.find(e), std::string::npos) << e;
  EXPECT_THAT(r.err, ::testing::HasSubstr("contact from collision_time+restitution"));
}

// --seed replaces the scene's seed: the same seed gives the same packing bit for bit, another
// seed another packing (the seed-spread null of `tumbler compare --sim-replica`); /meta says
// which seed was used and where it came from.
TEST(SimCli, SeedOverrideChangesThePackingAndIsRecorded) {
  const fs::path d = Dir("sim_cli_seed");
  std::ofstream(d / "tiny.toml") << Tiny(0.01);
  const std::string scene = "'" + (d / "tiny.toml").string() + "'";
  auto run = [&](const std::string& name, const std::string& args) {
    const auto r = RunCli("sim " + scene + " -o '" + (d / name).string() + "' -q" + args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return tumbler::StoreReader(d / name);
  };
  const tumbler::StoreReader scene_seed = run("a.h5", "");
  const tumbler::StoreReader same = run("b.h5", " --seed 5");  // the scene's own seed
  const tumbler::StoreReader other = run("c.h5", " --seed 6");
  EXPECT_EQ(scene_seed.meta().extra.at("seed").Integer(), 5);
  EXPECT_EQ(scene_seed.meta().extra.at("seed_source").ToText(), "scene");
  EXPECT_EQ(other.meta().extra.at("seed").Integer(), 6);
  EXPECT_THAT(other.meta().extra.at("seed_source").ToText(), ::testing::HasSubstr("--seed; the scene says 5"));
  const auto x0 = scene_seed.ReadFrame(0).position, x5 = same.ReadFrame(0).position, x6 = other.ReadFrame(0).position;
  ASSERT_EQ(x0.size(), x6.size());
  EXPECT_EQ(x0, x5);
  EXPECT_NE(x0, x6);
  const auto bad = RunCli("sim " + scene + " -o '" + (d / "bad.h5").string() + "' --seed -3 -q");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, ::testing::HasSubstr("--seed"));
  EXPECT_FALSE(fs::exists(d / "bad.h5"));
}

// Starts `tumbler sim` in the background, waits for its first checkpoint, kills it with
// SIGKILL, resumes with --resume, and compares with an uninterrupted run.
TEST(SimCli, KillNineThenResumeIsBitwise) {
  const fs::path d = Dir("sim_cli_kill");
  std::ofstream(d / "tiny.toml") << Tiny(0.25);
  const std::string scene = (d / "tiny.toml").string();
  const auto full = RunCli("sim '" + scene + "' -o '" + (d / "full.h5").string() + "' -q");
  ASSERT_EQ(full.exit_code, 0) << full.err;

  const fs::path cut = d / "cut.h5";
  const fs::path ckpt = d / "cut.h5.checkpoint";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execl(TUMBLER_BIN, TUMBLER_BIN, "sim", scene.c_str(), "-o", cut.c_str(), "-q", (char*)nullptr);
    _exit(127);
  }
  // Wait for the second checkpoint: the file is replaced atomically, so poll its write time.
  const auto t0 = std::chrono::steady_clock::now();
  fs::file_time_type first{};
  bool killed = false;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    std::error_code ec;
    if (fs::exists(ckpt, ec)) {
      const auto t = fs::last_write_time(ckpt, ec);
      if (!ec && first == fs::file_time_type{})
        first = t;
      else if (!ec && t != first) {
        kill(pid, SIGKILL);
        killed = true;
        break;
      }
    }
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) break;  // finished before we could kill it
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(killed) << "the run ended before its second checkpoint";
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_FALSE(fs::exists(cut));  // nothing committed
  EXPECT_TRUE(fs::exists(ckpt));

  const auto res = RunCli("sim '" + scene + "' -o '" + cut.string() + "' --resume --json -q");
  ASSERT_EQ(res.exit_code, 0) << res.err;
  EXPECT_TRUE(nlohmann::json::parse(res.out)["resumed"].get<bool>());
  ASSERT_TRUE(fs::exists(cut));
  EXPECT_FALSE(fs::exists(ckpt));

  tumbler::StoreReader a(d / "full.h5"), b(cut);
  ASSERT_EQ(a.frame_count(), b.frame_count());
  EXPECT_EQ(a.steps(), b.steps());
  for (std::size_t i = 0; i < a.frame_count(); ++i) {
    const tumbler::Frame fa = a.ReadFrame(i), fb = b.ReadFrame(i);
    ASSERT_EQ(fa.position.size(), fb.position.size());
    EXPECT_EQ(std::memcmp(fa.position.data(), fb.position.data(), fa.position.size() * 8), 0) << i;
    EXPECT_EQ(std::memcmp(fa.velocity.data(), fb.velocity.data(), fa.velocity.size() * 8), 0) << i;
    EXPECT_EQ(std::memcmp(fa.angular_velocity.data(), fb.angular_velocity.data(), fa.angular_velocity.size() * 8), 0)
        << i;
  }
}

}  // namespace
