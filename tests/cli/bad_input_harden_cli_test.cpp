// Bad input, tried as a hostile tester would: every command ends with one line and exit code 2
// (never 1, a signal or a hang), says what it left out instead of silently dropping it, refuses
// what it cannot afford before trying, and quotes what it writes into shell scripts.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>

#include "cli/harden_util.h"
#include "cli/run_cli.h"
#include "tumbler/core/store.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using tumbler::testing::CliResult;
using tumbler::testing::IsUserError;
using tumbler::testing::LineCount;
using tumbler::testing::RunCli;
using tumbler::testing::RunCliWithin;
using tumbler::testing::Slurp;

const std::string kSamples = std::string(TUMBLER_SOURCE_DIR) + "/data_samples/";

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

// The tiny tumbler with one line replaced: `key = value` in the table `[section]`.
std::string Tiny(const std::string& section = "", const std::string& line = "") {
  std::string s = R"(seed = 5
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"
diameter = 0.02
rpm = 30.0
fill = 0.3
[particles]
diameter = 0.002
[fill]
settle_speed = 0.02
settle_max_time = 0.05
[integration]
steps_per_collision = 10
duration = 0.02
)";
  if (section.empty()) return s;
  const std::string key = line.substr(0, line.find(' '));
  const std::size_t sec = s.find("[" + section + "]");
  const std::size_t at = s.find("\n" + key + " ", sec);
  if (at != std::string::npos && s.find("\n[", sec + 1) > at) {
    const std::size_t end = s.find('\n', at + 1);
    s.replace(at + 1, end - at - 1, line);
  } else {
    s.insert(s.find('\n', sec) + 1, line + "\n");
  }
  return s;
}

// ---- 7: what export liggghts writes into run.sh is quoted --------------------------------------

TEST(ExportQuoting, RunShQuotesEveryValue) {
  const fs::path d = Dir("export quoting dir");  // a space in the folder name too
  const fs::path out = d / "run lig";
  const std::string hostile = "my liggghts $(touch PWNED) `touch PWNED2` \"q\" 'q'";
  const auto r = RunCli("export liggghts '" + kSamples + "sphere_sample.toml' -o " + Q(out) + " --liggghts " + "\"" +
                        std::string("my liggghts \\$(touch PWNED) \\`touch PWNED2\\` \\\"q\\\" 'q'") + "\" -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out / "run.sh"));
  EXPECT_EQ(std::system(("sh -n " + Q(out / "run.sh")).c_str()), 0);
  // Run it with an mpirun that prints its arguments one per line.
  fs::create_directories(d / "bin");
  std::ofstream(d / "bin" / "mpirun") << "#!/bin/sh\nfor a in \"$@\"; do printf '%s\\n' \"$a\"; done\n";
  fs::permissions(d / "bin" / "mpirun", fs::perms::owner_all);
  const fs::path args = d / "args.txt";
  const std::string cmd =
      "cd " + Q(d) + " && PATH=" + Q(d / "bin") + ":$PATH sh " + Q(out / "run.sh") + " > " + Q(args);
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string got = Slurp(args);
  EXPECT_THAT(got, HasSubstr("\n" + hostile + "\n")) << got;  // one argument, unchanged
  for (const char* f : {"PWNED", "PWNED2"}) {
    EXPECT_FALSE(fs::exists(d / f)) << f;
    EXPECT_FALSE(fs::exists(out / f)) << f;
  }
}

TEST(ExportQuoting, FailedExportLeavesNoFolder) {
  const fs::path d = Dir("export_fail");
  std::ofstream(d / "rough.toml") << Tiny("tumbler", "wall = \"rough\"");
  const auto r = RunCli("export liggghts " + Q(d / "rough.toml") + " -o " + Q(d / "out"));
  EXPECT_TRUE(IsUserError(r));
  EXPECT_FALSE(fs::exists(d / "out"));
}

// ---- 8: a non-finite state stops the run -------------------------------------------------------

const char* kTwoParticles = R"([material]
density = 1000.0
restitution = 0.9
collision_time = 1e-4
[[particle]]
position = [0.0, 0.0, 0.0]
diameter = 0.002
velocity = VELOCITY
[[particle]]
position = [0.01, 0.0, 0.0]
diameter = 0.002
[integration]
steps_per_collision = 20
duration = 0.2
)";

