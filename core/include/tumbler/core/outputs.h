#pragma once
// The one check every command makes of its outputs before it does any work (nothing is read,
// computed or written first):
//  - an output that is one of the command's inputs, or resolves to one (symbolic links, "..",
//    hard links: the same file), is refused: an output never replaces an input;
//  - an output file that exists and is not a regular file (a directory, a device such as
//    /dev/null, a FIFO, a socket) is refused: the atomic rename would replace it;
//  - an output folder (OutputSet::folders: e.g. `export liggghts -o DIR`) that exists and is
//    not a directory is refused;
//  - the folder an output file goes into must exist.
// Then every file is written through AtomicFile (atomic_file.h).
#include <filesystem>
#include <string>
#include <vector>

namespace tumbler {

struct OutputSet {
  // What the command reads: files, or printf/glob patterns (only names that exist as files
  // are compared). Empty entries are ignored.
  std::vector<std::filesystem::path> inputs = {};
  // The files it writes, sidecars included (e.g. RUN.h5 and RUN.xdmf). Empty entries ignored.
  std::vector<std::filesystem::path> files = {};
  // Folders it creates or fills (e.g. the figures folder of a report). Empty entries ignored.
  std::vector<std::filesystem::path> folders = {};
};

// Throws InputError (one line naming the output and why) when an output is refused.
void CheckOutputs(const OutputSet& set);

}  // namespace tumbler
