#include "tumbler/core/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tumbler/core/error.h"

namespace tumbler {

namespace {
std::atomic<unsigned> g_counter{0};  // only makes temporary names unique within a process

const char* KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::filesystem::path TempName(const std::filesystem::path& target) {
  const auto dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InputError(target.string() + ": output folder '" + dir.string() + "' does not exist");
  }
  return dir /
         ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter++));
}
}  // namespace

void RefuseNonRegularOutput(const std::filesystem::path& target) {
  struct stat st {};
  if (::stat(target.c_str(), &st) != 0) return;  // absent (or a dangling link): fine
  if (S_ISREG(st.st_mode)) return;
  throw InputError(target.string() + ": exists and is " + KindOf(st.st_mode) +
                   " (an output is written as a new regular file; give a file name)");
}

AtomicFile::AtomicFile(std::filesystem::path target)
    : target_(std::move(target)), temp_(TempName(target_)), registered_(temp_) {
  RefuseNonRegularOutput(target_);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicFile::Write(std::string_view bytes) {
  auto fail = [&](int err) { throw InputError(target_.string() + ": cannot write (" + std::strerror(err) + ")"); };
  const int fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) fail(errno);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t k = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) {
      const int err = k < 0 ? errno : ENOSPC;
      ::close(fd);
      fail(err);
    }
    done += static_cast<std::size_t>(k);
  }
  if (::close(fd) != 0) fail(errno);
}

void AtomicFile::Commit() {
  RefuseNonRegularOutput(target_);  // created meanwhile?
  std::error_code ec;
  std::filesystem::rename(temp_, target_, ec);
  if (ec) throw InputError(target_.string() + ": cannot write (" + ec.message() + ")");
  committed_ = true;
  registered_.Release();
}

OutputBatch::~OutputBatch() {
  if (committed_) return;
  files_.clear();  // removes the temporaries
  for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
    std::error_code ec;
    std::filesystem::remove_all(*it, ec);
  }
}

void OutputBatch::CreateFolder(const std::filesystem::path& folder) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(folder, ec);
  if (std::filesystem::is_directory(st)) return;
  if (std::filesystem::exists(st))
    throw InputError(folder.string() + ": exists and is not a folder (this output is a folder of files)");
  if (folder.has_parent_path() && folder.parent_path() != folder) CreateFolder(folder.parent_path());
  if (!std::filesystem::create_directory(folder, ec) && !std::filesystem::is_directory(folder))
    throw InputError(folder.string() + ": cannot create the folder (" +
                     (ec ? ec.message() : std::string("not permitted?")) + ")");
  created_.push_back(folder);
  created_guards_.emplace_back(folder);
}

AtomicFile& OutputBatch::Add(const std::filesystem::path& target) {
  files_.push_back(std::make_unique<AtomicFile>(target));
  return *files_.back();
}

void OutputBatch::Add(const std::filesystem::path& target, std::string_view bytes, bool executable) {
  AtomicFile& f = Add(target);
  f.Write(bytes);
  if (executable) {
    std::error_code ec;
    std::filesystem::permissions(
        f.temp_path(),
        std::filesystem::perms::owner_exec | std::filesystem::perms::group_exec | std::filesystem::perms::others_exec,
        std::filesystem::perm_options::add, ec);
    if (ec) throw InputError(target.string() + ": cannot make it executable (" + ec.message() + ")");
  }
}

void OutputBatch::Commit() {
  for (auto& f : files_) f->Commit();
  committed_ = true;
  created_guards_.clear();
}

void WriteFileAtomically(const std::filesystem::path& target, std::string_view bytes, bool executable) {
  OutputBatch batch;
  batch.Add(target, bytes, executable);
  batch.Commit();
}

}  // namespace tumbler
