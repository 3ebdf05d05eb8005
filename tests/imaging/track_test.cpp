// The tracer tracker on synthetic wall frames with a known tracer centre (synthetic_wall_video.h).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "imaging/synthetic_wall_video.h"
#include "tumbler/core/error.h"
#include "tumbler/imaging/tracker.h"

namespace tumbler::imaging {
namespace {

using tumbler::testing::Glare;
using tumbler::testing::RenderWallFrame;
using tumbler::testing::SyntheticTracer;
using tumbler::testing::SyntheticWallOptions;

BgrView View(const cv::Mat& m) { return {m.cols, m.rows, m.step[0], m.data}; }

// Tracer colour in RGB (the renderer takes BGR).
const std::array<double, 3> kRed{210, 50, 40};
SyntheticTracer Red(double x, double y, double r = 7.0) {
  SyntheticTracer t;
  t.x = x;
  t.y = y;
  t.radius = r;
  t.bgr = cv::Vec3d(kRed[2], kRed[1], kRed[0]);
  return t;
}

TrackerOptions Known(LocalizeMethod m = LocalizeMethod::kGaussian) {
  TrackerOptions o;
  o.tracer_colors = {kRed};
  o.localize.method = m;
  o.localize.half_window = 0;  // from the blob size
  return o;
}

std::vector<Detection> DetectOne(const SyntheticWallOptions& so, const std::vector<SyntheticTracer>& t,
                                 const TrackerOptions& o, int frame = 3) {
  std::mt19937 rng(5);
  const cv::Mat img = RenderWallFrame(so, frame, t, &rng);
  Tracker tracker(o);
  return tracker.Detect(frame, View(img));
}

class TrackerMethods : public ::testing::TestWithParam<LocalizeMethod> {};

TEST_P(TrackerMethods, CleanFrameSubPixelPosition) {
  SyntheticWallOptions so;
  double worst = 0;
  for (double dx : {0.0, 0.17, 0.33, 0.5, 0.71, 0.9}) {
    const double x = 150 + dx, y = 100.4 - 0.6 * dx;
    const auto d = DetectOne(so, {Red(x, y)}, Known(GetParam()));
    ASSERT_EQ(d.size(), 1u) << dx;
    worst = std::max(worst, std::hypot(d[0].x - x, d[0].y - y));
  }
  EXPECT_LT(worst, 0.1) << ToString(GetParam());
}

INSTANTIATE_TEST_SUITE_P(All, TrackerMethods,
                         ::testing::Values(LocalizeMethod::kCentroid, LocalizeMethod::kGaussian,
                                           LocalizeMethod::kRadialSymmetry));

TEST(Tracker, UnevenIlluminationDoesNotChangeTheColourMatch) {
  SyntheticWallOptions so;
  so.illumination_ramp = 1.2;  // 0.4x at the left edge, 1.6x at the right (saturating)
  for (double x : {20.3, 160.6, 300.2}) {
    const auto d = DetectOne(so, {Red(x, 120.25)}, Known());
    ASSERT_EQ(d.size(), 1u) << x;
    EXPECT_NEAR(d[0].x, x, 0.2);
    EXPECT_NEAR(d[0].y, 120.25, 0.2);
  }
}

TEST(Tracker, TracerOnTheImageBorder) {
  SyntheticWallOptions so;
  const auto d = DetectOne(so, {Red(2.3, 80.6)}, Known());  // 2/3 of the disk visible
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].y, 80.6, 0.2);
  EXPECT_NEAR(d[0].x, 2.3, 1.0);
  const auto e = DetectOne(so, {Red(200.4, 236.5)}, Known());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].x, 200.4, 0.2);
  EXPECT_NEAR(e[0].y, 236.5, 1.0);
}

TEST(Tracker, GlareIsNotATracerAndDoesNotHideIt) {
  SyntheticWallOptions so;
  so.glare = {{60, 60, 6}, {250, 180, 9}};
  const auto d = DetectOne(so, {Red(150.4, 100.3)}, Known());
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].x, 150.4, 0.1);
  // A glint on the tracer itself (off centre): still one detection, within a pixel.
  so.glare = {{153, 98, 2}};
  const auto e = DetectOne(so, {Red(150.4, 100.3)}, Known());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].x, 150.4, 1.0);
  EXPECT_NEAR(e[0].y, 100.3, 1.0);
}

