// Several tracers in one rendered wall video: the renderer draws 8 tracers of the 8 default
// colours (truth per tracer), the tracker follows each by its colour (id = the colour's index):
// every tracer's detections against its own truth, no detection given another tracer's id, the
// colours found without being told, and the bad-input rules (a colour twice, two colours too
// close: one error naming both; a colour never seen: a warning).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "render/synthetic_frames.h"
#include "tumbler/core/error.h"
#include "tumbler/imaging/tracker.h"
#include "tumbler/imaging/video_source.h"
#include "tumbler/render/render.h"
#include "tumbler/render/video.h"

namespace tumbler::render {
namespace {

namespace fs = std::filesystem;
using testing::OnSphere;
using testing::RotatedAboutAxis;
using testing::WallLayer;

constexpr double kRi = 0.02, kD = 0.002;
constexpr int kTracers = 8, kFrames = 36;

imaging::Rgb Rgb(const Bgr& c) { return {c[2], c[1], c[0]}; }

// A bead layer on the wall with 8 of its beads made tracers (species 2), spread over the view.
Frame EightTracerLayer() {
  Frame f;
  WallLayer(&f, kRi, kD, 0.014, 1.6, 0, 0, 1.04, 0, false);
  const double zs[4] = {-0.0085, -0.003, 0.0025, 0.008};
  const double phis[2] = {-0.42, -0.12};
  for (int k = 0; k < kTracers; ++k) {
    const Eigen::Vector3d target = OnSphere(kRi - 0.5 * kD, zs[k % 4], phis[k / 4] + 0.03 * (k % 4));
    std::size_t best = 0;
    double bd = 1e30;
    for (std::size_t i = 0; i < f.particles(); ++i) {
      const double d =
          (Eigen::Vector3d(f.position[3 * i], f.position[3 * i + 1], f.position[3 * i + 2]) - target).norm();
      if (f.species[i] == 0 && d < bd) {
        bd = d;
        best = i;
      }
    }
    f.species[best] = 2;
  }
  return f;
}

struct Video {
  fs::path file;
  std::vector<std::vector<TracerTruth>> truth;  // per frame, per tracer
};

// 36 frames of the layer turning past the camera (0.012 rad per frame), shaded, FFV1.
const Video& EightTracerVideo() {
  static const Video v = [] {
    Video out;
    const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "render_tracers";
    fs::create_directories(dir);
    out.file = dir / "eight.mkv";
    WallViewOptions o;
    o.camera = DefaultWallCamera(kRi, 0.003, 320, 240);
    o.effects.shading = true;
    const WallRenderer renderer(o);
    const Frame base = EightTracerLayer();
    VideoOutput video(out.file.string(), 30, 320, 240);
    for (int k = 0; k < kFrames; ++k) {
      std::vector<TracerTruth> t;
      video.Write(renderer.RenderAll(RotatedAboutAxis(base, 0.012 * k), k, &t));
      out.truth.push_back(t);
    }
    video.Commit();
    return out;
  }();
  return v;
}

imaging::TrackResult Track(const std::vector<imaging::Rgb>& colors) {
  imaging::VideoSource src(EightTracerVideo().file.string());
  imaging::TrackRunOptions o;
  o.tracker.tracer_colors = colors;
  o.tracker.min_radius = 3.0;
  return imaging::TrackVideo(src, o);
}

std::vector<imaging::Rgb> Palette8() {
  std::vector<imaging::Rgb> c;
  for (int k = 0; k < kTracers; ++k) c.push_back(Rgb(Palette{}.TracerColor(k)));
  return c;
}

TEST(Tracers, EightTracersEachTrackedAgainstItsOwnTruth) {
  const Video& v = EightTracerVideo();
  ASSERT_EQ(v.truth.front().size(), static_cast<std::size_t>(kTracers));
  const imaging::TrackResult r = Track(Palette8());
  ASSERT_EQ(r.tracers.size(), static_cast<std::size_t>(kTracers));
  std::vector<double> s2(kTracers, 0), s2_img(kTracers, 0);
  std::vector<int> n(kTracers, 0), expected(kTracers, 0);
  int swapped = 0, unmatched = 0;
  for (int f = 0; f < kFrames; ++f)
    for (const TracerTruth& t : v.truth[f])
      if (t.visible && t.x > 15 && t.x < 305 && t.y > 15 && t.y < 225) ++expected[t.index];
  for (const imaging::Detection& d : r.detections) {
    const auto& ts = v.truth[static_cast<std::size_t>(d.frame)];
    const TracerTruth* own = &ts[static_cast<std::size_t>(d.id)];
    for (const TracerTruth& t : ts)
      if (t.index != d.id && t.visible && std::hypot(d.x - t.x, d.y - t.y) < 3) ++swapped;
    if (!own->visible || std::hypot(d.x - own->x, d.y - own->y) > 3) {
      ++unmatched;
      continue;
    }
    if (own->x < 15 || own->x > 305 || own->y < 15 || own->y > 225) continue;  // cut by the border
    s2[d.id] += std::pow(d.x - own->x, 2) + std::pow(d.y - own->y, 2);
    s2_img[d.id] += std::pow(d.x - own->image_x, 2) + std::pow(d.y - own->image_y, 2);
    ++n[d.id];
  }
  EXPECT_EQ(swapped, 0);
  EXPECT_EQ(unmatched, 0);
  for (int k = 0; k < kTracers; ++k) {
    // Against the camera model's pixel of the centre (x, y) the perspective of a disk on the
    // curved wall adds up to ~0.2-0.3 px toward the image edge (TracerTruth); against the
    // centroid of the tracer's visible coverage the tracker's own error remains.
    const double rms = n[k] ? std::sqrt(s2[k] / n[k]) : NAN, rms_img = n[k] ? std::sqrt(s2_img[k] / n[k]) : NAN;
    std::printf(
        "tracer %d (%3.0f,%3.0f,%3.0f): %2d of %2d inner frames detected, RMS %.4f px vs the centre's "
        "pixel, %.4f px vs the coverage centroid\n",
        k, r.tracers[k].rgb[0], r.tracers[k].rgb[1], r.tracers[k].rgb[2], n[k], expected[k], rms, rms_img);
    EXPECT_GT(expected[k], 10) << k;
    EXPECT_EQ(n[k], expected[k]) << k;
    // The two tracers near the image's left edge (z = -8.5 mm) are seen most obliquely: there the
    // tracker is 0.15 px from the coverage centroid (measured), inside the view 0.04-0.08 px.
    const bool edge = k == 0 || k == 1;
    EXPECT_LT(rms_img, edge ? 0.2 : 0.1) << k;
    EXPECT_LT(rms, 0.3) << k;
    EXPECT_GE(r.tracers[k].sightings, 1) << k;
  }
  for (const imaging::Sighting& s : r.sightings) EXPECT_GE(s.id, 0);
}

TEST(Tracers, TheEightColoursAreFoundWithoutBeingGiven) {
  const imaging::TrackResult r = Track({});
  ASSERT_TRUE(r.tracer_color_auto);
  ASSERT_EQ(r.tracers.size(), static_cast<std::size_t>(kTracers));
  // Each found colour is nearest to a different palette colour.
  const std::vector<imaging::Rgb> p = Palette8();
  std::vector<int> hit(kTracers, 0);
  for (const imaging::TracerSummary& t : r.tracers) {
    int best = 0;
    for (int k = 1; k < kTracers; ++k)
      if (imaging::ColorDistance(t.rgb, p[k]) < imaging::ColorDistance(t.rgb, p[best])) best = k;
    std::printf("found colour %3.0f,%3.0f,%3.0f -> palette %d (%.1f Lab units), %lld detections\n", t.rgb[0], t.rgb[1],
                t.rgb[2], best, imaging::ColorDistance(t.rgb, p[best]), static_cast<long long>(t.detections));
    ++hit[best];
    EXPECT_GT(t.detections, 10);
  }
  for (int k = 0; k < kTracers; ++k) EXPECT_EQ(hit[k], 1) << k;
}

TEST(Tracers, AColourGivenTwiceOrTwoTooCloseIsOneErrorNamingBoth) {
  auto message = [](const std::vector<imaging::Rgb>& c) {
    try {
      Track(c);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string twice = message({{215, 55, 45}, {40, 170, 60}, {215, 55, 45}});
  EXPECT_NE(twice.find("215,55,45"), std::string::npos) << twice;
  EXPECT_NE(twice.find("twice"), std::string::npos) << twice;
  const std::string close = message({{215, 55, 45}, {215, 62, 45}});
  EXPECT_NE(close.find("215,55,45"), std::string::npos) << close;
  EXPECT_NE(close.find("215,62,45"), std::string::npos) << close;
  EXPECT_NE(close.find("too close"), std::string::npos) << close;
}

TEST(Tracers, AColourNeverSeenIsAWarningNotASilentEmptyResult) {
  // Red is in the video; a pale tan is not (nor near any of the 8 colours).
  const imaging::TrackResult r = Track({{215, 55, 45}, {200, 165, 130}});
  ASSERT_EQ(r.tracers.size(), 2u);
  EXPECT_GT(r.tracers[0].detections, 10);
  EXPECT_EQ(r.tracers[1].detections, 0);
  bool warned = false;
  for (const std::string& w : r.warnings)
    warned |= w.find("tracer 1") != std::string::npos && w.find("never seen") != std::string::npos;
  EXPECT_TRUE(warned);
}

}  // namespace
}  // namespace tumbler::render
