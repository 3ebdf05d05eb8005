#pragma once
// One line means one line. Every message the command prints (errors, warnings) passes through
// OneLine: control characters (a newline in a value, raw binary bytes) and invalid UTF-8 are
// written as \xNN, runs of more than 20 digits (a library printing a double's full range) are
// cut to their first digits and their length, and a text longer than `max_chars` keeps its head
// and tail around " ... " (a 2 MB value is not echoed whole).
#include <cstddef>
#include <string>
#include <string_view>

namespace tumbler {

std::string OneLine(std::string_view text, std::size_t max_chars = 600);

}  // namespace tumbler
