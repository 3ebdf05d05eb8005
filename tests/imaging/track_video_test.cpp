// The streaming pipeline: video files and image sequences -> detections -> sightings -> passes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "imaging/synthetic_wall_video.h"
#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/imaging/tracker.h"

namespace tumbler::imaging {
namespace {

namespace fs = std::filesystem;
using tumbler::testing::RenderWallFrame;
using tumbler::testing::SyntheticTracer;
using tumbler::testing::SyntheticWallOptions;
using tumbler::testing::TracerPass;
using tumbler::testing::TracersAt;

const std::array<double, 3> kRed{210, 50, 40};

SyntheticWallOptions Small() {
  SyntheticWallOptions so;
  so.width = 160;
  so.height = 120;
  so.bead_radius = 5;
  so.supersample = 2;
  so.velocity = 1.5;
  so.noise_sigma = 2;
  return so;
}

SyntheticTracer Look() {
  SyntheticTracer t;
  t.radius = 5;
  t.bgr = cv::Vec3d(kRed[2], kRed[1], kRed[0]);
  return t;
}

// Two stays in view: frames 2..20 and 40..55.
const std::vector<TracerPass> kPasses = {{2, 20, 60.3, 20.2}, {40, 55, 100.7, 30.6}};

std::vector<cv::Mat> Frames(int n, const SyntheticWallOptions& so, const std::vector<TracerPass>& passes) {
  std::mt19937 rng(1);
  std::vector<cv::Mat> out;
  for (int f = 0; f < n; ++f) out.push_back(RenderWallFrame(so, f, TracersAt(passes, f, so.velocity, Look()), &rng));
  return out;
}

// The renderer's default tracer colours, in tracer order (render --tracer-color; the samples of
// data_samples/rendered use them).
const std::vector<Rgb> kRenderPalette = {{215, 55, 45},  {40, 170, 60},  {40, 90, 215},  {215, 200, 40},
                                         {200, 50, 190}, {40, 190, 205}, {235, 130, 30}, {120, 50, 200}};

// One visible tracer image of a rendered sample's VIDEO.truth.csv (columns frame, visible, x, y,
// z, phi, image_x, image_y, area, tracer): the pixel of its wall point and the centroid of its
// visible coverage. Throws std::runtime_error on a missing file or a malformed row.
struct TruthRow {
  std::int64_t frame = 0;
  int tracer = 0;
  Eigen::Vector2d centre, coverage;
};

std::vector<TruthRow> ReadRenderTruth(const std::string& file) {
  std::ifstream in(file);
  if (!in.good()) throw std::runtime_error(file + ": cannot read");
  std::vector<TruthRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'f') continue;
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
    if (v.size() != 10u) throw std::runtime_error(file + ": expected 10 columns in '" + line + "'");
    if (v[1] != 1) continue;
    rows.push_back({static_cast<std::int64_t>(v[0]), static_cast<int>(v[9]), Eigen::Vector2d(v[2], v[3]),
                    Eigen::Vector2d(v[6], v[7])});
  }
  return rows;
}

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TrackRunOptions RunOpts(bool known_colour = true) {
  TrackRunOptions o;
  if (known_colour) o.tracker.tracer_colors = {kRed};
  o.tracker.localize.half_window = 0;
  return o;
}

void ExpectTwoSightings(const TrackResult& r, double tol_px, int missing_frames = 0) {
  ASSERT_EQ(r.sightings.size(), 2u);
  EXPECT_EQ(r.sightings[0].first_frame, 2);
  EXPECT_EQ(r.sightings[0].last_frame, 20);
  EXPECT_EQ(r.sightings[1].first_frame, 40);
  EXPECT_EQ(r.sightings[1].last_frame, 55);
  EXPECT_EQ(static_cast<int>(r.detections.size()), 19 + 16 - missing_frames);
  for (const Detection& d : r.detections) {
    const auto truth = TracersAt(kPasses, static_cast<int>(d.frame), Small().velocity, Look());
    ASSERT_EQ(truth.size(), 1u) << d.frame;
    EXPECT_NEAR(d.x, truth[0].x, tol_px) << d.frame;
    EXPECT_NEAR(d.y, truth[0].y, tol_px) << d.frame;
  }
  // Velocity of the sightings = the wall's.
  EXPECT_NEAR(r.sightings[0].vy, Small().velocity, 0.05);
  EXPECT_NEAR(r.sightings[0].vx, 0.0, 0.05);
}

