// SIGTERM, SIGINT and SIGHUP (what `timeout`, Ctrl-C and a closed terminal send) sent to a
// running command: it exits with 128 + the signal, removes its temporaries, stops its child
// processes, and keeps only what `tumbler sim --resume` needs.
#include <filesystem>
#include <fstream>
#include <string>

#include <dirent.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include "cli/harden_util.h"
#include "cli/run_cli.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::Background;
using tumbler::testing::Joined;
using tumbler::testing::Listing;
using tumbler::testing::RunCli;
using tumbler::testing::WaitFor;

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Scene(double duration, double snapshot_interval, double checkpoint_interval) {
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
tracer_diameter = 0.002
band = [-0.003, 0.001]
[fill]
settle_speed = 0.02
settle_max_time = 0.05
[integration]
steps_per_collision = 10
duration = )" + std::to_string(duration) +
                  "\n[output]\nsnapshot_interval = " + std::to_string(snapshot_interval) + "\n";
  if (checkpoint_interval > 0) s += "checkpoint_interval = " + std::to_string(checkpoint_interval) + "\n";
  return s;
}

bool HasEntryStartingWith(const fs::path& dir, const std::string& prefix) {
  for (const std::string& n : Listing(dir))
    if (n.rfind(prefix, 0) == 0) return true;
  return false;
}

int ExitCode(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status); }

// The pids whose parent is `pid` (from /proc).
std::vector<pid_t> Children(pid_t pid) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream st(e.path() / "stat");
    std::string line;
    std::getline(st, line);
    const auto close = line.rfind(')');
    if (close == std::string::npos) continue;
    char state = 0;
    int ppid = 0;
    if (std::sscanf(line.c_str() + close + 1, " %c %d", &state, &ppid) == 2 && ppid == pid)
      out.push_back(std::stoi(name));
  }
  return out;
}

TEST(Signals, SimRemovesItsTemporaryOnEachSignal) {
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    SCOPED_TRACE(strsignal(sig));
    const fs::path d = Dir("signals_sim_" + std::to_string(sig));
    std::ofstream(d / "s.toml") << Scene(30.0, 0.01, 0.0);
    Background run({"sim", (d / "s.toml").string(), "-o", (d / "run.h5").string(), "-q"});
    ASSERT_TRUE(WaitFor([&] { return HasEntryStartingWith(d, ".run.h5.tmp-"); }, 60)) << Joined(Listing(d));
    run.Signal(sig);
    const int status = run.Wait(20);
    ASSERT_NE(status, -1) << "still running after the signal";
    EXPECT_EQ(ExitCode(status), 128 + sig) << run.err();
    EXPECT_EQ(Joined(Listing(d)), "s.toml");
  }
}

TEST(Signals, CheckpointedSimKeepsWhatResumeNeeds) {
  const fs::path d = Dir("signals_sim_ckpt");
  std::ofstream(d / "s.toml") << Scene(0.6, 0.01, 0.05);
  Background run({"sim", (d / "s.toml").string(), "-o", (d / "run.h5").string(), "-q"});
  ASSERT_TRUE(WaitFor([&] { return fs::exists(d / "run.h5.checkpoint"); }, 60));
  run.Signal(SIGTERM);
  const int status = run.Wait(20);
  ASSERT_NE(status, -1);
  EXPECT_EQ(ExitCode(status), 128 + SIGTERM) << run.err();
  // A checkpoint write interrupted midway leaves no hidden temporary either.
  EXPECT_EQ(Joined(Listing(d)), "run.h5.checkpoint run.h5.partial s.toml");
  const auto r = RunCli("sim '" + (d / "s.toml").string() + "' -o '" + (d / "run.h5").string() + "' --resume -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "run.h5"));
}

TEST(Signals, RenderRemovesItsVideoTemporary) {
  const fs::path d = Dir("signals_render");
  std::ofstream(d / "s.toml") << Scene(0.3, 0.002, 0.0);
  ASSERT_EQ(RunCli("sim '" + (d / "s.toml").string() + "' -o '" + (d / "run.h5").string() + "' -q").exit_code, 0);
  Background render({"render", (d / "run.h5").string(), "--view", "wall", "--width", "320", "--height", "240", "-o",
                     (d / "w.mkv").string(), "-q"});
  ASSERT_TRUE(WaitFor([&] { return HasEntryStartingWith(d, ".w.mkv.tmp-"); }, 60)) << Joined(Listing(d));
  render.Signal(SIGTERM);
  const int status = render.Wait(20);
  ASSERT_NE(status, -1);
  EXPECT_EQ(ExitCode(status), 128 + SIGTERM) << render.err();
  EXPECT_EQ(Joined(Listing(d)), "run.h5 run.xdmf s.toml");
}

TEST(Signals, CompareStopsItsPythonChildAndLeavesNoFigures) {
  const fs::path d = Dir("signals_compare");
  const std::string samples = std::string(TUMBLER_SOURCE_DIR) + "/data_samples/";
  fs::copy_file(samples + "rendered/results/tracks_wall.h5", d / "exp.h5");
  std::ofstream(d / "s.toml") << Scene(0.05, 0.01, 0.0);
  ASSERT_EQ(RunCli("sim '" + (d / "s.toml").string() + "' -o '" + (d / "sim.h5").string() + "' -q").exit_code, 0);
  // A python that sleeps (so it is surely running when the signal comes) and never draws.
  std::ofstream(d / "slow_python") << "#!/bin/sh\nexec sleep 60\n";
  fs::permissions(d / "slow_python", fs::perms::owner_all);
  Background cmp({"compare", (d / "exp.h5").string(), (d / "sim.h5").string(), "-o", (d / "rep.html").string(),
                  "--python", (d / "slow_python").string(), "-q"});
  std::vector<pid_t> kids;
  ASSERT_TRUE(WaitFor([&] { return !(kids = Children(cmp.pid())).empty(); }, 60));
  cmp.Signal(SIGTERM);
  const int status = cmp.Wait(20);
  ASSERT_NE(status, -1);
  EXPECT_EQ(ExitCode(status), 128 + SIGTERM) << cmp.err();
  for (pid_t k : kids) {
    EXPECT_TRUE(WaitFor([&] { return !fs::exists("/proc/" + std::to_string(k)); }, 10)) << "child " << k << " runs on";
  }
  EXPECT_EQ(Joined(Listing(d)), "exp.h5 s.toml sim.h5 sim.xdmf slow_python");
}

}  // namespace
