#pragma once
// The three tiers of failure (STYLE.md):
//  - a user's mistake (bad file, bad value, bad option) throws InputError; the CLI prints its
//    message as one line on stderr and exits with code 2. The message names the file, the place
//    (line, key, dataset) and what was expected, e.g.
//      "scene.toml:12: [material] restitution: expected a number in (0, 1], got 1.3"
//  - numerical trouble is reported in results (flags, counters), never thrown;
//  - a broken internal invariant aborts (assert / std::abort).
#include <stdexcept>
#include <string>

namespace tumbler {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace tumbler