TEST(TrackVideo, ImageSequenceWithACorruptFrameIsSkippedWarnedCounted) {
  const fs::path d = Dir("seq_corrupt");
  const auto frames = Frames(60, Small(), kPasses);
  for (int i = 0; i < 60; ++i) cv::imwrite((d / cv::format("img_%04d.png", i)).string(), frames[i]);
  std::ofstream(d / "img_0010.png", std::ios::binary | std::ios::trunc) << "\x89PNG\r\n garbage";
  VideoSource src((d / "img_%04d.png").string());
  const TrackResult r = TrackVideo(src, RunOpts());
  EXPECT_EQ(r.frames, 59);
  EXPECT_EQ(r.decode_failures, 1);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("img_0010.png"), std::string::npos) << r.warnings[0];
  ExpectTwoSightings(r, 0.15, 1);  // frame 10 missing: the gap is bridged
  for (const Detection& det : r.detections) EXPECT_NE(det.frame, 10);
}

// Seek continues at the frame asked for: exactly in an image sequence and in a lossless
// (intra-only) video, with the same pixels as reading through to it; clamped at frame 0; past the
// end of a sequence there is no next frame.
TEST(VideoSource, SeekLandsOnTheFrameOfASequenceAndALosslessVideo) {
  auto copy_of = [](const VideoFrame& f) {
    return cv::Mat(f.image.height, f.image.width, CV_8UC3, const_cast<std::uint8_t*>(f.image.data), f.image.stride)
        .clone();
  };
  auto same = [](const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0;
  };
  const fs::path d = Dir("seq_seek");
  const auto frames = Frames(12, Small(), kPasses);
  for (int i = 0; i < 12; ++i) cv::imwrite((d / cv::format("img_%04d.png", i + 3)).string(), frames[i]);
  for (const std::string& input : {(d / "img_%04d.png").string(), (d / "img_*.png").string(),
                                   std::string(TUMBLER_SOURCE_DIR) + "/data_samples/rendered/wall.mkv"}) {
    SCOPED_TRACE(input);
    VideoSource src(input);
    VideoFrame f;
    cv::Mat seventh;
    for (int i = 0; i <= 7; ++i) ASSERT_TRUE(src.Next(&f));
    seventh = copy_of(f);
    ASSERT_TRUE(src.Seek(7));
    ASSERT_TRUE(src.Next(&f));
    EXPECT_EQ(f.index, 7);
    EXPECT_TRUE(same(copy_of(f), seventh));
    ASSERT_TRUE(src.Seek(-4));
    ASSERT_TRUE(src.Next(&f));
    EXPECT_EQ(f.index, 0);
  }
  VideoSource seq((d / "img_%04d.png").string());
  VideoFrame f;
  ASSERT_TRUE(seq.Seek(12));
  EXPECT_FALSE(seq.Next(&f));
}

TEST(TrackVideo, GlobPatternAndAutoColourWithALateTracer) {
  const fs::path d = Dir("seq_glob");
  // The tracer appears only at frame 40, after the first auto_color_frames (20) frames: the
  // colour finder looks at runs of frames spread over the whole sequence (seeking), so it is found.
  const std::vector<TracerPass> late = {{40, 55, 100.7, 30.6}};
  const auto frames = Frames(60, Small(), late);
  for (int i = 0; i < 60; ++i) cv::imwrite((d / cv::format("f%03d.png", i)).string(), frames[i]);
  VideoSource src((d / "f*.png").string());
  EXPECT_EQ(src.frame_count_hint(), 60);
  TrackRunOptions o = RunOpts(false);
  o.tracker.auto_color_frames = 20;
  const TrackResult r = TrackVideo(src, o);
  ASSERT_TRUE(r.tracer_found);
  EXPECT_TRUE(r.tracer_color_auto);
  ASSERT_EQ(r.sightings.size(), 1u);
  EXPECT_EQ(r.sightings[0].first_frame, 40);
  EXPECT_EQ(r.sightings[0].last_frame, 55);
}

