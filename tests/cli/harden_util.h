#pragma once
// Helpers of the hardening tests (tests/cli/*harden*): a small full-able disk, running
// `tumbler` in the background to send it signals, the files left in a folder.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli/run_cli.h"

namespace tumbler::testing {

// A tmpfs of `size` (e.g. "120k") mounted on a fresh folder for the test's lifetime, so a test
// can fill a disk. ok() is false where mounting is not permitted (not root, no CAP_SYS_ADMIN,
// a container without mount): the test then skips with why().
class SmallDisk {
 public:
  SmallDisk(const std::string& name, const std::string& size) {
    dir_ = std::filesystem::path(TUMBLER_TEST_TMP) / ("disk_" + name);
    std::error_code ec;
    ::umount2(dir_.c_str(), MNT_DETACH);  // a mount a crashed earlier run left
    std::filesystem::remove_all(dir_, ec);
    std::filesystem::create_directories(dir_, ec);
    const std::string opts = "size=" + size + ",mode=0777";
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, opts.c_str()) == 0) {
      ok_ = true;
    } else {
      why_ = "cannot mount a " + size + " tmpfs on " + dir_.string() + " (" + std::strerror(errno) +
             "); run the suite as root to test a full disk";
    }
  }
  ~SmallDisk() {
    if (ok_) ::umount2(dir_.c_str(), MNT_DETACH);
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;
  bool ok() const { return ok_; }
  const std::string& why() const { return why_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  bool ok_ = false;
  std::string why_;
};

// Every name in `dir` (hidden ones included), sorted.
inline std::vector<std::string> Listing(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

inline std::string Joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

// `tumbler ARGS...` started in the background (stdout and stderr to files in TUMBLER_TEST_TMP).
class Background {
 public:
  explicit Background(std::vector<std::string> args) {
    static int counter = 0;
    const std::filesystem::path dir = TUMBLER_TEST_TMP;
    const std::string tag = std::to_string(::getpid()) + "_bg" + std::to_string(counter++);
    out_ = dir / ("cli_out_" + tag);
    err_ = dir / ("cli_err_" + tag);
    pid_ = fork();
    if (pid_ == 0) {
      const int o = ::open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(o, 1);
      dup2(e, 2);
      std::vector<char*> argv{const_cast<char*>(TumblerBin())};
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(TumblerBin(), argv.data());
      _exit(127);
    }
  }
  ~Background() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    std::error_code ec;
    std::filesystem::remove(out_, ec);
    std::filesystem::remove(err_, ec);
  }
  pid_t pid() const { return pid_; }
  void Signal(int sig) const { kill(pid_, sig); }
  // Waits up to `seconds`; the raw wait status, or -1 on timeout.
  int Wait(double seconds) {
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }
  bool Running() const { return !reaped_ && kill(pid_, 0) == 0; }
  std::string err() const { return Slurp(err_); }
  std::string out() const { return Slurp(out_); }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  std::filesystem::path out_, err_;
};

// RunCli under `timeout -s KILL seconds`: a command that hangs ends with exit code 137.
inline CliResult RunCliWithin(int seconds, const std::string& args) {
  static int counter = 0;
  const std::filesystem::path dir = TUMBLER_TEST_TMP;
  const std::string tag = std::to_string(::getpid()) + "_t" + std::to_string(counter++);
  const auto out = dir / ("cli_out_" + tag), err = dir / ("cli_err_" + tag);
  const std::string cmd = "timeout -s KILL " + std::to_string(seconds) + " '" + std::string(TumblerBin()) + "' " +
                          args + " >'" + out.string() + "' 2>'" + err.string() + "' </dev/null";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

// The contract every command keeps on bad input: exit code 2 (not 1, not a signal, not a
// hang), one line on stderr, no "internal error".
inline ::testing::AssertionResult IsUserError(const CliResult& r) {
  if (r.exit_code != 2)
    return ::testing::AssertionFailure() << "exit code " << r.exit_code << " (expected 2); stderr: " << r.err;
  if (LineCount(r.err) != 1) return ::testing::AssertionFailure() << "not one line on stderr: " << r.err;
  if (r.err.find("internal error") != std::string::npos)
    return ::testing::AssertionFailure() << "internal error: " << r.err;
  return ::testing::AssertionSuccess();
}

// Polls until `pred()` holds or `seconds` pass.
template <class Pred>
bool WaitFor(Pred pred, double seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

}  // namespace tumbler::testing
