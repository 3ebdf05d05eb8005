#include "tumbler/core/captured_stderr.h"

#include <cstdio>
#include <cstdlib>

#include <fcntl.h>
#include <unistd.h>

namespace tumbler {

CapturedStderr::CapturedStderr() {
  std::fflush(stderr);
  char name[] = "/tmp/tumbler-stderr-XXXXXX";
  file_ = ::mkstemp(name);
  if (file_ < 0) return;  // cannot capture: the library's text goes to stderr as before
  ::unlink(name);
  saved_ = ::dup(2);
  if (saved_ < 0 || ::dup2(file_, 2) < 0) {
    if (saved_ >= 0) ::close(saved_);
    ::close(file_);
    saved_ = file_ = -1;
  }
}

CapturedStderr::~CapturedStderr() {
  if (saved_ < 0) return;
  std::fflush(stderr);
  ::dup2(saved_, 2);
  ::close(saved_);
  ::close(file_);
}

std::string CapturedStderr::Text() {
  if (file_ < 0) return "";
  std::fflush(stderr);
  std::string raw;
  char buf[4096];
  const off_t end = ::lseek(file_, 0, SEEK_CUR);
  for (off_t at = 0; at < end && raw.size() < 4096;) {
    const ssize_t k = ::pread(file_, buf, sizeof buf, at);
    if (k <= 0) break;
    raw.append(buf, static_cast<std::size_t>(k));
    at += k;
  }
  std::string out;
  std::string line;
  auto flush_line = [&] {
    // FFmpeg's context prefix "[mov,mp4,m4a @ 0x55d0c2a1e280] " says nothing to a user.
    if (line.size() > 2 && line[0] == '[') {
      const auto at = line.find(" @ 0x"), close = line.find("] ");
      if (at != std::string::npos && close != std::string::npos && at < close) line.erase(0, close + 2);
    }
    const auto b = line.find_first_not_of(" \t\r");
    const auto e = line.find_last_not_of(" \t\r");
    if (b != std::string::npos) out += (out.empty() ? "" : "; ") + line.substr(b, e - b + 1);
    line.clear();
  };
  for (char c : raw) {
    if (c == '\n')
      flush_line();
    else
      line += c;
  }
  flush_line();
  return out;
}

}  // namespace tumbler
