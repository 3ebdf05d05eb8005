#pragma once
// The HDF5 store: one file kind for both sides (experiment TRACKS.h5, simulation RUN.h5).
// No HDF5 header here (pimpl); the HDF5 C API is used in core/src only.
//
// Layout of every file written by StoreWriter (H5MD 1.1 + our groups; docs/formats.md):
//   /h5md                          +version = int32[2] {1, 1}
//     /author                      +name: the person (StoreWriterOptions::author)
//     /creator                     +name = "tumbler", +version = tumbler::kVersion
//     /modules/units               +version = int32[2] {1, 0}, +system = "SI"
//                                  (these strings fixed-length, ASCII where they are)
//   /meta                          +kind = "experiment" | "simulation", +source (string),
//                                  +source_name, +tool_version, +tool_commit (the build's git
//                                  commit, core/build_commit.cmake), +effects (string[n]),
//                                  +<extra key> for every FileMeta::extra entry: float64 or
//                                  int64 scalar for a number, string for text (meta_value.h)
//   /particles/all                 (only when frames were appended)
//     /box                         +dimension = 3, +boundary = ["none","none","none"]
//     /position/{value,step,time}  value float64 (frames x N x 3) m      +unit "m"
//     /velocity/...                value float64 (frames x N x 3)        +unit "m s-1"
//     /angular_velocity/...        value float64 (frames x N x 3)        +unit "rad s-1"
//                                  step int64 (frames), time float64 (frames) +unit "s"
//     /species                     int32 (N): time-independent (the first frame's)
//     /diameter                    float64 (N) +unit "m": time-independent
//     /id                          int64 (N): particle i has id i (tables' `id` columns)
//     value/step/time datasets: chunked, deflate-compressed, unlimited first dimension.
//     Every `unit` is a fixed-length ASCII string in the units module's grammar.
//   /observations/<table>/<column> see observations.h
//   /observations/<path>, /<anything>  Arrays written with WriteArray
// Files written before this layout (tumbler 0.1.0 up to the H5MD units module) store species
// and diameter per frame (/species/{value,step,time}), have no /id, and keep /meta numbers as
// text; StoreReader reads both, and Resume continues a partial file in its own layout.
// Beside RUN.h5, Commit() writes RUN.xdmf (XDMF 3: a temporal collection of Polyvertex grids,
// one per frame, with the per-particle attributes) so ParaView's default reader opens the
// snapshots. Both appear atomically.
//
// Thread safety: none (serial HDF5). Call from one thread.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tumbler/core/meta_value.h"
#include "tumbler/core/observations.h"

namespace tumbler {

enum class FileKind { kExperiment, kSimulation };
const char* ToString(FileKind kind);  // "experiment" | "simulation"

// The /meta group.
struct FileMeta {
  FileKind kind = FileKind::kSimulation;
  std::string source;                      // the scene TOML text or the calibration JSON text (verbatim)
  std::string source_name;                 // where it came from, e.g. "scene.toml" (may be empty)
  std::string tool_version;                // empty on write = tumbler::kVersion; on read: what the file says
  std::string tool_commit;                 // empty on write = the build's commit (tumbler::kCommit); on read:
                                           // what the file says ("" for files written before it was kept)
  std::vector<std::string> effects;        // what was active, e.g. {"friction", "rough_wall"}
  std::map<std::string, MetaValue> extra;  // free keys: numbers or text (keys must not
                                           // clash with the names above; see IsValid)
  bool IsValid(std::string* why) const;
};

// One snapshot to append, non-owning (no copy of the caller's arrays). All spans row-major.
// A std::vector<Eigen::Vector3d> v passes as std::span<const double>(v.data()->data(), 3 * v.size()).
// The first frame appended fixes N and which of the optional fields the file stores; every
// later frame must give the same fields with the same N, a larger step, and the first frame's
// species and diameters (stored once; a programming mistake otherwise: std::invalid_argument).
struct FrameView {
  std::int64_t step = 0;                     // integration step
  double time = 0.0;                         // s
  std::span<const double> position;          // (N x 3), m          required
  std::span<const double> velocity;          // (N x 3), m/s        optional (empty = absent)
  std::span<const double> angular_velocity;  // (N x 3), rad/s      optional
  std::span<const std::int32_t> species;     // (N), index          optional
  std::span<const double> diameter;          // (N), m              optional
};

// One snapshot read back (owning). Absent fields are empty.
struct Frame {
  std::int64_t step = 0;
  double time = 0.0;                     // s
  std::vector<double> position;          // (N x 3), m
  std::vector<double> velocity;          // (N x 3), m/s
  std::vector<double> angular_velocity;  // (N x 3), rad/s
  std::vector<std::int32_t> species;     // (N)
  std::vector<double> diameter;          // (N), m

  std::size_t particles() const { return position.size() / 3; }
  FrameView view() const;
};

// Particles of `frame` whose position is not finite (NaN or inf). Readers of snapshots (observe,
// render) count them and warn: such particles cannot be measured or drawn and are left out.
std::size_t NonFiniteParticles(const Frame& frame);

struct StoreWriterOptions {
  // false: the file is written under a unique hidden temporary name (AtomicFile) and removed
  //        if the writer is destroyed without Commit().
  // true:  the temporary is "<target>.partial" (PartialPath), the file is closed after every
  //        call (so a kill -9 between calls leaves a consistent file), and it is KEPT when the
  //        writer is destroyed without Commit(), so StoreWriter::Resume can continue it.
  //        Call Discard() to remove it explicitly.
  bool resumable = false;
  int deflate_level = 4;         // 0 (off) .. 9
  std::size_t chunk_frames = 1;  // frames per chunk along the (unlimited) frame dimension
  bool write_xdmf = true;        // write "<target stem>.xdmf" on Commit when frames exist
  std::string author;            // /h5md/author name: the person; "" = DefaultAuthor()

