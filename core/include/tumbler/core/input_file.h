#pragma once
// The check every reader of a user's file makes before opening it: it exists, and it is a
// regular file (a folder would read as empty and mislead; a FIFO would block the command
// forever). One line naming the file and what was expected otherwise.
#include <filesystem>
#include <string>

namespace tumbler {

// Throws InputError "<file>: no such file (expected <expected>)", "<file>: is a folder
// (expected ...)", "<file>: not a regular file (a FIFO or device?); expected ...".
void CheckInputFile(const std::filesystem::path& file, const std::string& expected);

}  // namespace tumbler
