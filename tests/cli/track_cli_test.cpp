// `tumbler track` end to end: the sample wall video of data_samples/wall_video (rendered through
// the refracting shell by bench/make_wall_video.cpp, truth in truth.csv / truth.json), HDF5
// output, and the hard cases that need no OpenCV here (PPM image sequences).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"

namespace tumbler::testing {
namespace {

namespace fs = std::filesystem;
const fs::path kSample = fs::path(TUMBLER_SOURCE_DIR) / "data_samples" / "wall_video";

struct Truth {
  double x, y, z;
};

std::map<int, Truth> ReadTruth() {
  std::map<int, Truth> t;
  std::ifstream f(kSample / "truth.csv");
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'f') continue;
    std::stringstream ss(line);
    std::string c[6];
    for (auto& s : c) std::getline(ss, s, ',');
    if (std::stoi(c[1]) == 1) t[std::stoi(c[0])] = {std::stod(c[2]), std::stod(c[3]), std::stod(c[4])};
  }
  return t;
}

// A /meta number: a float64 scalar attribute (NaN when absent or not a float).
double ReadRealAttribute(hid_t obj, const char* name) {
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0) return std::nan("");
  const hid_t type = H5Aget_type(a);
  double v = std::nan("");
  if (H5Tget_class(type) != H5T_FLOAT || H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0) v = std::nan("");
  H5Tclose(type);
  H5Aclose(a);
  return v;
}

std::string ReadStringAttribute(hid_t obj, const char* name) {
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0) return "";
  const hid_t type = H5Aget_type(a);
  std::string out;
  if (H5Tis_variable_str(type) > 0) {
    char* s = nullptr;
    const hid_t mem = H5Tcopy(H5T_C_S1);
    H5Tset_size(mem, H5T_VARIABLE);
    H5Tset_cset(mem, H5Tget_cset(type));
    if (H5Aread(a, mem, &s) >= 0 && s) out = s;
    H5free_memory(s);
    H5Tclose(mem);
  } else {
    const size_t n = H5Tget_size(type);
    std::string buf(n, '\0');
    H5Aread(a, type, buf.data());
    out = buf.c_str();
  }
  H5Tclose(type);
  H5Aclose(a);
  return out;
}