  bool IsValid(std::string* why) const;
};

// The author a file names when none is given: $TUMBLER_AUTHOR if set and not empty, else the
// login name of the user running the program, else "unknown".
std::string DefaultAuthor();

// Writes one store file. Create it (nothing appears at the target), write meta / frames /
// tables / arrays in any order, then Commit(). Errors writing the file throw InputError
// naming the file.
class StoreWriter {
 public:
  // "<target>.partial": the deterministic temporary of a resumable writer.
  static std::filesystem::path PartialPath(const std::filesystem::path& target);

  // Starts a new file (an existing temporary of the same name is replaced). The target is not
  // touched until Commit(). Throws InputError if the folder does not exist / is not writable.
  explicit StoreWriter(std::filesystem::path target, StoreWriterOptions options = {});

  // Continues the partial file of an interrupted resumable writer: opens PartialPath(target),
  // drops every snapshot frame with step > last_step (the step of the checkpoint resumed from),
  // so appending the frames again yields the same content as an uninterrupted run. Meta,
  // tables and arrays already in the file stay (rewrite them to replace them).
  // options.resumable is forced true. Throws InputError if there is no partial file, or it is
  // damaged, or not a tumbler store.
  static StoreWriter Resume(std::filesystem::path target, std::int64_t last_step, StoreWriterOptions options = {});

  ~StoreWriter();
  StoreWriter(StoreWriter&&) noexcept;
  StoreWriter& operator=(StoreWriter&&) noexcept;
  StoreWriter(const StoreWriter&) = delete;
  StoreWriter& operator=(const StoreWriter&) = delete;

  // (Re)writes /meta. Throws InputError if !meta.IsValid.
  void WriteMeta(const FileMeta& meta);

  // Appends one snapshot to /particles/all/*/{value,step,time}.
  void AppendFrame(const FrameView& frame);
  std::size_t frame_count() const;
  std::size_t particle_count() const;  // 0 before the first frame
  std::int64_t last_step() const;      // step of the last frame; -1 when there is none

  // (Re)writes /observations/<table.name> (an existing group of that name is replaced).
  // Throws InputError if !table.IsValid.
  void WriteTable(const ObservationTable& table);
  // Writes one Array as a dataset at an absolute path, e.g. "/observations/field/velocity" or
  // "/checkpoint/position"; missing parent groups are created; an existing one is replaced.
  // Paths under /h5md, /meta and /particles are refused (std::invalid_argument).
  void WriteArray(const std::string& path, const Array& array);
  // Removes a group or dataset (e.g. "/checkpoint" before Commit). No-op when absent.
  void Remove(const std::string& path);

  // Flushes everything to disk (H5Fflush + fsync). Resumable writers are already closed
  // between calls; call this before writing a checkpoint that refers to the frames so far.
  void Flush();

  // Closes the file, writes the XDMF sidecar (if frames and options.write_xdmf), and renames
  // both onto their targets. After Commit() only target() may be called.
  void Commit();
  // Closes and removes the temporary (also a resumable one). The writer is done.
  void Discard();

  const std::filesystem::path& target() const;
  const std::filesystem::path& temp_path() const;

 private:
  struct Impl;
  explicit StoreWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Reads a store file. Open() rejects, with InputError naming the file and what was expected:
// a missing file, a non-HDF5 file, a truncated/damaged HDF5 file, an HDF5 file that is not a
// tumbler store (no /h5md with version {1, x}, or no /meta with a valid kind).
class StoreReader {
 public:
  explicit StoreReader(const std::filesystem::path& path);
  ~StoreReader();
  StoreReader(StoreReader&&) noexcept;
  StoreReader& operator=(StoreReader&&) noexcept;
  StoreReader(const StoreReader&) = delete;
  StoreReader& operator=(const StoreReader&) = delete;

  const std::filesystem::path& path() const;
  const FileMeta& meta() const;

  bool has_snapshots() const;               // /particles/all/position exists
  std::size_t frame_count() const;          // 0 without snapshots
  std::size_t particle_count() const;       // N; 0 without snapshots
  std::vector<std::int64_t> steps() const;  // (frames)
  std::vector<double> times() const;        // (frames), s
  // Frame i (0-based, i < frame_count(); else InputError). Fields the file lacks stay empty.
  Frame ReadFrame(std::size_t i) const;

  std::vector<std::string> table_names() const;  // groups under /observations with `columns`
  bool has_table(const std::string& name) const;
  // InputError "<file>: /observations/<name>: ..." when missing or malformed.
  ObservationTable ReadTable(const std::string& name) const;

  bool has_array(const std::string& path) const;
  Array ReadArray(const std::string& path) const;  // InputError when missing / not numeric
  // The dataset's shape without reading it (check a size before allocating for it);
  // InputError when missing.
  std::vector<std::size_t> ArrayShape(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tumbler
