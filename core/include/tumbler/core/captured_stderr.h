#pragma once
// Libraries that print to the C stderr themselves (libpng's "libpng error: Read Error",
// FFmpeg's "moov atom not found"): while a CapturedStderr lives, file descriptor 2 goes to an
// anonymous temporary file; Text() is what they printed, as one line, for the caller to fold
// into its own message (or drop). Not for use around code that prints our own messages.
#include <string>

namespace tumbler {

class CapturedStderr {
 public:
  CapturedStderr();
  ~CapturedStderr();  // restores stderr (what was captured and not read is dropped)
  CapturedStderr(const CapturedStderr&) = delete;
  CapturedStderr& operator=(const CapturedStderr&) = delete;
  // What was printed so far, lines joined with "; ", trimmed, FFmpeg's "[ctx @ 0x...] "
  // prefixes dropped ("" if nothing).
  std::string Text();

 private:
  int saved_ = -1;  // the original stderr
  int file_ = -1;   // the capture file
};

}  // namespace tumbler
