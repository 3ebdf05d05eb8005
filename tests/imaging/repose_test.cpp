// The free-surface angle from end-on photos (imaging/repose.h), on images drawn here with known
// truth: a bed that fills a circle below a tilted line, anti-aliased, with bumps of bead size on
// its surface and sensor noise; and the hard cases (empty frame, uniform frame, a bed cut by the
// image border, too few columns) as flagged results.
#include "tumbler/imaging/repose.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "tumbler/core/error.h"

namespace tumbler::imaging {
namespace {

constexpr double kPi = std::numbers::pi;

struct Scene {
  int width = 400, height = 400;
  double cx = 199.5, cy = 199.5, radius = 180;  // the tumbler, px
  double angle_deg = 30;                        // the bed rises to the right
  double level_px = 40;                         // the surface line passes this far below the centre
  double bump_px = 0;                           // bead-sized bumps on the surface (amplitude)
  double noise = 0;                             // grey-level noise sigma
};

calibration::Raster Draw(const Scene& s) {
  calibration::Raster r;
  r.width = s.width, r.height = s.height, r.channels = 1;
  r.data.assign(static_cast<std::size_t>(s.width) * s.height, 235);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, s.noise);
  const double t = std::tan(s.angle_deg * kPi / 180);
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      // surface y_img = cy + level - t (x - cx) (+ bumps): the bed lies below (larger y)
      const double surface = s.cy + s.level_px - t * (x - s.cx) + s.bump_px * std::sin(2 * kPi * x / 9.0);
      const double below = std::clamp(0.5 + (y - surface) * std::cos(std::atan(t)), 0.0, 1.0);
      const double inside = std::clamp(0.5 + s.radius - std::hypot(x - s.cx, y - s.cy), 0.0, 1.0);
      const double a = below * inside;
      double g = 235 * (1 - a) + 40 * a + (s.noise > 0 ? noise(rng) : 0.0);
      r.data[static_cast<std::size_t>(y) * s.width + x] = static_cast<std::uint8_t>(std::clamp(g, 0.0, 255.0));
    }
  return r;
}

double Deg(double rad) { return rad * 180 / kPi; }

TEST(Repose, MeasuresTheAngleOfACleanBed) {
  for (double angle : {10.0, 23.0, 30.0, 41.0}) {
    Scene s;
    s.angle_deg = angle;
    const ReposeMeasurement m = MeasureRepose(Draw(s));
    ASSERT_TRUE(m.ok) << m.note;
    EXPECT_NEAR(Deg(m.angle), angle, 0.05) << angle;
    EXPECT_LT(Deg(m.angle_se), 0.05);
    EXPECT_GT(m.columns, 100);
  }
}

TEST(Repose, ABumpySurfaceAndNoiseStayWithinTheirStatedError) {
  Scene s;
  s.angle_deg = 27;
  s.bump_px = 3;  // beads of ~9 px along the surface
  s.noise = 6;
  const ReposeMeasurement m = MeasureRepose(Draw(s));
  ASSERT_TRUE(m.ok) << m.note;
  EXPECT_NEAR(Deg(m.angle), 27, 3 * Deg(m.angle_se) + 0.05);
  EXPECT_GT(Deg(m.angle_se), 0.02);  // the bumps are not independent noise: the error says so
  EXPECT_LT(Deg(m.angle_se), 1.0);
  EXPECT_GT(m.rms_px, 1.0);
}

TEST(Repose, TheRisingSideSetsTheSign) {
  Scene s;
  s.angle_deg = 25;
  ReposeOptions o;
  o.rises = RisingSide::kLeft;
  const ReposeMeasurement m = MeasureRepose(Draw(s), o);
  ASSERT_TRUE(m.ok);
  EXPECT_NEAR(Deg(m.angle), -25, 0.05);
}

TEST(Repose, HardCasesAreFlaggedNotThrown) {
  Scene s;
  calibration::Raster empty;
  EXPECT_FALSE(MeasureRepose(empty).ok);
  calibration::Raster uniform = Draw(s);
  std::fill(uniform.data.begin(), uniform.data.end(), 128);
  const ReposeMeasurement u = MeasureRepose(uniform);
  EXPECT_FALSE(u.ok);
  EXPECT_NE(u.note.find("uniform"), std::string::npos);
  EXPECT_TRUE(std::isnan(u.angle));

  Scene edge;  // the tumbler larger than the image: the bed runs off the left border
  edge.cx = 120;
  const ReposeMeasurement e = MeasureRepose(Draw(edge));
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.note.find("border"), std::string::npos) << e.note;

  Scene speck;  // a bed of a few pixels
  speck.radius = 6;
  speck.level_px = 0;
  const ReposeMeasurement k = MeasureRepose(Draw(speck));
  EXPECT_FALSE(k.ok);
  EXPECT_FALSE(k.note.empty());
}

TEST(Repose, UndistortsWithTheCalibration) {
  // The straight bed photographed through a barrel-distorting lens: each recorded pixel shows the
  // scene at its undistorted position (cv::undistortPoints of the pixel grid).
  Scene s;
  s.angle_deg = 28;
  s.level_px = 70;
  const calibration::Raster straight = Draw(s);
  calibration::Intrinsics k;
  k.width = s.width, k.height = s.height;
  k.fx = k.fy = 250, k.cx = 199.5, k.cy = 199.5;
  k.distortion = {-0.25, 0, 0, 0, 0};
  std::vector<cv::Point2f> pixels, ideal;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) pixels.emplace_back(x, y);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  cv::undistortPoints(pixels, ideal, K, cv::Mat(1, 5, CV_64F, k.distortion.data()), cv::noArray(), K);
  calibration::Raster recorded = straight;
  for (std::size_t i = 0; i < ideal.size(); ++i) {
    const int u = static_cast<int>(std::lround(ideal[i].x)), v = static_cast<int>(std::lround(ideal[i].y));
    recorded.data[i] = u >= 0 && v >= 0 && u < s.width && v < s.height ? straight.data[v * s.width + u] : 235;
  }
  const ReposeMeasurement bent = MeasureRepose(recorded);
  ReposeOptions o;
  o.intrinsics = k;
  const ReposeMeasurement m = MeasureRepose(recorded, o);
  ASSERT_TRUE(m.ok && bent.ok) << m.note << bent.note;
  // The recorded surface is bent (0.79 px rms about a line, 0.27 px undistorted); radial distortion
  // bends a line symmetrically about its closest point to the centre, so the fitted slope barely moves.
  EXPECT_GT(bent.rms_px, 2 * m.rms_px);
  EXPECT_NEAR(m.angle * 180 / kPi, 28, 0.3);
  k.width = 640;
  o.intrinsics = k;
  EXPECT_THROW(MeasureRepose(recorded, o), InputError);  // the calibration is for another image size
}

TEST(Repose, RefusesInvalidOptions) {
  ReposeOptions o;
  o.chord_fraction = 1.5;
  EXPECT_THROW(MeasureRepose(Draw(Scene{}), o), InputError);
}

}  // namespace
}  // namespace tumbler::imaging
