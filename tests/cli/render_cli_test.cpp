// `tumbler render` end to end, closing the loop through the imaging commands (which do not know
// they look at renders): render wall -> `tumbler track` recovers the tracer's pixel truth; render
// top -> `tumbler band` recovers the band centre; render section -> `tumbler section` recovers
// the label mask. The runs are SYNTHETIC stores written here (hand-built snapshots with known
// geometry), with the tumbler keys in /meta as `tumbler sim` writes them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"
#include "render/synthetic_frames.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"

namespace tumbler {
namespace {

namespace fs = std::filesystem;
using tumbler::testing::RunCli;

constexpr double kRi = 0.02, kD = 0.002, kRpm = 3.0, kFps = 30.0, kDt = 1e-5;

std::string Num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

fs::path Tmp(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / "render_cli";
  fs::create_directories(d);
  return d / name;
}

void WriteRun(const fs::path& file, const std::vector<Frame>& frames) {
  StoreWriterOptions so;
  so.write_xdmf = false;
  StoreWriter w(file, so);
  FileMeta meta;
  meta.kind = FileKind::kSimulation;
  TumblerKeys keys;
  keys.tumbler.shape = TumblerShape::kSphere;
  keys.tumbler.diameter = 2 * kRi;
  keys.fill = 0.3;
  keys.rpm = kRpm;
  keys.particle_diameter = kD;
  WriteTumblerKeys(keys, &meta);
  meta.extra["rotation_start_step"] = "0";
  meta.extra["dt"] = "1e-05";
  w.WriteMeta(meta);
  for (const Frame& f : frames) w.AppendFrame(f.view());
  w.Commit();
}

// Rotates a frame rigidly about the z axis by angle a (the wall's motion in the fixed bed).
Frame Rotated(const Frame& f, double a, std::int64_t step) {
  Frame g = render::testing::RotatedAboutAxis(f, a);
  g.step = step;
  g.time = step * kDt;
  return g;
}

nlohmann::json Json(const testing::CliResult& r) {
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

struct TruthRow {
  double x, y, image_x, image_y, z;
};

std::map<int, TruthRow> ReadTruth(const fs::path& csv) {
  std::map<int, TruthRow> t;
  std::ifstream f(csv);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'f') continue;
    std::stringstream ss(line);
    std::string c[9];
    for (auto& s : c) std::getline(ss, s, ',');
    if (std::stoi(c[1]) == 1)
      t[std::stoi(c[0])] = {std::stod(c[2]), std::stod(c[3]), std::stod(c[6]), std::stod(c[7]), std::stod(c[4])};
  }
  return t;
}

TEST(RenderCli, WallVideoTrackRecoversTheTracerTruth) {
  // A layer of beads on the wall with the tracer at z = 3 mm, turning at 3 rpm past the camera.
  Frame base;
  render::testing::WallLayer(&base, kRi, kD, 0.014, 1.6, 0.003, -0.35);
  std::vector<Frame> frames;
  const double omega = kRpm * 2 * std::numbers::pi / 60;
  for (int k = 0; k < 45; ++k) {
    const std::int64_t step = static_cast<std::int64_t>(std::llround(k / kFps / kDt));
    frames.push_back(Rotated(base, omega * step * kDt, step));
  }
  const fs::path run = Tmp("wall_run.h5"), video = Tmp("wall.mkv");
  WriteRun(run, frames);
  fs::remove(video);
  const auto rj = Json(RunCli("render '" + run.string() + "' --view wall --width 320 --height 240 -o '" +
                              video.string() + "' --json -q"));
  EXPECT_EQ(rj["frames"], 45);
  EXPECT_EQ(rj["codec"], "FFV1");
  EXPECT_NEAR(rj["fps"].get<double>(), kFps, 1e-6);
  ASSERT_TRUE(fs::exists(video));
  ASSERT_TRUE(fs::exists(video.string() + ".wallcam.json"));
  const std::map<int, TruthRow> truth = ReadTruth(video.string() + ".truth.csv");
  ASSERT_GT(truth.size(), 20u);

  const auto tj =
      Json(RunCli("track '" + video.string() + "' --wall-camera '" + video.string() + ".wallcam.json' --json -q"));
  ASSERT_TRUE(tj["tracer"]["found"].get<bool>());  // the odd-coloured bead found by itself
  double s2 = 0, s2_img = 0, dz_max = 0;
  int n = 0;
  for (const auto& d : tj["detections"]) {
    const int f = d["frame"];
    const auto it = truth.find(f);
    ASSERT_NE(it, truth.end()) << "detection in frame " << f << " without a visible tracer";
    const TruthRow& t = it->second;
    if (t.x < 20 || t.x > 300 || t.y < 20 || t.y > 220) continue;  // cut by the image border
    const double dx = d["x"].get<double>() - t.x, dy = d["y"].get<double>() - t.y;
    s2 += dx * dx + dy * dy;
    s2_img += std::pow(d["x"].get<double>() - t.image_x, 2) + std::pow(d["y"].get<double>() - t.image_y, 2);
    if (d.contains("z")) dz_max = std::max(dz_max, std::abs(d["z"].get<double>() - t.z));
    ++n;
  }
  ASSERT_GT(n, 15);
  const double rms = std::sqrt(s2 / n), rms_img = std::sqrt(s2_img / n);
  std::printf(
      "render -> track: %d detections, RMS %.4f px vs PixelFromWall truth, %.4f px vs the coverage centroid, "
      "max |dz| %.2e m\n",
      n, rms, rms_img, dz_max);
  EXPECT_LT(rms, 0.1);
  EXPECT_LT(rms_img, 0.1);
  EXPECT_LT(dz_max, 0.02 * kD);
}

TEST(RenderCli, TopViewBandRecoversTheCentre) {
  Frame f;
  render::testing::SurfaceLayer(&f, kRi, kD, -0.35 * kRi, 0.0052, 0.0022);
  render::testing::SurfaceLayer(&f, kRi, kD, -0.35 * kRi - kD, 1.0, 1e-3);
  f.step = 0;
  Frame g = f;
  g.step = static_cast<std::int64_t>(std::llround(60 / kRpm / kDt));  // one rotation later
  const fs::path run = Tmp("top_run.h5");
  WriteRun(run, {f, g});
  const std::string pattern = Tmp("top_rot_%02d.png").string();
  const auto rj =
      Json(RunCli("render '" + run.string() + "' --view top --rotations 0,1 -o '" + pattern + "' --json -q"));
  ASSERT_EQ(rj["images"].size(), 2u);
  const std::string img = rj["images"][1]["file"];
  EXPECT_EQ(fs::path(img).filename().string(), "top_rot_01.png");
  std::ifstream tf(img + ".truth.json");
  const nlohmann::json truth = nlohmann::json::parse(tf);
  ASSERT_TRUE(truth["band_found"].get<bool>());
  const auto bj =
      Json(RunCli("band '" + img + "' --diameter " + Num(truth["rim_diameter_m"].get<double>()) + " --json -q"));
  const auto& b = bj["images"][0];
  ASSERT_TRUE(b["ok"].get<bool>()) << b["message"];
  std::printf("render -> band: centre %.3f mm (truth %.3f mm), %.2f px (truth %.2f px)\n",
              1e3 * b["center_m"].get<double>(), 1e3 * truth["band_center_m"].get<double>(),
              b["center_px"].get<double>(), truth["band_center_px"].get<double>());
  EXPECT_NEAR(b["center_m"].get<double>(), truth["band_center_m"].get<double>(), 0.1 * kD);
  EXPECT_NEAR(b["rotations"].get<double>(), 1.0, 1e-12);
}

TEST(RenderCli, SectionSegmenterRecoversTheLabels) {
  if (std::system("ffmpeg -version >/dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg (PNG -> raw) not available";
  Frame f;
  render::testing::PlanarBed(&f, kRi, kD, 0.002, -0.25 * kRi, -0.008, -0.002);
  const fs::path run = Tmp("section_run.h5"), img = Tmp("section.png"), labels = Tmp("section_seg.png");
  WriteRun(run, {f});
  const auto rj =
      Json(RunCli("render '" + run.string() + "' --view section --plane-x 0.002 -o '" + img.string() + "' --json -q"));
  const double cut = rj["images"][0]["cut_diameter_m"];
  EXPECT_NEAR(cut, 2 * std::sqrt(kRi * kRi - 4e-6), 1e-12);
  Json(RunCli("section '" + img.string() + "' --diameter " + Num(cut) + " -o '" + labels.string() + "' --json -q"));
  auto raw = [](const fs::path& png) {
    const fs::path out = png.string() + ".raw";
    const std::string cmd =
        "ffmpeg -loglevel error -y -i '" + png.string() + "' -f rawvideo -pix_fmt gray '" + out.string() + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    return testing::Slurp(out);
  };
  const std::string truth = raw(img.string() + ".labels.png"), seg = raw(labels);
  ASSERT_EQ(truth.size(), 640u * 480u);
  ASSERT_EQ(seg.size(), truth.size());
  for (int label : {2, 3}) {
    std::int64_t inter = 0, uni = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const bool a = truth[i] == label, b = seg[i] == label;
      inter += a && b;
      uni += a || b;
    }
    const double iou = double(inter) / uni;
    std::printf("render -> section: IoU of label %d = %.3f\n", label, iou);
    EXPECT_GE(iou, 0.9) << "label " << label;
  }
}

TEST(RenderCli, BadInputIsOneLineExitTwoAndNothingWritten) {
  Frame f;
  render::testing::PlanarBed(&f, kRi, kD, 0.0, -0.25 * kRi, -0.008, -0.002);
  const fs::path run = Tmp("bad_run.h5"), out = Tmp("bad.png");
  WriteRun(run, {f});
  fs::remove(out);
  for (const std::string args : {"--view side", "--view section --plane-x 0.5", "--view top --noise -1",
                                 "--view wall --refraction maybe", "--view top --frames 3:9"}) {
    const auto r = RunCli("render '" + run.string() + "' " + args + " -o '" + out.string() + "' -q");
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("tumbler: ", 0), 0u) << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const auto r = RunCli("render '" + run.string() + "' --view wall -o '" + Tmp("bad.xyz").string() + "' -q");
  EXPECT_EQ(r.exit_code, 2);
  // Every option's help names its unit.
  const auto h = RunCli("render --help");
  EXPECT_NE(h.out.find("px"), std::string::npos);
  EXPECT_NE(h.out.find("m"), std::string::npos);
}

}  // namespace
}  // namespace tumbler
