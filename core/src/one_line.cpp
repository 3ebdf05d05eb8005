#include "tumbler/core/one_line.h"

#include <algorithm>
#include <cstdio>

namespace tumbler {
namespace {

// Length of the valid UTF-8 sequence starting at s[i] (0 if invalid or a control character).
std::size_t Utf8Length(std::string_view s, std::size_t i) {
  const auto c = static_cast<unsigned char>(s[i]);
  if (c >= 0x20 && c < 0x7f) return 1;
  std::size_t n = 0;
  if (c >= 0xc2 && c <= 0xdf)
    n = 2;
  else if (c >= 0xe0 && c <= 0xef)
    n = 3;
  else if (c >= 0xf0 && c <= 0xf4)
    n = 4;
  else
    return 0;
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((static_cast<unsigned char>(s[i + k]) & 0xc0) != 0x80) return 0;
  return n;
}

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

}  // namespace

std::string OneLine(std::string_view text, std::size_t max_chars) {
  std::string out;
  out.reserve(std::min(text.size(), max_chars + 16));
  for (std::size_t i = 0; i < text.size();) {
    if (IsDigit(text[i])) {
      std::size_t j = i;
      while (j < text.size() && IsDigit(text[j])) ++j;
      if (j - i > 20) {
        out.append(text.substr(i, 6));
        out += "...(" + std::to_string(j - i) + " digits)";
      } else {
        out.append(text.substr(i, j - i));
      }
      i = j;
      continue;
    }
    const std::size_t n = Utf8Length(text, i);
    if (n == 0) {
      if (text[i] == '\n' && i + 1 == text.size()) break;  // a trailing newline: dropped
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned char>(text[i]));
      out += buf;
      ++i;
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  if (out.size() > max_chars) {
    const std::size_t keep = max_chars / 2;
    std::size_t head = keep, tail = out.size() - keep;
    while (head > 0 && (static_cast<unsigned char>(out[head]) & 0xc0) == 0x80) --head;  // not inside a character
    while (tail < out.size() && (static_cast<unsigned char>(out[tail]) & 0xc0) == 0x80) ++tail;
    out = out.substr(0, head) + " ... (" + std::to_string(out.size() - head - (out.size() - tail)) +
          " characters left out) ... " + out.substr(tail);
  }
  return out;
}

}  // namespace tumbler
