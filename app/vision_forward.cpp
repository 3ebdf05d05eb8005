// `tumbler` links no OpenCV (its start-up and memory stay small for `tumbler sim`); the imaging
// commands run in `tumbler-vision`, built from the same main.cpp and command sources, and this
// file hands them over: the whole command line, unchanged, through execv().
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

#include "commands.h"

namespace tumbler::app {
namespace {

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
  ::execv(vision.c_str(), args.data());
  // Only reached when the exec failed.
  std::fprintf(stderr, "tumbler: %s runs in %s, which could not be started (%s); build or install it beside tumbler\n",
               command.c_str(), vision.c_str(), std::strerror(errno));
  return 2;
}

}  // namespace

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
