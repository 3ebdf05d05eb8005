#pragma once
// Nothing half-written: output goes to a temporary name beside the target and is renamed onto
// it only when complete. If the writer is destroyed without Commit() (an exception, an early
// return), the temporary is removed and the target is left untouched.
#include <filesystem>

namespace tumbler {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Where to write now: "<dir>/.<name>.tmp-<pid>-<n>".
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  // Renames the temporary onto the target (atomic on one file system).
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

}  // namespace tumbler