// The rendered H.264 sample with 8 tracers (data_samples/rendered; the renderer's palette below):
// the automatic finder tells apart tracers of neighbouring hues that the lossy chroma smears into
// one another (it found 3 of the 8 when its hue clusters grew over every populated bin), and finds
// the cyan tracer that first shows at frame 407 of 1412 (missed while it looked at the first 300
// frames only). Each colour found is nearest one tracer, none twice, and tracking with the colours
// found keeps identities: against the renderer's truth, >= 90 % of all detections and >= 2/3 of
// each colour's lie within 4 px of that colour's own tracer (measured 91 %; the cyan colour's
// 72 %, as it also takes codec-smeared pixels of its neighbours; with the colours given 97 %).
// A found colour need not sit close to the palette's: the finder's blue lies farther from the
// renderer's blue than half the distance to blue's nearest other tracer colour (the check this
// test made while the sample was 692 frames long), yet 170 of its 178 detections are on blue.
TEST(TrackVideo, AutoColourFindsAllEightTracersOfTheRenderedSample) {
  const std::vector<Rgb>& palette = kRenderPalette;
  const std::string sample = std::string(TUMBLER_SOURCE_DIR) + "/data_samples/rendered/wall_noisy.mp4";
  VideoSource src(sample);
  ASSERT_EQ(src.frame_count_hint(), 1412);
  TrackRunOptions o = RunOpts(false);
  o.tracker.min_radius = 3.0;  // what `tumbler track` uses
  int examined = 0;
  const std::vector<Rgb> found = FindTracerColors(src, o.tracker, nullptr, &examined);
  EXPECT_EQ(examined, o.tracker.auto_color_frames);
  ASSERT_EQ(found.size(), 8u);
  std::vector<int> own(found.size()), seen(8, 0);  // the tracer each found colour names
  for (std::size_t i = 0; i < found.size(); ++i) {
    int best = 0;
    for (int k = 1; k < 8; ++k)
      if (ColorDistance(found[i], palette[k]) < ColorDistance(found[i], palette[best])) best = k;
    own[i] = best;
    ++seen[static_cast<std::size_t>(best)];
  }
  for (int k = 0; k < 8; ++k) EXPECT_EQ(seen[static_cast<std::size_t>(k)], 1) << "tracer " << k;

  VideoSource again(sample);
  const TrackResult r = TrackVideo(again, o);
  ASSERT_TRUE(r.tracer_color_auto);
  std::map<std::pair<std::int64_t, int>, Eigen::Vector2d> truth;
  for (const TruthRow& t : ReadRenderTruth(sample + ".truth.csv")) truth[{t.frame, t.tracer}] = t.coverage;
  std::vector<int> right(found.size(), 0), all(found.size(), 0);
  for (const Detection& d : r.detections) {
    ASSERT_LT(d.id, static_cast<int>(found.size()));
    const auto id = static_cast<std::size_t>(d.id);
    ++all[id];
    const auto t = truth.find({d.frame, own[id]});
    right[id] += t != truth.end() && (Eigen::Vector2d(d.x, d.y) - t->second).norm() < 4.0;
  }
  int n_right = 0, n_all = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    std::printf("found %.0f,%.0f,%.0f -> tracer %d: %d of %d detections on it\n", found[i][0], found[i][1], found[i][2],
                own[i], right[i], all[i]);
    EXPECT_GE(3 * right[i], 2 * all[i]) << "colour " << i << " (tracer " << own[i] << ")";
    n_right += right[i];
    n_all += all[i];
  }
  EXPECT_GE(n_all, 1300);
  EXPECT_GE(10 * n_right, 9 * n_all);
}

// The 8 colours given, on the same lossy sample (H.264, 4:2:0 at 315 kbit/s, noise, shading),
// against the renderer's truth (the centroid of each tracer's visible coverage, per frame):
// every tracer located to <= 0.25 px RMS per axis (measured 0.22 over 1,386 detections), and one
// detection per bead.
// The check can fail: before a bead's colour blob split by the codec counted as two detections
// and lone codec pixels of a neighbouring tracer's colour cut holes into a bead's channel, the
// RMS was 0.40 px, with 20 second detections of a bead within its radius.
TEST(TrackVideo, EightGivenColoursOnTheLossySampleAgreeWithTheRenderersTruth) {
  const std::string sample = std::string(TUMBLER_SOURCE_DIR) + "/data_samples/rendered/wall_noisy.mp4";
  VideoSource src(sample);
  TrackRunOptions o = RunOpts(false);
  o.tracker.tracer_colors = kRenderPalette;
  o.tracker.min_radius = 3.0;  // what `tumbler track` uses
  const TrackResult r = TrackVideo(src, o);
  std::map<std::pair<std::int64_t, int>, Eigen::Vector2d> truth;
  for (const TruthRow& t : ReadRenderTruth(sample + ".truth.csv")) truth[{t.frame, t.tracer}] = t.coverage;
  ASSERT_FALSE(truth.empty());
  double sum2 = 0;
  int matched = 0;
  for (std::size_t i = 0; i < r.detections.size(); ++i) {
    const Detection& d = r.detections[i];
    for (std::size_t j = i + 1; j < r.detections.size(); ++j) {
      const Detection& e = r.detections[j];
      if (e.frame == d.frame && e.id == d.id) {
        EXPECT_GT(std::hypot(e.x - d.x, e.y - d.y), std::sqrt(std::max(d.area, e.area) / std::numbers::pi))
            << "frame " << d.frame << ": tracer " << d.id << " detected twice on one bead";
      }
    }
    const auto t = truth.find({d.frame, d.id});
    if (t == truth.end()) continue;
    const Eigen::Vector2d err = Eigen::Vector2d(d.x, d.y) - t->second;
    if (err.cwiseAbs().maxCoeff() > 4) continue;  // a bead in front hides most of it
    sum2 += err.squaredNorm();
    ++matched;
  }
  ASSERT_GE(matched, 1300);
  const double rms = std::sqrt(sum2 / (2.0 * matched));
  std::printf("8 colours on wall_noisy.mp4: %zu detections, %d matched, RMS %.3f px per axis\n", r.detections.size(),
              matched, rms);
  EXPECT_LE(rms, 0.25);
}