std::string TwoParticles(const std::string& velocity, const std::string& top = "") {
  std::string s = top + kTwoParticles;
  s.replace(s.find("VELOCITY"), 8, velocity);
  return s;
}

TEST(NonFinite, HugeGravityStopsWithStepParticleAndCause) {
  const fs::path d = Dir("nonfinite_gravity");
  std::ofstream(d / "g.toml") << TwoParticles("[0.0, 0.0, 0.0]", "gravity = [0.0, -1e308, 0.0]\n");
  const auto r = RunCli("sim " + Q(d / "g.toml") + " -o " + Q(d / "run.h5") + " -q");
  EXPECT_TRUE(IsUserError(r));
  EXPECT_THAT(r.err, HasSubstr("g.toml: step "));
  EXPECT_THAT(r.err, HasSubstr("particle "));
  EXPECT_THAT(r.err, HasSubstr("cause: gravity"));
  EXPECT_FALSE(fs::exists(d / "run.h5"));
  EXPECT_EQ(tumbler::testing::Listing(d), std::vector<std::string>{"g.toml"});
}

TEST(NonFinite, HugeVelocityStops) {
  const fs::path d = Dir("nonfinite_velocity");
  std::ofstream(d / "v.toml") << TwoParticles("[1e200, 0.0, 0.0]");
  const auto r = RunCli("sim " + Q(d / "v.toml") + " -o " + Q(d / "run.h5") + " -q --json");
  EXPECT_TRUE(IsUserError(r));
  EXPECT_THAT(r.err, HasSubstr("step 0"));
  EXPECT_THAT(r.err, HasSubstr("particle 0"));
  EXPECT_THAT(r.err, HasSubstr("velocity"));
  EXPECT_FALSE(fs::exists(d / "run.h5"));
}

TEST(NonFinite, CoincidentParticlesAreRefusedAtLoad) {
  const fs::path d = Dir("nonfinite_coincident");
  std::string s = TwoParticles("[0.0, 0.0, 0.0]");
  s.replace(s.find("[0.01, 0.0, 0.0]"), 16, "[0.0, 0.0, 0.0]");
  std::ofstream(d / "c.toml") << s;
  const auto r = RunCli("sim " + Q(d / "c.toml") + " -o " + Q(d / "run.h5") + " -q");
  EXPECT_TRUE(IsUserError(r));
  EXPECT_THAT(r.err, HasSubstr("c.toml:9: [[particle]] position"));
  EXPECT_THAT(r.err, HasSubstr("coincides with the particle at line 5"));
}