TEST(TrackCli, SampleWallVideoGivesTheTrueSightingsAndPasses) {
  ASSERT_TRUE(fs::exists(kSample / "wall.mp4")) << kSample;
  const fs::path out = fs::path(TUMBLER_TEST_TMP) / "track_sample.h5";
  fs::remove(out);
  const CliResult r =
      RunCli("track '" + (kSample / "wall.mp4").string() + "' --wall-camera '" + (kSample / "wallcam.json").string() +
             "' --rpm 10 --fill 0.3 --particle-diameter 0.003 -o '" + out.string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  std::ifstream tf(kSample / "truth.json");
  const auto truth = nlohmann::json::parse(tf);
  EXPECT_EQ(j["frames"].get<int>(), truth["frames"].get<int>());
  EXPECT_NEAR(j["fps"].get<double>(), 30.0, 1e-9);
  EXPECT_EQ(j["tracer"]["source"], "auto");
  const auto t = ReadTruth();
  // Every visible frame detected (but those with the bead cut by the image border) and
  // nothing else; H.264 (4:2:0) frames: within 0.5 px of the truth.
  int matched = 0;
  for (const auto& d : j["detections"]) {
    const int f = d["frame"].get<int>();
    ASSERT_TRUE(t.count(f)) << "detection in frame " << f << " without the tracer";
    const Truth& tr = t.at(f);
    if (tr.y < 8 || tr.y > 231) continue;  // partly outside the image
    EXPECT_NEAR(d["x"].get<double>(), tr.x, 0.5) << f;
    EXPECT_NEAR(d["y"].get<double>(), tr.y, 0.5) << f;
    EXPECT_NEAR(d["z"].get<double>(), tr.z, 2e-4) << f;
    ++matched;
  }
  EXPECT_GE(static_cast<double>(j["detections"].size()), 0.9 * static_cast<double>(t.size()));
  EXPECT_GT(matched, 20);
  // Three stays in view -> three sightings -> two passes (n = 1 and n = 2).
  ASSERT_EQ(j["sightings"].size(), 3u) << r.out.substr(0, 2000);
  ASSERT_EQ(j["passes"].size(), truth["passes"].size());
  for (size_t i = 0; i < j["passes"].size(); ++i) {
    EXPECT_EQ(j["passes"][i]["n_passes"], truth["passes"][i]["n_passes"]);
    EXPECT_NEAR(j["passes"][i]["z"].get<double>(), truth["passes"][i]["z"].get<double>(), 2e-4);
    EXPECT_NEAR(j["passes"][i]["dz"].get<double>(), truth["passes"][i]["dz"].get<double>(), 2e-4);
  }
  // The HDF5 observations.
  ASSERT_TRUE(fs::exists(out));
  const hid_t file = H5Fopen(out.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t meta = H5Gopen(file, "/meta", H5P_DEFAULT);
  EXPECT_EQ(ReadStringAttribute(meta, "kind"), "experiment");
  // the filmed tumbler and bead, for compare (core/tumbler_keys.h)
  EXPECT_EQ(ReadStringAttribute(meta, "tumbler.shape"), "sphere");
  EXPECT_EQ(ReadRealAttribute(meta, "particles.diameter"), 0.003);  // float64 attributes, exact
  EXPECT_EQ(ReadRealAttribute(meta, "tumbler.fill"), 0.3);
  H5Gclose(meta);
  for (const char* path : {"/observations/passes/z", "/observations/passes/dz", "/observations/passes/n_passes",
                           "/observations/passes/t_first", "/observations/passes/t_second", "/observations/passes/id",
                           "/observations/detections/x", "/observations/sightings/first_frame"})
    EXPECT_GT(H5Lexists(file, path, H5P_DEFAULT), 0) << path;
  const hid_t dz = H5Dopen(file, "/observations/passes/dz", H5P_DEFAULT);
  const hid_t space = H5Dget_space(dz);
  EXPECT_EQ(H5Sget_simple_extent_npoints(space), static_cast<hssize_t>(truth["passes"].size()));
  H5Sclose(space);
  H5Dclose(dz);
  H5Fclose(file);
}

// A grey PPM frame (no tracer) of w x h.
void WritePpm(const fs::path& p, int w, int h, int seed) {
  std::ofstream f(p, std::ios::binary);
  f << "P6\n" << w << " " << h << "\n255\n";
  for (int i = 0; i < w * h; ++i) {
    const unsigned char g = static_cast<unsigned char>(90 + ((i * 7 + seed * 13) % 60));
    f.put(static_cast<char>(g)).put(static_cast<char>(g)).put(static_cast<char>(g));
  }
}

TEST(TrackCli, NoTracerAndACorruptFrame) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / "cli_seq";
  fs::remove_all(d);
  fs::create_directories(d);
  for (int i = 0; i < 12; ++i) WritePpm(d / ("f_" + std::to_string(100 + i) + ".ppm"), 64, 48, i);
  std::ofstream(d / "f_105.ppm", std::ios::trunc) << "P6\n64 48\n255\nshort";
  const CliResult r = RunCli("track '" + (d / "f_*.ppm").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"].get<int>(), 11);
  EXPECT_EQ(j["counts"]["decode_failures"].get<int>(), 1);
  EXPECT_TRUE(j["detections"].empty());
  EXPECT_TRUE(j["sightings"].empty());
  EXPECT_FALSE(j["tracer"]["found"].get<bool>());
  EXPECT_NE(r.err.find("f_105.ppm"), std::string::npos) << r.err;  // the warning names it
}

// A gelatin section photo has no tracer: its band of light beads (one colour, ~190 beads) is not
// taken for one (it was: 188 "tracer" detections in one frame); the warning names the colour.
TEST(TrackCli, ABandOfBeadsOfOneColourIsNotATracer) {
  const fs::path photo = fs::path(TUMBLER_SOURCE_DIR) / "data_samples" / "sections" / "section_clean.jpg";
  const CliResult r = RunCli("track '" + photo.string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["detections"].empty()) << j["counts"].dump();
  EXPECT_FALSE(j["tracer"]["found"].get<bool>());
  EXPECT_NE(r.err.find("not taken for a tracer"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bead-sized blobs"), std::string::npos) << r.err;
  // Given explicitly, the colour is tracked (the user's choice).
  const CliResult given = RunCli("track '" + photo.string() + "' --tracer-color 255,191,89 --json");
  ASSERT_EQ(given.exit_code, 0) << given.err;
  EXPECT_GT(nlohmann::json::parse(given.out)["detections"].size(), 50u);
}

TEST(TrackCli, BadInputsExitTwoWithOneLine) {
  CliResult r = RunCli("track /nonexistent/video.mkv --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent/video.mkv"), std::string::npos) << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  r = RunCli("track '" + (kSample / "wall.mp4").string() + "' --tracer-color 300,0,0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--tracer-color"), std::string::npos) << r.err;
  r = RunCli("track '" + (kSample / "wall.mp4").string() + "' --rpm 10 --fill 0.3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--wall-camera"), std::string::npos) << r.err;
  r = RunCli("track '" + (kSample / "wall.mp4").string() + "' --tracer-diameter 0.003 -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--tracer-diameter"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--wall-camera"), std::string::npos) << r.err;
  r = RunCli("track '" + (kSample / "wall.mp4").string() + "' --tracer-diameter -3 -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_LT(r.err.size(), 300u) << r.err;
}

// --tracer-diameter (a tracer larger than the bed's beads) sets the disk whose curved-wall
// perspective each detection is corrected for; without it --particle-diameter does. The size
// matters (tests/render/tracer_size_test.cpp: 3 mm tracers 0.005 px corrected for 3 mm, 0.10
// for 2 mm): the detections move with it.
TEST(TrackCli, TracerDiameterSetsTheWallPointCorrection) {
  const std::string r = (fs::path(TUMBLER_SOURCE_DIR) / "data_samples" / "rendered").string() + "/";
  auto run = [&](const std::string& extra) {
    const CliResult c =
        RunCli("track '" + r + "wall.mkv' --wall-camera '" + r +
               "wall.mkv.wallcam.json' --tracer-color 40,170,60 --particle-diameter 0.002" + extra + " --json -q");
    EXPECT_EQ(c.exit_code, 0) << c.err;
    return nlohmann::json::parse(c.out);
  };
  const auto bed = run(""), large = run(" --tracer-diameter 0.003");
  EXPECT_DOUBLE_EQ(bed["wall_point_bead_diameter"].get<double>(), 0.002);
  EXPECT_DOUBLE_EQ(large["wall_point_bead_diameter"].get<double>(), 0.003);
  ASSERT_EQ(bed["detections"].size(), large["detections"].size());
  ASSERT_GT(bed["detections"].size(), 10u);
  double moved = 0;
  for (std::size_t i = 0; i < bed["detections"].size(); ++i)
    moved = std::max(moved,
                     std::hypot(bed["detections"][i]["x"].get<double>() - large["detections"][i]["x"].get<double>(),
                                bed["detections"][i]["y"].get<double>() - large["detections"][i]["y"].get<double>()));
  EXPECT_GT(moved, 0.02);
  EXPECT_LT(moved, 1.0);
}

}  // namespace
}  // namespace tumbler::testing

namespace tumbler::testing {
namespace {

// The cycle that counts the passes (imaging/passes.h): recorded in --json, /meta and the passes
// table; given in seconds, from a run's residence table, or refused with one line and exit 2.
TEST(TrackCli, TheCycleIsRecordedAndBadCyclesAreRefused) {
  const std::string base = "track '" + (kSample / "wall.mp4").string() + "' --wall-camera '" +
                           (kSample / "wallcam.json").string() + "' --rpm 10 --fill 0.3";
  // Two intervals only: too few to estimate, so the geometric stay alone, said so.
  CliResult r = RunCli(base + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["cycle"]["source"], "geometry");
  EXPECT_NE(j["cycle"]["origin"].get<std::string>().find("no estimate"), std::string::npos) << j["cycle"];
  EXPECT_DOUBLE_EQ(j["cycle"]["offset"].get<double>(), 0.0);
  // Given: 10 % longer than the geometric cycle at the equator: the offset is that 10 %.
  const double geo = j["cycle"]["equator"].get<double>();
  const fs::path out = fs::path(TUMBLER_TEST_TMP) / "track_cycle.h5";
  r = RunCli(base + " --cycle " + std::to_string(1.1 * geo) + " --json -o '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["cycle"]["source"], "given");
  EXPECT_NEAR(j["cycle"]["offset"].get<double>(), 0.1 * geo, 1e-5 * geo);
  EXPECT_NEAR(j["cycle"]["equator_over_T"].get<double>(), 1.1 * geo / 6.0, 1e-5);
  const hid_t file = H5Fopen(out.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t meta = H5Gopen(file, "/meta", H5P_DEFAULT);
  EXPECT_EQ(ReadStringAttribute(meta, "passes.cycle_source"), "given");
  EXPECT_NEAR(std::stod(ReadStringAttribute(meta, "passes.cycle_offset")), 0.1 * geo, 1e-5 * geo);
  H5Gclose(meta);
  const hid_t passes = H5Gopen(file, "/observations/passes", H5P_DEFAULT);
  EXPECT_EQ(ReadStringAttribute(passes, "cycle_source"), "given");
  EXPECT_FALSE(ReadStringAttribute(passes, "integer_fraction").empty());
  H5Gclose(passes);
  EXPECT_GT(H5Lexists(file, "/observations/residence", H5P_DEFAULT), 0);
  H5Fclose(file);
  // Refused: not a time, both options, a file with no complete cycle in its residence table, a
  // missing file, a cycle without rpm and fill.
  for (const std::string& bad :
       {base + " --cycle soon", base + " --cycle -2", base + " --cycle 1 --cycle-from '" + out.string() + "'",
        base + " --cycle-from '" + out.string() + "'", base + " --cycle-from /nonexistent/run.h5",
        "track '" + (kSample / "wall.mp4").string() + "' --cycle 2"}) {
    r = RunCli(bad);
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << bad << "\n" << r.err;
  }
}

}  // namespace
}  // namespace tumbler::testing