// With the wall camera and the bead diameter, a detection is the image of the bead's wall point,
// not the centroid of its face's image (which the curved wall's perspective shifts by up to
// ~0.2 px toward the image centre here): on the lossless rendered sample, against the pixel of
// each tracer's wall point (truth `x, y`), over the beads whose image is whole (the truth's
// coverage centroid within 0.3 px of that pixel: not cut by the image edge or a bead in front).
// Measured: 0.039 px RMS per axis with the correction, 0.103 px without (the check can fail).
TEST(TrackVideo, WallMappedDetectionsAreTheImageOfTheBeadsWallPoint) {
  const std::string sample = std::string(TUMBLER_SOURCE_DIR) + "/data_samples/rendered/wall.mkv";
  std::map<std::pair<std::int64_t, int>, Eigen::Vector2d> centre;
  for (const TruthRow& t : ReadRenderTruth(sample + ".truth.csv"))
    if ((t.coverage - t.centre).norm() < 0.3) centre[{t.frame, t.tracer}] = t.centre;
  ASSERT_FALSE(centre.empty());
  auto rms = [&](double bead_diameter, int* n) {
    VideoSource src(sample);
    TrackRunOptions o = RunOpts(false);
    o.tracker.tracer_colors = kRenderPalette;
    o.tracker.min_radius = 3.0;
    o.wall_camera = calibration::LoadWallCamera(sample + ".wallcam.json");
    o.bead_diameter = bead_diameter;
    const TrackResult r = TrackVideo(src, o);
    double sum2 = 0;
    *n = 0;
    for (const Detection& d : r.detections) {
      const auto t = centre.find({d.frame, d.id});
      if (t == centre.end() || !d.wall_ok) continue;
      sum2 += (Eigen::Vector2d(d.x, d.y) - t->second).squaredNorm();
      ++*n;
    }
    return *n ? std::sqrt(sum2 / (2.0 * *n)) : NAN;
  };
  int n_corrected = 0, n_plain = 0;
  const double corrected = rms(0.002, &n_corrected), plain = rms(0.0, &n_plain);
  std::printf("wall.mkv, whole beads: %d detections, RMS %.3f px per axis (image centroid: %.3f)\n", n_corrected,
              corrected, plain);
  EXPECT_GE(n_corrected, 30);
  EXPECT_EQ(n_corrected, n_plain);
  EXPECT_LE(corrected, 0.05);
  EXPECT_GT(plain, 0.08);
}

