#include "tumbler/core/outputs.h"

#include <system_error>

#include <sys/stat.h>

#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"

namespace tumbler {
namespace {

namespace fs = std::filesystem;

// The same file: the same inode (links of any kind), or the same normalised path (a file
// that does not exist yet).
bool SameFile(const fs::path& a, const fs::path& b) {
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  std::error_code ea, eb;
  const fs::path ca = fs::weakly_canonical(a, ea), cb = fs::weakly_canonical(b, eb);
  return !ea && !eb && ca == cb;
}

}  // namespace

void CheckOutputs(const OutputSet& set) {
  for (const fs::path& out : set.files) {
    if (out.empty()) continue;
    for (const fs::path& in : set.inputs) {
      if (in.empty()) continue;
      if (SameFile(out, in)) {
        throw InputError(out.string() + ": this output is the input " + in.string() +
                         " (an output never replaces an input; give another output name)");
      }
    }
    RefuseNonRegularOutput(out);
    const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      throw InputError(out.string() + ": output folder '" + dir.string() + "' does not exist");
    }
  }
  for (const fs::path& folder : set.folders) {
    if (folder.empty()) continue;
    std::error_code ec;
    const fs::file_status st = fs::status(folder, ec);
    if (fs::exists(st) && !fs::is_directory(st)) {
      throw InputError(folder.string() + ": exists and is not a folder (this output is a folder of files)");
    }
    for (const fs::path& in : set.inputs) {
      if (!in.empty() && SameFile(folder, in)) {
        throw InputError(folder.string() + ": this output folder is the input " + in.string());
      }
    }
  }
}

}  // namespace tumbler
