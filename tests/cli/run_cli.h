#pragma once
// Runs the built `tumbler` binary for end-to-end tests: exit code, stdout and stderr.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>

namespace tumbler::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The binary under test: TUMBLER_BIN (the build's), or $TUMBLER_TEST_BIN when set (e.g. to run
// the suite against another build's binary, to see a test fail there).
inline const char* TumblerBin() {
  const char* env = std::getenv("TUMBLER_TEST_BIN");
  return env != nullptr && *env != '\0' ? env : TUMBLER_BIN;
}

// `args` is pasted after the binary path into a /bin/sh command line: quote what needs it.
inline CliResult RunCli(const std::string& args) {
  static int counter = 0;
  const std::filesystem::path dir = TUMBLER_TEST_TMP;
  const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const auto out = dir / ("cli_out_" + tag), err = dir / ("cli_err_" + tag);
  const std::string cmd =
      std::string("'") + TumblerBin() + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

// Number of lines in `s` (a trailing newline does not start a new line).
inline int LineCount(const std::string& s) {
  int n = 0;
  for (char c : s) n += (c == '\n');
  if (!s.empty() && s.back() != '\n') ++n;
  return n;
}

}  // namespace tumbler::testing