// While a sighting is open, only windows around its predicted positions are searched (and the
// whole frame every full_scan_every frames): the tracked tracer keeps every detection, exactly
// as with a full search of every frame; a second blob entering meanwhile is picked up at the
// next full search; after the sighting closes, a tracer entering elsewhere is found at once.
TEST(TrackVideo, SearchAroundThePredictionLosesNoDetection) {
  const fs::path d = Dir("seq_roi");
  const std::vector<TracerPass> passes = {{2, 40, 30.3, 10.2}, {12, 30, 120.6, 15.4}, {50, 58, 80.2, 40.7}};
  const auto frames = Frames(60, Small(), passes);
  for (int i = 0; i < 60; ++i) cv::imwrite((d / cv::format("f%03d.png", i)).string(), frames[i]);
  auto run = [&](int every) {
    VideoSource src((d / "f%03d.png").string());
    TrackRunOptions o = RunOpts();
    o.tracker.full_scan_every = every;
    return TrackVideo(src, o);
  };
  const TrackResult full = run(1), roi = run(4);
  ASSERT_EQ(full.detections.size(), 39u + 19u + 9u);
  auto find = [](const TrackResult& r, std::int64_t frame, double x) -> const Detection* {
    for (const Detection& det : r.detections)
      if (det.frame == frame && std::abs(det.x - x) < 5) return &det;
    return nullptr;
  };
  int second_missing = 0;
  for (const Detection& a : full.detections) {
    const Detection* b = find(roi, a.frame, a.x);
    const bool second = std::abs(a.x - 120.6) < 5;
    if (!b) {
      EXPECT_TRUE(second) << "frame " << a.frame << " x " << a.x;
      ++second_missing;
      continue;
    }
    EXPECT_NEAR(b->x, a.x, 1e-9);
    EXPECT_NEAR(b->y, a.y, 1e-9);
  }
  EXPECT_LE(second_missing, 3);  // found at the next full search
  EXPECT_EQ(roi.detections.size() + second_missing, full.detections.size());
  ASSERT_EQ(roi.sightings.size(), 3u);
  EXPECT_EQ(roi.sightings[2].first_frame, 50);
  EXPECT_EQ(roi.sightings[2].last_frame, 58);
}

TEST(TrackVideo, NoTracerAtAllIsAnEmptyResult) {
  const fs::path d = Dir("seq_none");
  const auto frames = Frames(40, Small(), {});
  for (int i = 0; i < 40; ++i) cv::imwrite((d / cv::format("f%03d.png", i)).string(), frames[i]);
  VideoSource src((d / "f%03d.png").string());
  const TrackResult r = TrackVideo(src, RunOpts(false));
  EXPECT_FALSE(r.tracer_found);
  EXPECT_EQ(r.frames, 40);
  EXPECT_TRUE(r.detections.empty());
  EXPECT_TRUE(r.sightings.empty());
}

struct Codec {
  const char* file;
  const char* fourcc;
  double tol;
};
class TrackCodec : public ::testing::TestWithParam<Codec> {};

TEST_P(TrackCodec, VideoFileLosslessAndLossy) {
  const fs::path d = Dir(std::string("video_") + GetParam().fourcc);
  const fs::path file = d / GetParam().file;
  ASSERT_TRUE(tumbler::testing::WriteVideo(file.string(), GetParam().fourcc, 30.0, Frames(60, Small(), kPasses)))
      << "codec " << GetParam().fourcc << " not available";
  VideoSource src(file.string());
  EXPECT_NEAR(src.fps(), 30.0, 1e-6);
  const TrackResult r = TrackVideo(src, RunOpts());
  EXPECT_EQ(r.frames, 60);
  EXPECT_EQ(r.decode_failures, 0);
  ExpectTwoSightings(r, GetParam().tol);
}

INSTANTIATE_TEST_SUITE_P(Codecs, TrackCodec,
                         ::testing::Values(Codec{"v.mkv", "FFV1", 0.15}, Codec{"v.avi", "MJPG", 0.4}));

TEST(TrackVideo, MissingInputIsAnInputError) {
  EXPECT_THROW(VideoSource("/nonexistent/video.mkv"), InputError);
  EXPECT_THROW(VideoSource("/nonexistent/img_%04d.png"), InputError);
  const fs::path d = Dir("notvideo");
  std::ofstream(d / "x.avi") << "not a video";
  EXPECT_THROW(VideoSource((d / "x.avi").string()), InputError);
}

TEST(TrackVideo, WallCameraMapsDetectionsToTheWall) {
  const fs::path d = Dir("seq_wall");
  const auto frames = Frames(60, Small(), kPasses);
  for (int i = 0; i < 60; ++i) cv::imwrite((d / cv::format("f%03d.png", i)).string(), frames[i]);
  VideoSource src((d / "f%03d.png").string());
  TrackRunOptions o = RunOpts();
  calibration::Shell shell;
  o.wall_camera = calibration::WallCamera::BelowSphere(calibration::Intrinsics::Ideal(160, 120, 150.0), shell, 0.05);
  const TrackResult r = TrackVideo(src, o);
  ASSERT_EQ(r.sightings.size(), 2u);
  for (const Detection& det : r.detections) {
    ASSERT_TRUE(det.wall_ok);
    // Image x runs along z: right of the centre column = z > 0.
    EXPECT_EQ(det.z > 0, det.x > 79.5);
  }
  EXPECT_TRUE(r.sightings[0].wall_ok);
  EXPECT_LT(r.sightings[0].z, r.sightings[1].z);  // x = 60.3 vs 100.7
}

