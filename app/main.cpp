// tumbler: the command. A table of subcommands, each a thin call into a library.
// Compiled twice (app/CMakeLists.txt): into `tumbler-vision` (TUMBLER_APP_VISION: every command
// runs here, OpenCV linked) and into `tumbler`, which links no OpenCV and hands the imaging
// commands (marked TUMBLER_VISION below) to tumbler-vision beside it (app/vision_forward.cpp).
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "tumbler/core/build_commit.h"
#include "tumbler/core/cleanup.h"
#include "tumbler/core/error.h"
#include "tumbler/core/one_line.h"
#include "tumbler/core/version.h"

#ifdef TUMBLER_APP_VISION
#define TUMBLER_VISION(attach) attach
#else
#define TUMBLER_VISION(attach) AttachInVision
#endif

namespace tumbler::app {
namespace {

// The one table of subcommands (the command-line contract: README.md, "Commands").
const Command kCommands[] = {
    {"geometry", "Free-surface geometry of a partly filled tumbler (level, half width, tau/T(z))", AttachGeometry},
    {"info", "What a tumbler HDF5 file holds: meta, snapshot frames, observation tables", AttachInfo},
    {"fit", "Fit Gaussian peaks on a baseline to a two-column text file (x y)", AttachFit},
    {"compare", "Experiment vs simulation: a self-contained HTML report with figures", AttachCompare},
    {"sim", "Run a scene (DEM): fill, settle, rotate; H5MD snapshots, checkpoints, --resume", AttachSim},
    {"export", "Export a scene to another engine: `export liggghts` (LIGGGHTS deck, STL wall, mpirun script)",
     AttachExport},
    {"observe", "(Re)compute a run's observations from its snapshots: passes, residence, free surface, ...",
     AttachObserve},
    {"drift",
     "The paper's drift statistics on passes: bins of 1.25 d, 95 % CIs, weighted cubic, lack-of-fit test, maximum",
     AttachDrift},
    {"trajectory", "Fig. 9: the mean trajectory through a run's mean velocity field, and its passes (drift per pass)",
     AttachTrajectory},
    {"fit-material",
     "Fit the material (friction, restitution) to an experiment: a design of matched DEM runs, 95 % intervals",
     TUMBLER_VISION(AttachFitMaterial)},
    {"import", "Import another engine's run: `import liggghts` (text dumps -> H5MD snapshots)", AttachImport},
    {"track", "Track the tracer bead at the wall in a video: detections, sightings, passes (dz per pass)",
     TUMBLER_VISION(AttachTrack)},
    {"calibrate", "Camera calibration: `calibrate chessboard` (intrinsics from chessboard photos)",
     TUMBLER_VISION(AttachCalibrate)},
    {"band", "Band of light beads on the free surface (top views): Gaussian centre, width, vs rotations",
     TUMBLER_VISION(AttachBand)},
    {"section", "Segment a gelatin cross-section photo: light/dark beads, gelatin, band edges per row",
     TUMBLER_VISION(AttachSection)},
    {"repose", "Dynamic angle of repose from photos along the axis (backlit bed): per image and mean, deg",
     TUMBLER_VISION(AttachRepose)},
    {"render", "Render a run's snapshots as the experiment's pictures (wall video, top views, sections) with truth",
     TUMBLER_VISION(AttachRender)},
};

// Every error ends the same way: one line on stderr (OneLine: no library line breaks, no 2 MB
// value echoed whole) and, with --json, one JSON object on stdout saying the same, so a script
// reading stdout always gets an object.
int Fail(const std::string& line, int code, bool json) {
  const std::string one = OneLine(line);
  std::fprintf(stderr, "%s\n", one.c_str());
  std::fflush(stderr);
  if (json) {
    std::fputs((nlohmann::json{{"error", one}, {"exit_code", code}}.dump() + "\n").c_str(), stdout);
    std::fflush(stdout);
  }
  return code;
}

int Main(int argc, char** argv, bool json_asked) {
#ifdef TUMBLER_APP_VISION
  if (const std::string stale = HandOverMismatch(); !stale.empty()) return Fail(stale, 2, json_asked);
#endif
  CLI::App app{
      "tumbler: measure granular tumbler experiments, run the matched DEM simulation, compare.\n"
      "All quantities are SI (m, s, kg, rad) unless an option says otherwise.",
      "tumbler"};
  app.set_version_flag("--version", std::string(kVersion) + " (commit " + kCommit + ")");
  app.require_subcommand(1);
  app.fallthrough();
  GlobalFlags flags;
  flags.command_line.assign(argv, argv + argc);
  app.add_flag("--json", flags.json, "Print the result as one JSON object on stdout");
  app.add_flag("-q,--quiet", flags.quiet, "No progress lines on stderr");
  app.add_option("--author", flags.author,
                 "The person the HDF5 files written name as /h5md/author (default: $TUMBLER_AUTHOR, else the "
                 "login name)");

  Action action;
  for (const Command& c : kCommands) {
    CLI::App* sub = app.add_subcommand(c.name, c.summary);
    Action a = c.attach(*sub, flags);
    sub->callback([&action, a] { action = a; });
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string where = "tumbler";
    for (const CLI::App* sub : app.get_subcommands()) where += " " + sub->get_name();
    return Fail(where + ": " + e.what() + " (see --help)", 2, json_asked || flags.json);
  }
  try {
    return action ? action() : 2;
  } catch (const InputError& e) {
    return Fail(std::string("tumbler: ") + e.what(), 2, flags.json);
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the user gave that the system refuses (too long, no permission, not a folder).
    std::string what = e.code().message();
    if (!e.path1().empty()) what = e.path1().string() + ": " + what;
    return Fail("tumbler: " + what, 2, flags.json);
  }
}

}  // namespace
}  // namespace tumbler::app

int main(int argc, char** argv) {
  tumbler::InstallSignalCleanup();  // before any other thread exists (cleanup.h)
  bool json = false;                // --json anywhere: errors as JSON too, even parse errors
  for (int i = 1; i < argc; ++i) json = json || std::strcmp(argv[i], "--json") == 0;
  try {
    return tumbler::app::Main(argc, argv, json);
  } catch (const std::exception& e) {
    return tumbler::app::Fail(std::string("tumbler: internal error: ") + e.what(), 1, json);
  }
}
