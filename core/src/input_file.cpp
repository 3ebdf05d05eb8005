#include "tumbler/core/input_file.h"

#include <system_error>

#include "tumbler/core/error.h"

namespace tumbler {

void CheckInputFile(const std::filesystem::path& file, const std::string& expected) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(file, ec);
  const std::string name = file.string();
  if (!std::filesystem::exists(st)) {
    if (ec && ec != std::errc::no_such_file_or_directory)
      throw InputError(name + ": cannot read (" + ec.message() + "); expected " + expected);
    throw InputError(name + ": no such file (expected " + expected + ")");
  }
  if (std::filesystem::is_directory(st)) throw InputError(name + ": is a folder; expected " + expected);
  if (!std::filesystem::is_regular_file(st))
    throw InputError(name + ": not a regular file (a FIFO or device?); expected " + expected);
}

}  // namespace tumbler
