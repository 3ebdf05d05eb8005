#pragma once
// Nothing half-written: output goes to a temporary name beside the target and is renamed onto
// it only when complete. If the writer is destroyed without Commit() (an exception, an early
// return), the temporary is removed and the target is left untouched; if the process is
// stopped by SIGTERM, SIGINT or SIGHUP meanwhile, the temporary is removed too (cleanup.h).
#include <filesystem>
#include <memory>
#include <string_view>
#include <vector>

#include "tumbler/core/cleanup.h"

namespace tumbler {

class AtomicFile {
 public:
  // Throws InputError when the target's folder does not exist, or the target exists and is
  // not a regular file (a directory, device, FIFO or socket is never replaced).
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Where to write now: "<dir>/.<name>.tmp-<pid>-<n>".
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  // Writes `bytes` as the whole temporary, checking every write and the close; throws
  // InputError "<target>: cannot write (<reason>)" (e.g. "No space left on device").
  void Write(std::string_view bytes);
  // Renames the temporary onto the target (atomic on one file system).
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  ScopedTemporary registered_;
  bool committed_ = false;
};

// The outputs of one command that appear together or not at all (a video and its truth files,
// a deck and its scripts, labels and observations): each is complete under its temporary name
// before Commit() renames them all. Destroyed without Commit() (an error), every temporary is
// removed, and so is a folder the batch created. A signal removes them too (cleanup.h).
class OutputBatch {
 public:
  OutputBatch() = default;
  ~OutputBatch();
  OutputBatch(const OutputBatch&) = delete;
  OutputBatch& operator=(const OutputBatch&) = delete;

  // Creates `folder` (and its missing parents) if it does not exist; InputError if it cannot,
  // or exists and is not a folder.
  void CreateFolder(const std::filesystem::path& folder);
  // A file of the batch: write it at its temp_path() (or with Write()).
  AtomicFile& Add(const std::filesystem::path& target);
  // A file of the batch with these bytes, written now (checked).
  void Add(const std::filesystem::path& target, std::string_view bytes, bool executable = false);
  // Renames every file onto its target, in the order added.
  void Commit();

 private:
  std::vector<std::unique_ptr<AtomicFile>> files_;
  std::vector<std::filesystem::path> created_;  // folders this batch made, outermost first
  std::vector<ScopedTemporary> created_guards_;
  bool committed_ = false;
};

// AtomicFile(target).Write(bytes), then Commit(); `executable` adds the x permission bits.
void WriteFileAtomically(const std::filesystem::path& target, std::string_view bytes, bool executable = false);

// Throws InputError when `target` exists and is not a regular file (followed through links):
// "<target>: exists and is a directory (an output must be a file name)", likewise a device,
// FIFO or socket.
void RefuseNonRegularOutput(const std::filesystem::path& target);

}  // namespace tumbler
