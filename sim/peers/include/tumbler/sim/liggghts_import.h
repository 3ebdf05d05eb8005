#pragma once
// LIGGGHTS (and LAMMPS) text dumps -> H5MD snapshots (tumbler's store), so `tumbler observe`
// and `tumbler compare` work on a LIGGGHTS run unchanged.
//
// A dump file holds one or more frames, each
//   ITEM: TIMESTEP            <step>
//   ITEM: NUMBER OF ATOMS     <n>
//   ITEM: BOX BOUNDS <flags>  3 lines "lo hi"
//   ITEM: ATOMS <col> <col>...   n rows
// Columns are read by name: id, type, x y z (or xu yu zu) are required; vx vy vz,
// omegax omegay omegaz, radius (or diameter) are optional. Frames may come as several per file
// or one file per frame (dump.*), in any order: they are ordered by timestep, atoms by id.
// Atom types map to tumbler species as the exporter assigns them (liggghts_export.h):
//   1 -> 0 (dark bead), 2 -> -1 (wall), 3 -> 1 (light/band), 4 -> 2 (tracer), t > 4 -> t - 2.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace tumbler::sim {

// Tumbler species of a LIGGGHTS atom type (see above).
std::int32_t SpeciesOfLiggghtsType(int type);

// One frame of a dump, atoms sorted by id.
struct DumpFrame {
  std::int64_t timestep = 0;
  std::filesystem::path file;                   // where it came from
  int line = 0;                                 // line of its "ITEM: TIMESTEP"
  double box[3][2] = {{0, 0}, {0, 0}, {0, 0}};  // BOX BOUNDS lo/hi per axis, m
  std::vector<std::int64_t> id;                 // (n), ascending
  std::vector<int> type;                        // (n)
  std::vector<double> position;                 // (n x 3), m
  std::vector<double> velocity;                 // (n x 3), m/s; empty if the dump lacks vx vy vz
  std::vector<double> angular_velocity;         // (n x 3), rad/s; empty if it lacks omegax..z
  std::vector<double> radius;                   // (n), m; empty if it lacks radius/diameter
  std::size_t size() const { return id.size(); }
};

// Where a frame starts (the index of a dump, built without parsing the atom rows).
struct DumpFrameRef {
  std::int64_t timestep = 0;
  std::filesystem::path file;
  std::uint64_t offset = 0;  // byte offset of its "ITEM: TIMESTEP" line
  int line = 0;              // its line number (1-based)
  std::int64_t atoms = 0;    // NUMBER OF ATOMS
};

// Lists the frames of the files, ordered by timestep (InputError "file:line: ..." on a broken
// header, or when two frames have the same timestep: "<a>:<line> and <b>:<line>: timestep N
// appears twice").
std::vector<DumpFrameRef> IndexDumps(const std::vector<std::filesystem::path>& files);

// Parses one frame (InputError "file:line: ..." naming what was expected: a missing required
// column, a short row, a non-number, a duplicate id, fewer rows than NUMBER OF ATOMS).
DumpFrame ReadDumpFrame(const DumpFrameRef& ref);

// All frames of one file, in file order (convenience for tests and small files).
std::vector<DumpFrame> ReadDumpFile(const std::filesystem::path& file);

struct LiggghtsImportOptions {
  std::vector<std::filesystem::path> dumps;  // dump files (any order; a folder is not allowed)
  std::filesystem::path output;              // RUN.h5
  // Time step, s: time = step * dt. 0: read it from "tumbler_export.json" beside the dumps
  // (written by `tumbler export liggghts`); an InputError if neither exists.
  double dt = 0.0;
  std::string author;  // /h5md/author of the output; "" = core DefaultAuthor()
  // The scene the run came from (goes to /meta source). Empty: "scene.toml" beside the dumps
  // (the exporter copies it there) if present.
  std::filesystem::path scene;
  bool IsValid(std::string* why) const;  // dumps non-empty, output set, dt >= 0 and finite
};

struct LiggghtsImportSummary {
  std::size_t frames = 0;
  std::size_t particles = 0;  // per frame (wall atoms excluded)
  std::int64_t first_step = 0, last_step = 0;
  double first_time = 0.0, last_time = 0.0;  // s
  double dt = 0.0;                           // s, as used
  std::string dt_source;                     // "--dt" | "<dir>/tumbler_export.json"
  std::string scene;                         // path of the scene stored in /meta ("" if none found)
  // Settling steps before the rotation (rotation_start.txt, written by the exported deck).
  std::optional<std::int64_t> rotation_start_step;
  std::vector<std::string> warnings;
};

// Reads the dumps (frame by frame: memory ~ one frame) and writes an H5MD store at
// options.output: /particles/all/{position, velocity, angular_velocity, species, diameter};
// with rotation_start.txt beside the dumps (the exported deck resets the timestep to 0 when
// the rotation starts): step = settling steps + LIGGGHTS timestep, time = LIGGGHTS timestep *
// dt (s since the rotation started), as `tumbler sim` writes them (run.h); without it
// step = LIGGGHTS timestep, time = step * dt. /meta: kind = simulation, source = the scene
// text (if found), effects = those listed in tumbler_export.json, extra "engine" =
// "LIGGGHTS", "dt", "dumps" (the first file name and count), "rotation_start_step" when known.
// Wall atoms (type 2) are left out. Every frame must hold the same atom ids (InputError naming
// the frame otherwise). Nothing is written unless all frames parse.
LiggghtsImportSummary ImportLiggghts(const LiggghtsImportOptions& options);

}  // namespace tumbler::sim
