#pragma once
// One subcommand of `tumbler`: it adds its options to its CLI11 sub-app and returns the action
// to run once the command line is parsed. Subcommands are thin: parse options into the
// library's options struct, call the library, print the summary (JSON with --json).
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace tumbler::app {

// Flags every subcommand shares (given before or after the subcommand name), and the command
// line they came from.
struct GlobalFlags {
  bool json = false;                      // print one JSON object on stdout
  bool quiet = false;                     // no progress on stderr
  std::string author;                     // /h5md/author of the HDF5 files written; "" = core DefaultAuthor()
  std::vector<std::string> command_line;  // argv as given, argv[0] first (main() fills it before
                                          // attaching; `tumbler` hands it to tumbler-vision)
};

// Runs the command; returns the process exit code. Throw tumbler::InputError for user mistakes.
using Action = std::function<int()>;

struct Command {
  const char* name;
  const char* summary;
  Action (*attach)(CLI::App& cmd, const GlobalFlags& flags);
};

}  // namespace tumbler::app
