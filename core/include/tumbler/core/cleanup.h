#pragma once
// What to undo when the process is told to stop (SIGTERM, SIGINT, SIGHUP; `timeout`, Ctrl-C, a
// closed terminal): the temporaries of outputs not yet complete are removed, child processes
// are stopped, and the process exits with 128 + the signal number. What `tumbler sim --resume`
// needs (RUN.h5.partial, RUN.h5.checkpoint) is never registered, so it stays.
//
// This is the one piece of process-wide state of the project: a signal arrives for the whole
// process, so what it must undo has to be reachable from one place. It is kept minimal: a list
// of paths and a list of child pids under one mutex. Nothing else may be stored here.
//
// How: InstallSignalCleanup() (called first thing in main()) blocks the three signals in every
// thread (threads started later, OpenMP's included, inherit the mask) and starts one thread that
// waits for them with sigwait(); the clean-up therefore runs as ordinary code, not inside a
// signal handler. Child processes must be started with the signals unblocked again
// (ChildSignalMask()).
//
// AtomicFile registers its temporary for its lifetime; other writers use ScopedTemporary.
#include <filesystem>
#include <functional>

#include <signal.h>
#include <sys/types.h>

namespace tumbler {

// Blocks SIGTERM, SIGINT and SIGHUP in the calling thread and starts the thread that handles
// them. Call once, in main(), before any other thread exists. Without it (library users, unit
// tests) the registry still works and the signals keep their default action.
void InstallSignalCleanup();

// The signal mask a child process should start with (nothing blocked), for posix_spawnattr_setsigmask.
sigset_t ChildSignalMask();

// A file or folder to remove if the process is stopped by a signal while this object lives.
// It does not remove anything itself when it goes out of scope (its owner decides).
class ScopedTemporary {
 public:
  ScopedTemporary() = default;
  explicit ScopedTemporary(std::filesystem::path path);
  ~ScopedTemporary();
  ScopedTemporary(ScopedTemporary&& other) noexcept;
  ScopedTemporary& operator=(ScopedTemporary&& other) noexcept;
  ScopedTemporary(const ScopedTemporary&) = delete;
  ScopedTemporary& operator=(const ScopedTemporary&) = delete;
  const std::filesystem::path& path() const { return path_; }
  void Release();  // no longer removed on a signal (e.g. after it was renamed onto its target)

 private:
  std::filesystem::path path_;
};

// A child process to stop (SIGTERM, then SIGKILL after 2 s) if this process is stopped by a
// signal while this object lives.
class ScopedChild {
 public:
  explicit ScopedChild(pid_t pid);
  // Starts the child by calling `spawn` (which returns its pid, or <= 0 if none was started)
  // under the registry's lock, so a signal that arrives while it starts waits until the child is
  // registered and then stops it too: no child outlives a stop that raced with its start.
  explicit ScopedChild(const std::function<pid_t()>& spawn);
  ~ScopedChild();
  ScopedChild(const ScopedChild&) = delete;
  ScopedChild& operator=(const ScopedChild&) = delete;
  pid_t pid() const { return pid_; }  // <= 0: none was started

 private:
  pid_t pid_;
};

// Testing: the paths and children registered now.
std::size_t RegisteredTemporaryCount();

}  // namespace tumbler