TEST(Passes, NumberOfPassesFromTheSolidBodyTime) {
  // Independent truth: tau/T = 1/2 + asin(h/r)/pi (paper Sec. II) with the level h of the
  // core solver; sightings spaced by 1, 3 and 9 cycles at known z.
  const double D = 0.14, fill = 0.3, rpm = 30;
  const FreeSurface fs = SolveFreeSurface(Tumbler::Sphere(D), FreeSurfaceOptions{fill, 2});
  const double h = fs.level;
  ASSERT_LT(h, 0);
  auto tau = [&](double z) {
    const double r = std::sqrt(D * D / 4 - z * z);
    return (0.5 + std::asin(h / r) / std::numbers::pi) * 60.0 / rpm;
  };
  std::vector<Sighting> s(5);
  const double z[5] = {0.010, 0.012, 0.0125, 0.020, 0.021};
  const int cycles[4] = {1, 3, 9, 2};
  double t = 1.0;
  for (int i = 0; i < 5; ++i) {
    s[i].wall_ok = true;
    s[i].z = z[i];
    s[i].t_mid = t;
    if (i < 4) t += cycles[i] * 0.5 * (tau(z[i]) + tau(z[i + 1])) + 0.05;  // jitter << tau
  }
  ComputePassesOptions po;
  po.rpm = rpm;
  po.diameter = D;
  po.fill = fill;
  po.cycle = CycleSource::kGeometry;  // the cycle = the geometric stay (no flowing time here)
  const PassesSummary p = ComputePasses(s, po);
  EXPECT_NEAR(p.level, h, 1e-12);
  EXPECT_EQ(p.pairs, 4);
  EXPECT_EQ(p.beyond_max, 1);  // 9 cycles > 6
  ASSERT_EQ(p.passes.size(), 3u);
  EXPECT_EQ(p.passes[0].n_passes, 1);
  EXPECT_NEAR(p.passes[0].dz, 0.002, 1e-15);
  EXPECT_EQ(p.passes[1].n_passes, 3);
  EXPECT_NEAR(p.passes[1].dz, 0.0005 / 3, 1e-15);
  EXPECT_NEAR(p.passes[1].z, 0.012, 1e-15);
  EXPECT_EQ(p.passes[2].n_passes, 2);
  EXPECT_NEAR(p.passes[2].dz, 0.0005, 1e-15);
  const ObservationTable tab = PassesTable(p.passes);
  std::string why;
  EXPECT_TRUE(tab.IsValid(&why)) << why;
  EXPECT_EQ(tab.rows(), 3u);
  po.fill = 1.5;
  EXPECT_THROW(ComputePasses(s, po), InputError);
}

TEST(Sightings, GapsOfTwoFramesAreBridgedThreeAreNot) {
  std::vector<Detection> d;
  for (int f = 0; f < 30; ++f) {
    if (f == 5 || f == 6) continue;    // gap of 2: bridged
    if (f >= 15 && f <= 17) continue;  // gap of 3: a new sighting
    d.push_back({f, 10.0, 2.0 * f});
  }
  const auto s = LinkSightings(d, LinkOptions{}, 30.0);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].first_frame, 0);
  EXPECT_EQ(s[0].last_frame, 14);
  EXPECT_EQ(s[1].first_frame, 18);
  EXPECT_NEAR(s[0].vy, 2.0, 1e-12);
  EXPECT_NEAR(s[0].t_mid, 7.0 / 30.0, 1e-12);
}

TEST(Sightings, TwoBlobsMovingTogetherStayTwoSightings) {
  std::vector<Detection> d;
  for (int f = 0; f < 10; ++f) {
    d.push_back({f, 10.0, 5.0 + 2 * f});
    d.push_back({f, 60.0, 8.0 + 2 * f});
  }
  const auto s = LinkSightings(d, LinkOptions{}, 30.0);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].detections, 10);
  EXPECT_EQ(s[1].detections, 10);
  EXPECT_NE(s[0].x, s[1].x);
}

}  // namespace
}  // namespace tumbler::imaging
