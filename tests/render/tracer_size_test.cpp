// A tracer larger than the bed's beads (the paper's 3 mm tracer among 2 mm beads) through the
// curved wall: its image's centroid lies off the image of its wall point by the perspective of a
// disk of ITS size, so the wall-point correction (TrackRunOptions::bead_diameter, `track
// --tracer-diameter`) must use the tracer's diameter, not the bed's. Rendered frames of a 2 mm
// bead layer with four 3 mm tracers turning past the camera, tracked with the correction for a
// 3 mm disk, for a 2 mm disk and without it, against the renderer's pixel of each tracer's wall
// point. The frames are shaded (the bead darkens toward its rim) and tracked as `tumbler track`
// tracks (window from the blob's size: a fixed 13 px window inside an 11 px-radius image finds no
// edge and rejects every detection).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "render/synthetic_frames.h"
#include "tumbler/imaging/tracker.h"
#include "tumbler/imaging/video_source.h"
#include "tumbler/render/render.h"
#include "tumbler/render/video.h"

namespace tumbler::render {
namespace {

namespace fs = std::filesystem;
using testing::AddParticle;
using testing::OnSphere;
using testing::RotatedAboutAxis;
using testing::WallLayer;

constexpr double kRi = 0.02, kBed = 0.002, kTracer = 0.003;
constexpr int kTracers = 4, kFrames = 30;

// The bed layer on the wall, with four 3 mm tracers touching the wall (centres at Ri - 1.5 mm)
// in place of the bed beads they would overlap, spread over the view (toward its edges too,
// where the perspective offset is largest).
Frame LayerWithLargeTracers() {
  Frame bed;
  WallLayer(&bed, kRi, kBed, 0.014, 1.6, 0, 0, 1.04, 0, false);
  const double zs[kTracers] = {-0.008, -0.0025, 0.003, 0.0085};
  const double phis[kTracers] = {-0.45, -0.20, -0.35, -0.10};
  std::vector<Eigen::Vector3d> centres;
  for (int k = 0; k < kTracers; ++k)
    centres.push_back(OnSphere(kRi, zs[k], phis[k]).normalized() * (kRi - 0.5 * kTracer));
  Frame f;
  for (std::size_t i = 0; i < bed.particles(); ++i) {
    const Eigen::Vector3d c(bed.position[3 * i], bed.position[3 * i + 1], bed.position[3 * i + 2]);
    bool free = true;
    for (const Eigen::Vector3d& t : centres) free &= (c - t).norm() >= 1.02 * 0.5 * (kBed + kTracer);
    if (free) AddParticle(&f, c, kBed, 0);
  }
  for (const Eigen::Vector3d& t : centres) AddParticle(&f, t, kTracer, 2);
  return f;
}

TEST(TracerSize, WallPointCorrectionUsesTheTracersOwnDiameter) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "render_tracer_size";
  fs::create_directories(dir);
  const fs::path file = dir / "large_tracers.mkv";
  WallViewOptions o;
  o.camera = DefaultWallCamera(kRi, 0.003, 320, 240);
  o.effects.shading = true;
  const WallRenderer renderer(o);
  const Frame base = LayerWithLargeTracers();
  std::vector<std::vector<TracerTruth>> truth;
  {
    VideoOutput video(file.string(), 30, 320, 240);
    for (int k = 0; k < kFrames; ++k) {
      std::vector<TracerTruth> t;
      video.Write(renderer.RenderAll(RotatedAboutAxis(base, 0.01 * k), k, &t));
      truth.push_back(t);
    }
    video.Commit();
  }
  ASSERT_EQ(truth.front().size(), static_cast<std::size_t>(kTracers));
  // RMS per axis against the pixel of each tracer's wall point, over the detections of whole
  // images (the tracer's centre 20 px or more inside the image border).
  auto rms = [&](double bead_diameter, int* n) {
    imaging::VideoSource src(file.string());
    imaging::TrackRunOptions t;
    for (int k = 0; k < kTracers; ++k) {
      const Bgr c = Palette{}.TracerColor(k);
      t.tracker.tracer_colors.push_back({c[2], c[1], c[0]});
    }
    t.tracker.min_radius = 3.0;          // what `tumbler track` uses,
    t.tracker.localize.half_window = 0;  // and its window from the blob's size
    t.wall_camera = renderer.camera();
    t.bead_diameter = bead_diameter;
    const imaging::TrackResult r = imaging::TrackVideo(src, t);
    double s2 = 0;
    *n = 0;
    for (const imaging::Detection& d : r.detections) {
      const TracerTruth& own = truth[static_cast<std::size_t>(d.frame)][static_cast<std::size_t>(d.id)];
      if (!own.visible || own.x < 20 || own.x > 300 || own.y < 20 || own.y > 220) continue;
      if (std::hypot(d.x - own.x, d.y - own.y) > 3) continue;
      s2 += std::pow(d.x - own.x, 2) + std::pow(d.y - own.y, 2);
      ++*n;
    }
    return *n ? std::sqrt(s2 / (2.0 * *n)) : NAN;
  };
  int n3 = 0, n2 = 0, n0 = 0;
  const double own = rms(kTracer, &n3), bed = rms(kBed, &n2), none = rms(0.0, &n0);
  std::printf(
      "3 mm tracers: RMS %.3f px per axis corrected for 3 mm, %.3f for 2 mm, %.3f uncorrected (%d detections)\n", own,
      bed, none, n3);
  EXPECT_GE(n3, 3 * kFrames / 2);
  EXPECT_EQ(n2, n3);
  EXPECT_EQ(n0, n3);
  EXPECT_LE(own, 0.03);       // measured 0.005
  EXPECT_LT(own, 0.5 * bed);  // the bed's 2 mm: 0.10 (the offset grows as the disk's radius squared)
  EXPECT_LT(bed, none);       // none: 0.19
}

}  // namespace
}  // namespace tumbler::render
