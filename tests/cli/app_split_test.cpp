// End to end: `tumbler` maps no OpenCV (the imaging commands run in `tumbler-vision`, which
// `tumbler` execs with the same command line), and the hand-over is invisible to the user:
// help, exit codes, one-line errors, global flags before or after the subcommand.
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "cli/run_cli.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::LineCount;
using tumbler::testing::RunCli;
const fs::path kTmp = TUMBLER_TEST_TMP;

std::string Capture(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  ::pclose(p);
  return out;
}

TEST(CliAppSplit, TumblerLinksNoOpenCvGdalOrFfmpeg) {
  const std::string libs = Capture(std::string("ldd '") + TUMBLER_BIN + "' 2>&1");
  ASSERT_NE(libs.find("libc.so"), std::string::npos) << libs;  // ldd really listed the closure
  for (const char* lib : {"libopencv", "libgdal", "libavcodec", "libavformat", "libgst"})
    EXPECT_EQ(libs.find(lib), std::string::npos) << TUMBLER_BIN << " needs " << lib << ":\n" << libs;
  // The imaging binary beside it is the one that has them.
  const fs::path vision = fs::path(TUMBLER_BIN).parent_path() / "tumbler-vision";
  ASSERT_TRUE(fs::exists(vision));
  EXPECT_NE(Capture("ldd '" + vision.string() + "' 2>&1").find("libopencv_imgproc"), std::string::npos);
}

TEST(CliAppSplit, HelpListsEveryCommandAndImagingHelpIsTheCommands) {
  const auto top = RunCli("--help");
  EXPECT_EQ(top.exit_code, 0);
  for (const char* c : {"geometry", "info", "fit", "compare", "sim", "export", "observe", "import", "track",
                        "calibrate", "band", "section", "render"})
    EXPECT_NE(top.out.find(std::string("\n  ") + c + " "), std::string::npos) << c << "\n" << top.out;
  EXPECT_NE(top.out.find("Track the tracer bead at the wall"), std::string::npos);

  const auto track = RunCli("track --help");
  EXPECT_EQ(track.exit_code, 0) << track.err;
  for (const char* o : {"--tracer-color", "--wall-camera", "--max-passes", "--method", "Usage: tumbler track"})
    EXPECT_NE(track.out.find(o), std::string::npos) << o << "\n" << track.out;
  // Global flags before the subcommand do not get in the way of its help either.
  const auto band = RunCli("--json band --help");
  EXPECT_EQ(band.exit_code, 0) << band.err;
  EXPECT_NE(band.out.find("--axis"), std::string::npos) << band.out;
}

TEST(CliAppSplit, ImagingInputErrorsAreOneLineAndExitTwo) {
  // -q everywhere: without it band prints a progress line per image before the error.
  const std::string missing = (kTmp / "no_such_top_view.png").string();
  for (const std::string& args : {"band '" + missing + "' -q", "--json band '" + missing + "' --quiet",
                                  "-q band '" + missing + "' --json", "band --axis z '" + missing + "'"}) {
    const auto r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(LineCount(r.err), 1) << args << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("tumbler", 0), 0u) << r.err;
    if (args.find("json") == std::string::npos) {
      EXPECT_TRUE(r.out.empty()) << r.out;
    } else {  // --json: the error as one object on stdout
      EXPECT_NE(r.out.find("\"exit_code\":2"), std::string::npos) << r.out;
    }
  }
  // An unknown option is CLI11's error, named after the subcommand, as for the other commands.
  const auto bad = RunCli("section --no-such-option x.png");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(LineCount(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("tumbler section: "), std::string::npos) << bad.err;
}

TEST(CliAppSplit, MissingVisionBinaryIsOneClearLine) {
  const fs::path dir = kTmp / ("lonely_tumbler_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path lonely = dir / "tumbler";
  fs::copy_file(TUMBLER_BIN, lonely, fs::copy_options::overwrite_existing);
  const std::string out = (dir / "out").string(), err = (dir / "err").string();
  const int status = std::system(("'" + lonely.string() + "' track --help >'" + out + "' 2>'" + err + "'").c_str());
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string e = tumbler::testing::Slurp(err);
  EXPECT_EQ(LineCount(e), 1) << e;
  EXPECT_NE(e.find("tumbler-vision"), std::string::npos) << e;
  EXPECT_TRUE(tumbler::testing::Slurp(out).empty());
  // The commands that live in `tumbler` itself do not need it.
  EXPECT_EQ(std::system(("'" + lonely.string() + "' geometry --help >/dev/null 2>&1").c_str()), 0);
  fs::remove_all(dir);
}

// A tumbler-vision handed the command line by the `tumbler` of another build (an old copy left
// beside a new tumbler: the imaging commands would run old code without a word) refuses in one
// line naming both commits, exit 2, stdout empty; handed over by its own build it runs.
TEST(CliAppSplit, VisionBinaryOfAnotherBuildRefusesTheHandOver) {
  const fs::path vision = fs::path(TUMBLER_BIN).parent_path() / "tumbler-vision";
  const fs::path out = kTmp / ("stale_out_" + std::to_string(::getpid())),
                 err = kTmp / ("stale_err_" + std::to_string(::getpid()));
  const int status = std::system(("TUMBLER_HANDED_OVER_BY_COMMIT=0123456789ab '" + vision.string() +
                                  "' track --help >'" + out.string() + "' 2>'" + err.string() + "'")
                                     .c_str());
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string e = tumbler::testing::Slurp(err);
  EXPECT_EQ(LineCount(e), 1) << e;
  EXPECT_NE(e.find("0123456789ab"), std::string::npos) << e;
  EXPECT_NE(e.find("another build"), std::string::npos) << e;
  EXPECT_TRUE(tumbler::testing::Slurp(out).empty());
  fs::remove(out);
  fs::remove(err);
  // Through `tumbler` (its own commit handed over) the same command runs.
  EXPECT_EQ(RunCli("track --help").exit_code, 0);
}

}  // namespace