// A tumbler run of normal beads passes the guard (no false alarm) and is unchanged by it.
TEST(NonFinite, NormalRunPasses) {
  const fs::path d = Dir("nonfinite_normal");
  std::ofstream(d / "t.toml") << Tiny();
  const auto r = RunCli("sim " + Q(d / "t.toml") + " -o " + Q(d / "run.h5") + " -q --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["warnings"]["nonfinite"], 0);
}

// ---- 9: counts derived from user numbers are range-checked -------------------------------------

TEST(Overflow, HugeNumbersAreRefusedWithFileLineKey) {
  const fs::path d = Dir("overflow");
  struct Case {
    std::string section, line, expect;
  };
  const std::vector<Case> cases = {
      {"integration", "rotations = 1e308", "[integration] rotations"},
      {"integration", "duration = 1e308", "[integration] duration"},
      {"integration", "steps_per_collision = 1e308", "[integration] steps_per_collision"},
      {"tumbler", "diameter = 1e308", "[particles] diameter"},
      {"tumbler", "rpm = 1e308", "[tumbler] rpm"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    std::string text = Tiny(c.section, c.line);
    if (c.line.rfind("rotations", 0) == 0) text.replace(text.find("duration = 0.02"), 15, "");
    std::ofstream(d / "s.toml") << text;
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = RunCliWithin(60, "sim " + Q(d / "s.toml") + " -o " + Q(d / "run.h5") + " -q");
    EXPECT_TRUE(IsUserError(r));
    EXPECT_THAT(r.err, HasSubstr("s.toml:"));
    EXPECT_THAT(r.err, HasSubstr(c.expect));
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
  }
  const auto g = RunCli("geometry --shape sphere --diameter 1e308 --fill 0.3");
  EXPECT_TRUE(IsUserError(g));
  EXPECT_THAT(g.err, HasSubstr("--diameter"));
  EXPECT_THAT(g.out + g.err, Not(HasSubstr("nan")));
}

// ---- 10: what is left out is said -------------------------------------------------------------

// A run file whose first two frames hold a NaN position (as a run of an older build could).
fs::path RunWithNan(const fs::path& d) {
  std::ofstream(d / "small.toml") << Tiny() + "[output]\nsnapshot_interval = 0.005\n";
  const auto s = RunCli("sim " + Q(d / "small.toml") + " -o " + Q(d / "good.h5") + " -q");
  EXPECT_EQ(s.exit_code, 0) << s.err;
  if (s.exit_code != 0) return {};
  tumbler::StoreReader r(d / "good.h5");
  tumbler::StoreWriter w(d / "nan.h5");
  w.WriteMeta(r.meta());
  const std::size_t frames = std::min<std::size_t>(r.frame_count(), 6);
  for (std::size_t i = 0; i < frames; ++i) {
    tumbler::Frame f = r.ReadFrame(i);
    if (i <= 1) f.position[3] = std::nan("");  // frame 0 is observed by every observer, frame 1 is rendered
    w.AppendFrame(f.view());
  }
  w.Commit();
  return d / "nan.h5";
}

TEST(SilentDrops, ObserveAndRenderWarnOfNonFinitePositions) {
  const fs::path d = Dir("silent_nan");
  const fs::path run = RunWithNan(d);
  ASSERT_FALSE(run.empty());
  const auto o = RunCli("observe " + Q(run) + " --repose -o " + Q(d / "obs.h5") + " --json -q");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_THAT(nlohmann::json::parse(o.out)["warnings"].dump(), HasSubstr("non-finite"));
  tumbler::StoreReader obs(d / "obs.h5");
  EXPECT_THAT(obs.meta().extra.at("observe_warnings").ToText(), HasSubstr("non-finite"));
  const auto rd = RunCli("render " + Q(run) + " --view top --frames 1 -o " + Q(d / "top.png") + " --json -q");
  ASSERT_EQ(rd.exit_code, 0) << rd.err;
  EXPECT_THAT(nlohmann::json::parse(rd.out)["warnings"].dump(), HasSubstr("non-finite"));
}

TEST(SilentDrops, BandOutsideTheBedAndTinyFillAreSaid) {
  const fs::path d = Dir("silent_band");
  std::ofstream(d / "b.toml") << Tiny("particles", "band = [0.5, 0.6]");
  const auto r = RunCli("sim " + Q(d / "b.toml") + " -o " + Q(d / "run.h5") + " --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["band_particles"], 0);
  EXPECT_THAT(j["warnings"]["messages"].dump(), HasSubstr("band"));
  std::ofstream(d / "f.toml") << Tiny("tumbler", "fill = 1e-9");
  const auto f = RunCli("sim " + Q(d / "f.toml") + " -o " + Q(d / "f.h5") + " -q");
  EXPECT_TRUE(IsUserError(f));
  EXPECT_THAT(f.err, HasSubstr("f.toml:11: [tumbler] fill"));
}

TEST(SilentDrops, TrackWithoutATracerWarns) {
  const fs::path d = Dir("silent_track");
  // The section photo as a one-frame "video": there is no tracer bead in it.
  fs::copy_file(kSamples + "sections/section_clean.jpg", d / "frame_0000.jpg");
  // The tracer's colour is given (green): no bead of that colour is in the photo.
  const auto r =
      RunCli("track " + Q(d / "frame_%04d.jpg") + " -o " + Q(d / "t.h5") + " --tracer-color 0,255,0 --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["counts"]["detections"], 0);
  EXPECT_THAT(j["warnings"].dump(), HasSubstr("never seen"));
}

// ---- 11: what cannot be afforded is refused up front, with the estimate ------------------------

std::uint32_t Crc32(const unsigned char* p, std::size_t n, std::uint32_t crc = 0xffffffffu) {
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc;
}

// A small PNG whose header declares width x height (grey, 8 bit), with a short empty IDAT.
void WriteHugePng(const fs::path& file, std::uint32_t width, std::uint32_t height) {
  std::string png = "\x89PNG\r\n\x1a\n";
  auto chunk = [&](const std::string& type, const std::string& data) {
    auto be = [](std::uint32_t v) { return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; };
    png += be(static_cast<std::uint32_t>(data.size()));
    const std::string body = type + data;
    png += body;
    png += be(~Crc32(reinterpret_cast<const unsigned char*>(body.data()), body.size()));
  };
  auto be32 = [](std::uint32_t v) { return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; };
  chunk("IHDR", be32(width) + be32(height) + std::string{8, 0, 0, 0, 0});
  chunk("IDAT", std::string("\x78\x9c\x03\x00\x00\x00\x00\x01", 8));
  chunk("IEND", "");
  std::ofstream(file, std::ios::binary) << png;
}

TEST(Limits, ImagesDeclaringHugeSizesAreRefusedFromTheHeader) {
  const fs::path d = Dir("limits_png");
  WriteHugePng(d / "huge.png", 20000, 20000);
  WriteHugePng(d / "giant.png", 65000, 65000);
  ASSERT_EQ(RunCli("sim '" + kSamples + "two_spheres.toml' -o " + Q(d / "sim.h5") + " -q").exit_code, 0);
  const std::vector<std::string> cases = {
      "band " + Q(d / "huge.png"),
      "section " + Q(d / "huge.png"),
      "section " + Q(d / "giant.png"),
      "calibrate chessboard " + Q(d / "huge.png") + " " + Q(d / "huge.png") + " " + Q(d / "huge.png") + " -o " +
          Q(d / "c.json"),
      "compare '" + kSamples + "rendered/results/tracks_wall.h5' " + Q(d / "sim.h5") + " -o " + Q(d / "r.html") +
          " --no-figures --exp-section " + Q(d / "huge.png"),
      "track " + Q(d / "huge.png"),
  };
  for (const std::string& c : cases) {
    SCOPED_TRACE(c);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = RunCliWithin(60, c + " -q");
    EXPECT_TRUE(IsUserError(r));
    EXPECT_THAT(r.err, HasSubstr("million pixels"));
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  }
}

TEST(Limits, HugeCountsAreRefusedWithTheEstimate) {
  const fs::path d = Dir("limits_counts");
  std::ofstream(d / "big.toml") << Tiny("tumbler", "diameter = 2.0");
  const auto t0 = std::chrono::steady_clock::now();
  const auto s = RunCliWithin(60, "sim " + Q(d / "big.toml") + " -o " + Q(d / "run.h5") + " -q");
  EXPECT_TRUE(IsUserError(s));
  EXPECT_THAT(s.err, HasSubstr("beads"));
  EXPECT_THAT(s.err, HasSubstr("e+08"));  // the estimate, ~6e8 beads
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  const auto g = RunCliWithin(60, "geometry --shape sphere --diameter 0.1 --fill 0.3 --points 1000000000");
  EXPECT_TRUE(IsUserError(g));
  EXPECT_THAT(g.err, HasSubstr("--points"));
  ASSERT_EQ(RunCli("sim '" + kSamples + "two_spheres.toml' -o " + Q(d / "two.h5") + " -q").exit_code, 0);
  const auto b = RunCliWithin(
      60, "render " + Q(d / "two.h5") + " --diameter 0.04 --view top --blur 1e6 -o " + Q(d / "top.png") + " -q");
  EXPECT_TRUE(IsUserError(b));
  EXPECT_THAT(b.err, HasSubstr("blur"));
  const auto t = RunCli("sim '" + kSamples + "two_spheres.toml' -o " + Q(d / "t.h5") + " --threads 512 --json -q");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_THAT(nlohmann::json::parse(t.out)["warnings"]["messages"].dump(), HasSubstr("--threads 512"));
}

// ---- 12: user mistakes are not internal errors ---------------------------------------------------

TEST(UserMistakes, AreOneLineExitTwo) {
  const fs::path d = Dir("user_mistakes");
  std::ofstream(d / "dump.0.liggghts") << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n"
                                          "-0.02 0.02\n-0.02 0.02\n-0.02 0.02\nITEM: ATOMS id type x y z radius\n"
                                          "1 1 0 0 0 0.001\n";
  std::ofstream(d / "s.toml") << Tiny();
  const auto im = RunCli("import liggghts " + Q(d / "dump.0.liggghts") + " -o " + Q(d / "o.h5") +
                         " --dt 1e-5 --scene " + Q(d / "s.toml") + " -q");
  EXPECT_EQ(im.exit_code, 0) << im.err;
  EXPECT_THAT(im.err, Not(HasSubstr("internal error")));
  EXPECT_TRUE(IsUserError(RunCli("track " + Q(d / "img_%99999999d.png") + " -q")));
  const std::string long_name(5000, 'a');
  EXPECT_TRUE(IsUserError(RunCli("sim " + Q(d / long_name) + " -o " + Q(d / "x.h5") + " -q")));
}

// ---- 13: one line means one line, and says the right thing ---------------------------------------

TEST(Messages, LibraryLogLinesAreFoldedIntoOurs) {
  const fs::path d = Dir("messages_libs");
  {
    const std::string mp4 = Slurp(kSamples + "rendered/wall_noisy.mp4");
    std::ofstream(d / "cut.mp4", std::ios::binary) << mp4.substr(0, 4000);  // moov atom lost
  }
  const auto v = RunCli("track " + Q(d / "cut.mp4") + " -q");
  EXPECT_TRUE(IsUserError(v));
  EXPECT_THAT(v.err, HasSubstr("cut.mp4"));
  {
    const std::string png = Slurp(kSamples + "rendered/top_rot_000.png");
    std::ofstream(d / "cut.png", std::ios::binary) << png.substr(0, png.size() / 2);
  }
  const auto p = RunCli("band " + Q(d / "cut.png") + " -q");
  EXPECT_TRUE(IsUserError(p));
  EXPECT_THAT(p.err, HasSubstr("cut.png"));
}

TEST(Messages, FoldersFifosHugeValuesAndBinaryBytes) {
  const fs::path d = Dir("messages_misc");
  fs::create_directories(d / "scene_dir");
  const auto dir = RunCli("sim " + Q(d / "scene_dir") + " -o " + Q(d / "r.h5") + " -q");
  EXPECT_TRUE(IsUserError(dir));
  EXPECT_THAT(dir.err, HasSubstr("is a folder"));
  ASSERT_EQ(::mkfifo((d / "fifo.toml").c_str(), 0644), 0);
  for (const std::string& c : {"sim " + Q(d / "fifo.toml") + " -o " + Q(d / "r.h5"), "info " + Q(d / "fifo.toml"),
                               "band " + Q(d / "fifo.toml"), "fit " + Q(d / "fifo.toml")}) {
    SCOPED_TRACE(c);
    const auto f = RunCliWithin(20, c + " -q");
    EXPECT_TRUE(IsUserError(f));
    EXPECT_THAT(f.err, HasSubstr("not a regular file"));
  }
  const std::string huge(100000, 'x');  // (an argument is at most 128 kB on Linux)
  const auto h = RunCli("band '" + kSamples + "topview/rot_000.jpg' --axis " + huge + " -q");
  EXPECT_TRUE(IsUserError(h));
  EXPECT_LT(h.err.size(), 2000u);
  std::ofstream(d / "huge.toml") << Tiny("tumbler", "shape = \"" + std::string(2 << 20, 'y') + "\"");
  const auto hs = RunCli("sim " + Q(d / "huge.toml") + " -o " + Q(d / "r.h5") + " -q");
  EXPECT_TRUE(IsUserError(hs));
  EXPECT_THAT(hs.err, HasSubstr("huge.toml:8: [tumbler] shape"));
  EXPECT_LT(hs.err.size(), 2000u);
  const auto b = RunCli("band '" + kSamples + "topview/rot_000.jpg' --axis \"$(printf 'a\\001\\002\\nb\\377')\" -q");
  EXPECT_TRUE(IsUserError(b));
  EXPECT_THAT(b.err, HasSubstr("a\\x01\\x02\\x0ab\\xff"));
  // CLI11's own range check printed DBL_MAX with all its 309 digits.
  const auto n = RunCli("track '" + kSamples + "rendered/wall.mkv' --particle-diameter -1 -q");
  EXPECT_TRUE(IsUserError(n));
  EXPECT_THAT(n.err, HasSubstr("--particle-diameter"));
  EXPECT_LT(n.err.size(), 300u) << n.err;
}

// An uncompressed 24-bit BMP of w x h pixels of noise.
void WriteNoiseBmp(const fs::path& file, int w, int h) {
  const int row = (3 * w + 3) / 4 * 4;
  std::string b(54 + row * h, '\0');
  auto le32 = [&](int at, std::uint32_t v) {
    for (int k = 0; k < 4; ++k) b[at + k] = char(v >> (8 * k));
  };
  b[0] = 'B', b[1] = 'M';
  le32(2, static_cast<std::uint32_t>(b.size()));
  le32(10, 54);
  le32(14, 40);
  le32(18, w);
  le32(22, h);
  b[26] = 1, b[28] = 24;
  std::uint32_t x = 12345;
  for (std::size_t i = 54; i < b.size(); ++i) b[i] = char((x = x * 1103515245u + 12345u) >> 24);
  std::ofstream(file, std::ios::binary) << b;
}

TEST(Messages, NoiseImageIsNotCalledUniform) {
  const fs::path d = Dir("messages_noise");
  WriteNoiseBmp(d / "noise.bmp", 200, 150);
  const auto r = RunCli("section " + Q(d / "noise.bmp") + " -q");
  EXPECT_TRUE(IsUserError(r));
  EXPECT_THAT(r.err, HasSubstr("noise.bmp"));
  EXPECT_THAT(r.err, Not(HasSubstr("the image is uniform")));
  EXPECT_THAT(r.err, HasSubstr("all-noise"));
}

TEST(Messages, MetaErrorsNameTheFile) {
  const fs::path d = Dir("messages_meta");
  std::ofstream(d / "small.toml") << Tiny();
  ASSERT_EQ(RunCli("sim " + Q(d / "small.toml") + " -o " + Q(d / "good.h5") + " -q").exit_code, 0);
  tumbler::StoreReader r(d / "good.h5");
  tumbler::FileMeta meta = r.meta();
  meta.extra["tumbler.diameter"] = "not-a-number";
  tumbler::StoreWriter w(d / "bad.h5");
  w.WriteMeta(meta);
  w.AppendFrame(r.ReadFrame(0).view());
  w.Commit();
  for (const std::string& c : {"observe " + Q(d / "bad.h5") + " --repose -o " + Q(d / "o.h5"),
                               "render " + Q(d / "bad.h5") + " --view top -o " + Q(d / "t.png")}) {
    SCOPED_TRACE(c);
    const auto e = RunCli(c + " -q");
    EXPECT_TRUE(IsUserError(e));
    EXPECT_THAT(e.err, HasSubstr("bad.h5"));
    EXPECT_THAT(e.err, HasSubstr("tumbler.diameter"));
  }
}

// ---- 14: --json on an error --------------------------------------------------------------------------

TEST(JsonErrors, ErrorIsOneJsonObjectOnStdout) {
  const fs::path d = Dir("json_errors");
  for (const std::string& c :
       std::vector<std::string>{"sim " + Q(d / "missing.toml") + " -o " + Q(d / "r.h5") + " --json",
                                "band " + Q(d / "missing.png") + " --json", "--json geometry --shape cube --fill 0.3",
                                "sim --json --no-such-option x"}) {
    SCOPED_TRACE(c);
    const auto r = RunCli(c);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(LineCount(r.err), 1) << r.err;
    const auto j = nlohmann::json::parse(r.out);  // one object
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j["exit_code"], 2);
    EXPECT_EQ(j["error"].get<std::string>() + "\n", r.err);  // the stderr line
  }
}

}  // namespace
