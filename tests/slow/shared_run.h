#pragma once
// One DEM run shared by the slow tests that need it. ctest runs every test in its own process,
// so a run computed in a function-local static would be computed again by each test; instead the
// first test to ask writes it to TUMBLER_TEST_TMP/<name>/run.h5 and the others reuse it. The
// run is redone when its scene text or this test binary changed (a rebuild may change the
// engine), and an exclusive lock on <name>.lock keeps two tests started together by ctest -j
// from computing it twice.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::testing {

struct SharedRun {
  std::filesystem::path file;  // the run
  bool computed = false;       // this process ran it
  double seconds = 0.0;        // wall seconds of the run (when computed)
  long long warnings = 0;      // the run's engine warnings (RunSummary::warnings.total())
  std::string warnings_text;   // and their description
};

inline std::string BinaryStamp() {
  struct stat st {};
  if (::stat("/proc/self/exe", &st) != 0) return "unknown";
  return std::to_string(static_cast<long long>(st.st_mtim.tv_sec)) + "." +
         std::to_string(static_cast<long long>(st.st_mtim.tv_nsec)) + "/" + std::to_string(st.st_size);
}

inline SharedRun GetSharedRun(const std::string& name, const std::string& scene_text, int threads = 1) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / name;
  fs::create_directories(dir);
  const fs::path lock = fs::path(TUMBLER_TEST_TMP) / (name + ".lock");
  const int fd = ::open(lock.c_str(), O_CREAT | O_RDWR, 0644);
  if (fd >= 0) ::flock(fd, LOCK_EX);
  SharedRun out;
  out.file = dir / "run.h5";
  const fs::path stamp = dir / "run.stamp", summary = dir / "run.warnings";
  const std::string want = BinaryStamp() + "\n" + scene_text;
  std::string have;
  if (std::ifstream in(stamp); in) {
    std::stringstream ss;
    ss << in.rdbuf();
    have = ss.str();
  }
  if (have != want || !fs::exists(out.file)) {
    fs::remove(stamp);
    fs::remove(out.file);
    sim::RunOptions opt;
    opt.output = out.file;
    opt.threads = threads;
    const auto t0 = std::chrono::steady_clock::now();
    const sim::RunSummary sum = sim::RunScene(sim::ParseScene(scene_text, name + ".toml"), opt);
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.computed = true;
    std::printf("%s: %d beads, %lld steps, %.0f s wall, %.3g particle-steps/s rotating, warnings %s\n", name.c_str(),
                sum.particles, static_cast<long long>(sum.steps), out.seconds, sum.particle_steps_per_second,
                sum.warnings.Describe().c_str());
    for (const std::string& m : sum.warning_messages) std::printf("  %s\n", m.c_str());
    out.warnings = sum.warnings.total();
    out.warnings_text = sum.warnings.Describe();
    std::ofstream(summary) << out.warnings << "\n" << out.warnings_text;
    if (sum.completed) std::ofstream(stamp) << want;
  } else {
    std::ifstream in(summary);
    in >> out.warnings;
    std::getline(in, out.warnings_text);
    std::getline(in, out.warnings_text);
    std::printf("%s: reusing %s (%lld warnings)\n", name.c_str(), out.file.c_str(), out.warnings);
  }
  if (fd >= 0) {
    ::flock(fd, LOCK_UN);
    ::close(fd);
  }
  return out;
}

}  // namespace tumbler::testing
