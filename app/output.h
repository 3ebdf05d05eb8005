#pragma once
// Printing for subcommands: one JSON object on stdout, progress lines on stderr.
#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

namespace tumbler::app {

// A number of the --json output: NaN and infinities (JSON has no spelling for them) as null.
inline nlohmann::json JsonNumber(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

inline void PrintJson(const nlohmann::json& j) {
  // NaN/inf have no JSON spelling; nlohmann writes them as null.
  std::fputs(j.dump(2).c_str(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

// A progress line on stderr, e.g. "sim: 42% 1.2e7 p-steps/s ETA 00:03:10".
inline void PrintProgress(const GlobalFlags& flags, const std::string& line) {
  if (flags.quiet) return;
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace tumbler::app
