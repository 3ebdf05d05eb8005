// `tumbler` links no OpenCV (its start-up and memory stay small for `tumbler sim`); the imaging
// commands run in `tumbler-vision`, built from the same main.cpp and command sources, and this
// file hands them over: the whole command line, unchanged, through execv(), with the commit of
// the handing build in the environment (tumbler-vision refuses a hand-over from another build).
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>

#include "commands.h"
#include "tumbler/core/build_commit.h"

namespace tumbler::app {
namespace {

// Set by `tumbler` for the tumbler-vision it execs: the commit `tumbler` was built from.
constexpr const char* kHandedOverBy = "TUMBLER_HANDED_OVER_BY_COMMIT";

// The sibling binary: tumbler-vision in the directory of the running executable.
std::filesystem::path VisionBinary() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || self.empty()) return "tumbler-vision";
  return self.parent_path() / "tumbler-vision";
}

int RunInVision(const std::string& command, std::vector<std::string> command_line) {
  const std::filesystem::path vision = VisionBinary();
  std::vector<char*> args;  // argv[0] kept: messages name `tumbler`
  for (std::string& a : command_line) args.push_back(a.data());
  args.push_back(nullptr);
  std::fflush(nullptr);
  ::setenv(kHandedOverBy, kCommit, 1);
  ::execv(vision.c_str(), args.data());
  // Only reached when the exec failed.
  std::fprintf(stderr, "tumbler: %s runs in %s, which could not be started (%s); build or install it beside tumbler\n",
               command.c_str(), vision.c_str(), std::strerror(errno));
  return 2;
}

}  // namespace

std::string HandOverMismatch() {
  const char* by = std::getenv(kHandedOverBy);
  if (by == nullptr) return {};
  const std::string handing = by;
  ::unsetenv(kHandedOverBy);  // not for the processes this one starts
  if (handing == kCommit) return {};
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return fmt::format(
      "tumbler: {} is of another build (commit {}) than the tumbler that handed it the command (commit {}): "
      "install or copy tumbler and tumbler-vision together",
      ec ? std::string("tumbler-vision") : self.string(), kCommit, handing);
}

Action AttachInVision(CLI::App& cmd, const GlobalFlags& flags) {
  // Parse nothing here: tumbler-vision parses the same command line (global flags included),
  // prints its own --help and its own errors.
  cmd.fallthrough(false);  // `--help`, `--json` after the name are the subcommand's
  cmd.set_help_flag();
  cmd.allow_extras();
  cmd.prefix_command();
  // flags (main.cpp) outlives the action, which runs inside Main after the parse.
  return [name = cmd.get_name(), &flags] { return RunInVision(name, flags.command_line); };
}

}  // namespace tumbler::app
