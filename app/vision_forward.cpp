// `tumbler` links no OpenCV (its start-up and memory stay small for `tumbler sim`); the imaging
// commands run in `tumbler-vision`, built from the same main.cpp and command sources, and this
// file hands them over: the whole command line, unchanged, through execv().
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "commands.h"

namespace tumbler::app {
namespace {

int g_argc = 0;
char** g_argv = nullptr;

// The sibling binary: tumbler-vision in the directory of the running executable.
std::filesystem::path VisionBinary() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || self.empty()) return "tumbler-vision";
  return self.parent_path() / "tumbler-vision";
}

int RunInVision(const std::string& command) {
  const std::filesystem::path vision = VisionBinary();
  std::vector<char*> args(g_argv, g_argv + g_argc);  // argv[0] kept: messages name `tumbler`
  args.push_back(nullptr);
  std::fflush(nullptr);
  ::execv(vision.c_str(), args.data());
  // Only reached when the exec failed.
  std::fprintf(stderr, "tumbler: %s runs in %s, which could not be started (%s); build or install it beside tumbler\n",
               command.c_str(), vision.c_str(), std::strerror(errno));
  return 2;
}

}  // namespace

void RememberCommandLine(int argc, char** argv) {
  g_argc = argc;
  g_argv = argv;
}

Action AttachInVision(CLI::App& cmd, const GlobalFlags& /*flags*/) {
  // Parse nothing here: tumbler-vision parses the same command line (global flags included),
  // prints its own --help and its own errors.
  cmd.fallthrough(false);  // `--help`, `--json` after the name are the subcommand's
  cmd.set_help_flag();
  cmd.allow_extras();
  cmd.prefix_command();
  return [name = cmd.get_name()] { return RunInVision(name); };
}

}  // namespace tumbler::app