TEST(Tracker, MotionBlurAlongTheWall) {
  SyntheticWallOptions so;
  so.motion_blur = 6.0;  // px during the exposure; the truth is the exposure centre
  const auto d = DetectOne(so, {Red(150.4, 100.3)}, Known());
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].x, 150.4, 0.15);
  EXPECT_NEAR(d[0].y, 100.3, 0.3);
}

TEST(Tracker, NoiseAndBlur) {
  SyntheticWallOptions so;
  so.noise_sigma = 12;
  so.blur_sigma = 1.0;
  const auto d = DetectOne(so, {Red(150.4, 100.3)}, Known());
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].x, 150.4, 0.3);
  EXPECT_NEAR(d[0].y, 100.3, 0.3);
}

TEST(Tracker, NoTracerGivesNoDetections) {
  SyntheticWallOptions so;
  so.noise_sigma = 5;
  for (int f = 0; f < 5; ++f) EXPECT_TRUE(DetectOne(so, {}, Known(), f).empty());
}

TEST(Tracker, TwoTracerColouredBlobsAreBothReported) {
  SyntheticWallOptions so;
  const auto d = DetectOne(so, {Red(80.2, 60.7), Red(220.6, 170.1)}, Known());
  ASSERT_EQ(d.size(), 2u);
  const bool first_is_a = d[0].x < 150;
  const Detection& a = first_is_a ? d[0] : d[1];
  const Detection& b = first_is_a ? d[1] : d[0];
  EXPECT_NEAR(a.x, 80.2, 0.1);
  EXPECT_NEAR(b.y, 170.1, 0.1);
}

TEST(Tracker, RejectsBlobsTooSmallOrTooElongated) {
  SyntheticWallOptions so;
  TrackerOptions o = Known();
  o.min_radius = 5.0;
  EXPECT_TRUE(DetectOne(so, {Red(150.4, 100.3, 2.5)}, o).empty());  // a speck
  // A streak: three overlapping disks in a row = elongated blob (ratio > 3).
  o = Known();
  o.max_axis_ratio = 2.0;
  EXPECT_TRUE(DetectOne(so, {Red(140, 100, 4), Red(148, 100, 4), Red(156, 100, 4), Red(164, 100, 4)}, o).empty());
}

TEST(Tracker, FindsTheOddColouredBeadByItself) {
  SyntheticWallOptions so;
  so.noise_sigma = 4;
  so.illumination_ramp = 0.8;
  std::mt19937 rng(9);
  std::vector<cv::Mat> frames;
  std::vector<BgrView> views;
  for (int f = 0; f < 5; ++f) frames.push_back(RenderWallFrame(so, f, {Red(100 + 2 * f, 80.5)}, &rng));
  for (const auto& m : frames) views.push_back(View(m));
  TrackerOptions o;
  const auto colors = FindTracerColors(views, o);
  ASSERT_EQ(colors.size(), 1u);
  const auto* color = &colors[0];
  // Hue of the found colour matches the tracer's: red dominant, G ~ B well below.
  EXPECT_GT((*color)[0], 200);
  EXPECT_LT((*color)[1], 0.45 * (*color)[0]);
  EXPECT_LT((*color)[2], 0.45 * (*color)[0]);
  o.tracer_colors = {*color};
  Tracker t(o);
  const auto d = t.Detect(2, views[2]);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].x, 104, 0.2);
}

TEST(Tracker, NoOddColourMeansNoTracerNotAnError) {
  SyntheticWallOptions so;
  so.noise_sigma = 4;
  std::mt19937 rng(9);
  std::vector<cv::Mat> frames;
  std::vector<BgrView> views;
  for (int f = 0; f < 5; ++f) frames.push_back(RenderWallFrame(so, f, {}, &rng));
  for (const auto& m : frames) views.push_back(View(m));
  EXPECT_TRUE(FindTracerColors(views, TrackerOptions{}).empty());
}

TEST(Tracker, GreyTracerColourIsAnInputError) {
  TrackerOptions o;
  o.tracer_colors = {{120, 120, 124}};
  EXPECT_THROW(Tracker t(o), InputError);
  o.tracer_colors = {{300, 0, 0}};
  EXPECT_THROW(Tracker t(o), InputError);
}

}  // namespace
}  // namespace tumbler::imaging
