// The renderer on synthetic snapshots with known geometry: truth against the camera models and
// closed forms, and the imaging code (tracker, band, section segmenter) recovering the truth from
// the pictures without knowing they are renders.
#include "tumbler/render/render.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "render/synthetic_frames.h"
#include "tumbler/calibration/outline.h"
#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/peak_fit.h"
#include "tumbler/imaging/band.h"
#include "tumbler/imaging/section.h"
#include "tumbler/imaging/tracker.h"
#include "tumbler/imaging/video_source.h"
#include "tumbler/render/video.h"
#include "tumbler/sim/section_cut.h"

namespace tumbler::render {
namespace {

namespace fs = std::filesystem;
using testing::OnSphere;
using testing::WallLayer;

constexpr double kRi = 0.02, kD = 0.002;

// RENDER_DEBUG_DIR=/some/dir writes the test images there (for a look).
void Dump(const calibration::Raster& img, const std::string& name) {
  if (const char* d = std::getenv("RENDER_DEBUG_DIR")) calibration::WritePng(img, fs::path(d) / (name + ".png"));
}

imaging::BgrView View(const calibration::Raster& r) {
  return {r.width, r.height, static_cast<std::size_t>(r.width) * 3, r.data.data()};
}

// Intensity-weighted centroid of "redness" (R - max(G, B)) in a window: independent of the tracker.
Eigen::Vector2d RedCentroid(const calibration::Raster& img, double cx, double cy, int half) {
  double s = 0, sx = 0, sy = 0;
  for (int y = std::max(0, int(cy) - half); y <= std::min(img.height - 1, int(cy) + half); ++y)
    for (int x = std::max(0, int(cx) - half); x <= std::min(img.width - 1, int(cx) + half); ++x) {
      const std::uint8_t* p = img.row(y) + 3 * x;
      const double w = std::max(0.0, double(p[2]) - std::max(p[0], p[1]));
      s += w;
      sx += w * x;
      sy += w * y;
    }
  return {sx / s, sy / s};
}

WallViewOptions WallOptions(bool refraction, int w = 320, int h = 240) {
  WallViewOptions o;
  o.camera = DefaultWallCamera(kRi, 0.003, w, h);
  o.refraction = refraction;
  return o;
}

TEST(WallView, TracerTruthIsTheCameraModelsPixelAndTheImageCentroid) {
  for (bool refraction : {true, false}) {
    const WallRenderer renderer(WallOptions(refraction));
    double worst = 0;
    for (const auto& [zt, phit] : std::vector<std::pair<double, double>>{{0.0, 0.0}, {0.0031, -0.12}, {-0.0047, 0.2}}) {
      Frame f;
      const std::int64_t id = WallLayer(&f, kRi, kD, 0.012, 0.7, zt, phit);
      TracerTruth t;
      const calibration::Raster img = renderer.Render(f, 0, &t);
      ASSERT_TRUE(t.present);
      ASSERT_TRUE(t.visible) << zt << " " << phit;
      EXPECT_EQ(t.id, id);
      EXPECT_NEAR(t.z, zt, 1e-12);
      EXPECT_NEAR(t.phi, phit, 1e-12);
      EXPECT_NEAR(t.depth, 0.5 * kD, 1e-12);
      const calibration::PixelHit ph = renderer.camera().PixelFromWall(zt, phit);
      ASSERT_TRUE(ph.ok());
      EXPECT_NEAR(t.x, ph.pixel.x(), 1e-9);
      EXPECT_NEAR(t.y, ph.pixel.y(), 1e-9);
      Dump(img, fmt::format("wall_{}_{}", refraction, zt));
      const Eigen::Vector2d c = RedCentroid(img, t.x, t.y, 20);
      worst = std::max(worst, std::hypot(c.x() - t.image_x, c.y() - t.image_y));
      std::printf(
          "wall view (refraction %d): tracer at z %.4f phi %.3f: camera-model truth (%.3f, %.3f), renderer's coverage "
          "centroid (%.3f, %.3f), measured centroid (%.3f, %.3f)\n",
          refraction, zt, phit, t.x, t.y, t.image_x, t.image_y, c.x(), c.y());
      // The perspective bias of a disk on the curved wall is small but not zero.
      EXPECT_LT(std::hypot(t.image_x - t.x, t.image_y - t.y), 0.5);
    }
    EXPECT_LT(worst, 0.05) << "refraction " << refraction;
  }
}

TEST(WallView, RefractionMovesTheImage) {
  Frame f;
  WallLayer(&f, kRi, kD, 0.012, 0.7, 0.006, 0.25);
  TracerTruth on, off;
  WallRenderer(WallOptions(true)).Render(f, 0, &on);
  WallRenderer(WallOptions(false)).Render(f, 0, &off);
  ASSERT_TRUE(on.visible && off.visible);
  // The shell magnifies: the same wall point lies farther from the image centre with refraction.
  const double c_on = std::hypot(on.x - 159.5, on.y - 119.5), c_off = std::hypot(off.x - 159.5, off.y - 119.5);
  EXPECT_GT(c_on, c_off + 1.0);
}

TEST(WallView, TrackerRecoversTheTruthOnCleanRenders) {
  const WallRenderer renderer(WallOptions(true));
  imaging::TrackerOptions to;
  to.tracer_colors = {{215, 55, 45}};
  to.localize.half_window = 0;
  imaging::Tracker tracker(to);
  double sum2 = 0, sum2_img = 0;
  int n = 0;
  for (int k = 0; k < 8; ++k) {
    const double zt = -0.004 + 0.0011 * k, phit = -0.25 + 0.07 * k;
    Frame f;
    WallLayer(&f, kRi, kD, 0.012, 0.7, zt, phit);
    TracerTruth t;
    const calibration::Raster img = renderer.Render(f, k, &t);
    ASSERT_TRUE(t.visible);
    const auto d = tracker.Detect(k, View(img));
    ASSERT_EQ(d.size(), 1u) << k;
    sum2 += (d[0].x - t.x) * (d[0].x - t.x) + (d[0].y - t.y) * (d[0].y - t.y);
    sum2_img += (d[0].x - t.image_x) * (d[0].x - t.image_x) + (d[0].y - t.image_y) * (d[0].y - t.image_y);
    ++n;
  }
  const double rms = std::sqrt(sum2 / n), rms_img = std::sqrt(sum2_img / n);
  std::printf("wall view: tracker vs camera-model truth RMS %.4f px, vs coverage centroid %.4f px (%d frames)\n", rms,
              rms_img, n);
  EXPECT_LT(rms, 0.1);
  EXPECT_LT(rms_img, 0.1);
}

TEST(WallView, OnlyBeadsNearTheWallAreDrawnAndFarOnesAreNot) {
  const WallRenderer renderer(WallOptions(true));
  Frame f;
  WallLayer(&f, kRi, kD, 0.006, 0.3, 0.0, 0.0, 1.04, 0, false);
  WallFrameStats near;
  renderer.Render(f, 0, nullptr, &near);
  EXPECT_GT(near.beads_drawn, 20);
  // The same layer moved 0.8 d inward (centres 1.3 d from the wall): not seen.
  Frame g = f;
  for (std::size_t i = 0; i < g.particles(); ++i) {
    Eigen::Map<Eigen::Vector3d> c(&g.position[3 * i]);
    c *= (kRi - 1.3 * kD) / c.norm();
  }
  WallFrameStats far;
  const calibration::Raster img = renderer.Render(g, 0, nullptr, &far);
  EXPECT_EQ(far.beads_drawn, 0);
  // ... and the frame is then the gap colour wherever the wall is seen.
  const std::uint8_t* p = img.row(120) + 3 * 160;
  EXPECT_NEAR(p[0], Palette{}.gap[0], 1);
}

TEST(WallView, DiskAreaMatchesTheWallAreaOfTheBead) {
  // One light bead straight above the camera, flat colour on the gap: the summed coverage times
  // the local wall area per pixel equals the disk area pi r^2 (to the pixel-scale error).
  WallViewOptions o = WallOptions(false, 400, 400);
  const WallRenderer renderer(o);
  Frame f;
  testing::AddParticle(&f, OnSphere(kRi, 0, 0).normalized() * (kRi - 0.5 * kD), kD, 1);
  const calibration::Raster img = renderer.Render(f, 0);
  const Palette pal;
  double area = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const double g = img.row(y)[3 * x + 2];
      const double alpha = (g - pal.gap[2]) / (pal.light[2] - pal.gap[2]);
      if (alpha <= 0.002 || std::hypot(x - 199.5, y - 199.5) > 60) continue;
      const auto a = renderer.camera().WallFromPixel({x + 0.5, y}), b = renderer.camera().WallFromPixel({x - 0.5, y});
      const auto c = renderer.camera().WallFromPixel({x, y + 0.5}), d = renderer.camera().WallFromPixel({x, y - 0.5});
      ASSERT_TRUE(a.ok() && b.ok() && c.ok() && d.ok());
      const Eigen::Vector3d du = a.wall.point_in_tumbler - b.wall.point_in_tumbler;
      const Eigen::Vector3d dv = c.wall.point_in_tumbler - d.wall.point_in_tumbler;
      area += alpha * du.cross(dv).norm();
    }
  const double truth = std::numbers::pi * 0.25 * kD * kD;
  EXPECT_NEAR(area / truth, 1.0, 0.02);
}

TEST(WallView, BadOptionsAndFramesAreInputErrors) {
  WallViewOptions o = WallOptions(true);
  o.visible_depth = 0;
  EXPECT_THROW(WallRenderer{o}, InputError);
  o = WallOptions(true);
  o.effects.noise_sigma = -1;
  EXPECT_THROW(WallRenderer{o}, InputError);
  const WallRenderer r(WallOptions(true));
  Frame f;
  f.position = {0, -0.019, 0};
  EXPECT_THROW(r.Render(f, 0), InputError);  // no diameter
}

TEST(Effects, OffByDefaultAndEachDoesWhatItSays) {
  Frame f;
  WallLayer(&f, kRi, kD, 0.012, 0.7, 0.0, 0.0);
  WallViewOptions o = WallOptions(true);
  const calibration::Raster clean = WallRenderer(o).Render(f, 0);
  EXPECT_EQ(clean.data, WallRenderer(o).Render(f, 0).data);  // deterministic
  // Noise: the difference has the asked sigma.
  o.effects.noise_sigma = 4.0;
  const calibration::Raster noisy = WallRenderer(o).Render(f, 0);
  double s2 = 0;
  std::int64_t n = 0;
  for (std::size_t i = 0; i < clean.data.size(); ++i) {
    if (clean.data[i] < 20 || clean.data[i] > 235) continue;  // away from saturation
    const double d = double(noisy.data[i]) - clean.data[i];
    s2 += d * d;
    ++n;
  }
  EXPECT_NEAR(std::sqrt(s2 / n), std::sqrt(16.0 + 1.0 / 12), 0.15);
  // Vignetting: a flat frame (no beads) darkens to 1 - v in the corners.
  o.effects = Effects{};
  o.effects.vignetting = 0.3;
  o.palette.background = o.palette.gap = {200, 200, 200};
  const calibration::Raster vig = WallRenderer(o).Render(Frame{}, 0);
  EXPECT_NEAR(vig.row(0)[0], 140, 1);
  EXPECT_NEAR(vig.row(119)[3 * 159], 200, 1);
  // Blur: spreads a sharp edge (fewer pixel-to-pixel jumps above 60 grey levels).
  auto jumps = [](const calibration::Raster& r) {
    int k = 0;
    for (int y = 0; y < r.height; ++y)
      for (int x = 1; x < r.width; ++x) k += std::abs(int(r.row(y)[3 * x + 1]) - r.row(y)[3 * x - 2]) > 12;
    return k;
  };
  o = WallOptions(true);
  o.effects.blur_px = 2.0;
  EXPECT_LT(jumps(WallRenderer(o).Render(f, 0)), jumps(clean) / 4);
}

TEST(TopView, RimAndBandAreRecoveredByTheImagingCode) {
  Frame f;
  const double level = -0.35 * kRi, zc = -0.0043, s = 0.0025;
  testing::SurfaceLayer(&f, kRi, kD, level, zc, s);
  // A few beads below the surface layer (hidden).
  testing::SurfaceLayer(&f, kRi, kD, level - kD, 1.0, 1e-3);  // all dark
  TopViewRenderOptions o;
  o.inner_radius = kRi;
  o.thickness = 0.002;
  TopTruth t;
  const calibration::Raster img = RenderTopView(f, o, &t);
  Dump(img, "top");
  ASSERT_TRUE(t.band_found) << t.message;
  // Independent truth: a Gaussian fitted to the light fraction of the surface-layer beads vs z
  // (bins of d/2), which the pixel-based truth of the renderer must match.
  {
    std::vector<double> num(40, 0), den(40, 0);
    for (std::size_t i = 0; i < f.particles(); ++i) {
      if (std::abs(f.position[3 * i + 1] - level) > 1e-9) continue;
      const int b = std::clamp(int(std::floor((f.position[3 * i + 2] + kRi) / (0.5 * kD) / 1.0)), 0, 39);
      den[b] += 1;
      num[b] += f.species[i] == 1;
    }
    std::vector<double> xs, ys, ws;
    for (int b = 0; b < 40; ++b)
      if (den[b] > 0) {
        xs.push_back(-kRi + (b + 0.5) * 0.5 * kD);
        ys.push_back(num[b] / den[b]);
        ws.push_back(den[b]);
      }
    const core::PeakFitResult fit = core::FitPeaks(xs, ys, core::PeakFitOptions{}, ws);
    ASSERT_TRUE(fit.converged);
    std::printf("top view: bead-level band centre %.3f mm, pixel-level truth %.3f mm (drawn from %.3f mm)\n",
                1e3 * fit.peaks[0].center, 1e3 * t.center_m, 1e3 * zc);
    EXPECT_NEAR(t.center_m, fit.peaks[0].center, 0.1 * kD);
  }
  // The rim: the outer silhouette of the pinhole camera.
  const double hc = o.ResolvedCameraHeight(), ro = kRi + 0.002;
  EXPECT_NEAR(t.rim_r_px, o.MakeIntrinsics().fx * ro / std::sqrt(hc * hc - ro * ro), 1e-9);
  const calibration::Outline out = calibration::FindOutline(img, {});
  EXPECT_NEAR(out.circle.r, t.rim_r_px, 0.5);
  EXPECT_NEAR(out.circle.cx, t.rim_cx, 0.3);
  EXPECT_NEAR(out.circle.cy, t.rim_cy, 0.3);
  // tumbler band's code: centre in m within 0.1 d of the truth.
  imaging::BandOptions bo;
  bo.top_view.diameter = t.rim_diameter_m;
  const imaging::BandResult b = imaging::MeasureBand(img, bo);
  ASSERT_TRUE(b.peak.ok) << b.peak.message;
  std::printf("top view: band centre truth %.3f mm (%.2f px), measured %.3f mm (%.2f px)\n", 1e3 * t.center_m,
              t.center_px, 1e3 * b.center_m, b.peak.center);
  EXPECT_NEAR(b.center_m, t.center_m, 0.1 * kD);
  EXPECT_NEAR(b.peak.center, t.center_px, 2.0);
}

TEST(Section, CutDisksHaveTheChordRadiusAndArea) {
  Frame f;
  const double s = 0.6e-3;  // centre 0.6 mm off the plane
  testing::AddParticle(&f, {0.001 + s, -0.01, 0.004}, kD, 1);
  testing::AddParticle(&f, {0.001 + 1.2 * kD, -0.01, -0.004}, kD, 0);  // not cut
  const auto disks = sim::CutDisks(f.view(), 0.001, 0.0, true);
  ASSERT_EQ(disks.size(), 1u);
  EXPECT_NEAR(disks[0].radius, std::sqrt(0.25 * kD * kD - s * s), 1e-15);
  SectionRenderOptions o;
  o.inner_radius = kRi;
  o.plane_x = 0.001;
  o.px_per_m = 8000;  // 8 px/mm
  const SectionRender r = RenderSection(f, o);
  std::int64_t light = 0;
  for (std::uint8_t v : r.labels.data) light += v == 3;
  const double area_px = std::numbers::pi * disks[0].radius * disks[0].radius * o.px_per_m * o.px_per_m;
  EXPECT_NEAR(light / area_px, 1.0, 0.06);  // pixel centres inside the disk (~128 px)
  // The anti-aliased image: summed coverage (from the green channel between gelatin and light).
  const Palette pal;
  double cover = 0;
  for (int y = 0; y < r.image.height; ++y)
    for (int x = 0; x < r.image.width; ++x) {
      const double a = (r.image.row(y)[3 * x + 1] - pal.gelatin[1]) / (pal.light[1] - pal.gelatin[1]);
      if (a > 0.002 && r.labels.row(y)[x] != 0) cover += a;
    }
  EXPECT_NEAR(cover / area_px, 1.0, 0.01);
  EXPECT_EQ(r.truth.disks_light, 1);
  // Centre pixel of the disk and of the circle, and a corner.
  const int u = int(std::lround(r.truth.cx + 0.004 * o.px_per_m)), v = int(std::lround(r.truth.cy + 0.01 * o.px_per_m));
  EXPECT_EQ(r.labels.row(v)[u], 3);
  EXPECT_EQ(r.labels.row(int(r.truth.cy))[int(r.truth.cx)], 1);
  EXPECT_EQ(r.labels.row(0)[0], 0);
  EXPECT_NEAR(r.truth.r_inner_px, std::sqrt(kRi * kRi - 1e-6) * o.px_per_m, 1e-9);
}

TEST(Section, SegmenterRecoversTheLabelMask) {
  Frame f;
  testing::PlanarBed(&f, kRi, kD, 0.0, -0.3 * kRi, -0.009, -0.003);
  SectionRenderOptions o;
  o.inner_radius = kRi;
  o.thickness = 0.002;
  const SectionRender r = RenderSection(f, o);
  Dump(r.image, "section");
  imaging::SectionOptions so;
  so.diameter = 2 * kRi;
  const imaging::SectionResult s = imaging::SegmentSection(r.image, so);
  auto iou = [&](int label) {
    std::int64_t inter = 0, uni = 0;
    for (std::size_t i = 0; i < r.labels.data.size(); ++i) {
      const bool a = r.labels.data[i] == label, b = s.labels.data[i] == label;
      inter += a && b;
      uni += a || b;
    }
    return double(inter) / uni;
  };
  std::printf("section: IoU light %.3f dark %.3f gelatin %.3f\n", iou(3), iou(2), iou(1));
  EXPECT_GE(iou(3), 0.9);
  EXPECT_GE(iou(2), 0.9);
  EXPECT_NEAR(s.circle.r, r.truth.r_inner_px, 2.0);
}

// The section-band table: one schema for the photos and the simulation (core/section_band.h).
// The same planar bed (band between z = -9 and -3 mm, level -0.3 Ri) cut by the simulation and
// rendered, then segmented by the imaging code: the same columns, units and types, in the same
// order, before either side's extras, and the same band in metres (the render is the truth).
TEST(Section, PhotoAndSimulationWriteOneSchemaInMetres) {
  Frame f;
  testing::PlanarBed(&f, kRi, kD, 0.0, -0.3 * kRi, -0.009, -0.003);
  SectionRenderOptions o;
  o.inner_radius = kRi;
  o.thickness = 0.002;
  const SectionRender r = RenderSection(f, o);
  imaging::SectionOptions so;
  so.diameter = 2 * kRi;
  const ObservationTable photo = imaging::MakeSectionBandTable(imaging::SegmentSection(r.image, so), 0.0);
  sim::SectionCutOptions co;
  co.tumbler = Tumbler::Sphere(2 * kRi).geometry();
  const ObservationTable cut = sim::CutSection(f.view(), co).ToTable();
  const std::vector<std::pair<const char*, const char*>> schema = {
      {"plane_x", "m"}, {"depth", "m"}, {"y", "m"},           {"left", "m"},
      {"right", "m"},   {"level", "1"}, {"left_at_wall", ""}, {"right_at_wall", ""}};
  for (const ObservationTable* t : {&photo, &cut}) {
    ASSERT_GE(t->columns.size(), schema.size());
    for (std::size_t i = 0; i < schema.size(); ++i) {
      EXPECT_EQ(t->columns[i].name, schema[i].first) << t->attributes.at("source");
      EXPECT_EQ(t->columns[i].unit, schema[i].second) << t->columns[i].name;
      EXPECT_EQ(t->columns[i].type, photo.columns[i].type) << t->columns[i].name;
      EXPECT_EQ(t->columns[i].type, cut.columns[i].type) << t->columns[i].name;
    }
  }
  EXPECT_NE(photo.Find("y_px"), nullptr);
  EXPECT_EQ(cut.Find("y_px"), nullptr);
  ASSERT_GT(photo.rows(), 10u);
  ASSERT_GT(cut.rows(), 10u);
  // Medians of the two sides' rows: the same band in m, and y + depth = the surface height.
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  for (const char* c : {"left", "right"}) EXPECT_NEAR(median(photo.Real(c)), median(cut.Real(c)), 0.5 * kD) << c;
  auto surface = [](const ObservationTable& t) {
    std::vector<double> s;
    for (std::size_t i = 0; i < t.rows(); ++i) s.push_back(t.Real("y")[i] + t.Real("depth")[i]);
    return s;
  };
  EXPECT_NEAR(median(surface(photo)), median(surface(cut)), 0.5 * kD);
  EXPECT_NEAR(median(surface(cut)), -0.3 * kRi + 0.5 * kD, 0.5 * kD);  // the top beads' upper edge
}

TEST(Video, LosslessMkvRoundTripAndNothingHalfWritten) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "render_video";
  fs::create_directories(dir);
  Frame f;
  WallLayer(&f, kRi, kD, 0.012, 0.7, 0.001, 0.05);
  const WallRenderer r(WallOptions(true, 160, 120));
  const calibration::Raster img = r.Render(f, 0);
  const std::string target = (dir / "v.mkv").string();
  fs::remove(target);
  {
    VideoOutput v(target, 30.0, 160, 120);
    v.Write(img);
    EXPECT_FALSE(fs::exists(target));  // not before Commit
  }
  EXPECT_FALSE(fs::exists(target));
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  VideoOutput v(target, 30.0, 160, 120);
  for (int k = 0; k < 3; ++k) v.Write(img);
  v.Commit();
  EXPECT_EQ(v.codec(), "FFV1");
  imaging::VideoSource src(target);
  imaging::VideoFrame fr;
  int n = 0;
  while (src.Next(&fr)) {
    ASSERT_EQ(fr.image.width, 160);
    int diff = 0;
    for (int y = 0; y < 120; ++y)
      for (int x = 0; x < 3 * 160; ++x)
        diff = std::max(diff, std::abs(int(fr.image.data[y * fr.image.stride + x]) - img.row(y)[x]));
    EXPECT_EQ(diff, 0) << "frame " << n;
    ++n;
  }
  EXPECT_EQ(n, 3);
  EXPECT_THROW(VideoOutput((dir / "v.xyz").string(), 30, 160, 120), InputError);
}

}  // namespace
}  // namespace tumbler::render
