// The signal clean-up of cleanup.h: one registry (paths, child pids) and one thread that waits
// for SIGTERM, SIGINT and SIGHUP.
#include "tumbler/core/cleanup.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

namespace tumbler {
namespace {

// The registry (see cleanup.h for why it is global).
struct Registry {
  std::mutex mutex;
  std::vector<std::filesystem::path> paths;
  std::vector<pid_t> children;
};

Registry& TheRegistry() {
  static Registry* r = new Registry;  // never destroyed: the signal thread may use it at exit
  return *r;
}

sigset_t StopSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  return set;
}

template <class T>
void EraseOne(std::vector<T>& v, const T& x) {
  const auto it = std::find(v.begin(), v.end(), x);
  if (it != v.end()) v.erase(it);
}

[[noreturn]] void StopNow(int sig) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (pid_t pid : r.children) kill(pid, SIGTERM);
  const auto t0 = std::chrono::steady_clock::now();
  for (pid_t pid : r.children) {
    while (waitpid(pid, nullptr, WNOHANG) == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2))
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, WNOHANG);
  }
  std::size_t removed = 0;
  for (const auto& p : r.paths) {
    std::error_code ec;
    removed += std::filesystem::remove_all(p, ec) > 0 ? 1 : 0;
  }
  std::fprintf(stderr, "tumbler: stopped by signal %d (%s)%s\n", sig, strsignal(sig),
               removed > 0 ? "; unfinished outputs removed" : "");
  std::fflush(stderr);
  _exit(128 + sig);
}

}  // namespace

void InstallSignalCleanup() {
  TheRegistry();  // constructed before the thread exists
  const sigset_t set = StopSignals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([set] {
    int sig = 0;
    while (sigwait(&set, &sig) != 0) {
    }
    StopNow(sig);
  }).detach();
}

sigset_t ChildSignalMask() {
  sigset_t none;
  sigemptyset(&none);
  return none;
}

ScopedTemporary::ScopedTemporary(std::filesystem::path path) : path_(std::move(path)) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.paths.push_back(path_);
}

ScopedTemporary::~ScopedTemporary() { Release(); }

ScopedTemporary::ScopedTemporary(ScopedTemporary&& other) noexcept : path_(std::move(other.path_)) {
  other.path_.clear();
}

ScopedTemporary& ScopedTemporary::operator=(ScopedTemporary&& other) noexcept {
  if (this != &other) {
    Release();
    path_ = std::move(other.path_);
    other.path_.clear();
  }
  return *this;
}

void ScopedTemporary::Release() {
  if (path_.empty()) return;
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  EraseOne(r.paths, path_);
  path_.clear();
}

ScopedChild::ScopedChild(pid_t pid) : pid_(pid) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.children.push_back(pid_);
}

ScopedChild::ScopedChild(const std::function<pid_t()>& spawn) : pid_(0) {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  pid_ = spawn();
  if (pid_ > 0) r.children.push_back(pid_);
}

ScopedChild::~ScopedChild() {
  if (pid_ <= 0) return;
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  EraseOne(r.children, pid_);
}

std::size_t RegisteredTemporaryCount() {
  Registry& r = TheRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  return r.paths.size();
}

}  // namespace tumbler
