// Rim finding and the top-view mapping on synthetic top views with a known rim.
#include "tumbler/calibration/top_view.h"

#include <gtest/gtest.h>

#include "imaging/synthetic_images.h"
#include "tumbler/calibration/circle_fit.h"
#include "tumbler/core/error.h"

namespace tumbler::calibration {
namespace {

using tumbler::testing::ToRaster;

// A circle with points on it plus 40 % of the points on an inner concentric circle (the bed's
// edge): the robust fit returns the outer circle, the plain least-squares fit does not.
TEST(CircleFit, RobustToInnerEdgePoints) {
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 300; ++k) {
    const double t = 2 * M_PI * k / 300;
    pts.emplace_back(100 + 80 * std::cos(t), 50 + 80 * std::sin(t));
  }
  for (int k = 0; k < 200; ++k) {  // bed edge on one side only (biases a plain fit)
    const double t = M_PI * k / 200;
    pts.emplace_back(100 + 60 * std::cos(t), 50 + 60 * std::sin(t));
  }
  CircleFitOptions o;
  o.loss = RobustKind::kCauchy;
  const CircleFitResult r = FitCircle(pts, o);
  // Cauchy keeps a small pull from the far points (influence ~ scale^2 / 20 px): 0.2 px.
  EXPECT_NEAR(r.circle.cx, 100, 0.2);
  EXPECT_NEAR(r.circle.cy, 50, 0.2);
  EXPECT_NEAR(r.circle.r, 80, 0.2);
  EXPECT_EQ(r.num_inliers, 300);
  const Circle plain = FitCircleAlgebraic(pts);
  EXPECT_GT(std::abs(plain.r - 80) + std::abs(plain.cy - 50), 2.0);
}

TEST(CircleFit, EllipseRecovered) {
  std::vector<Eigen::Vector2d> pts;
  const double a = 90, b = 60, th = 0.4;
  for (int k = 0; k < 200; ++k) {
    const double t = 2 * M_PI * k / 200;
    const double u = a * std::cos(t), v = b * std::sin(t);
    pts.emplace_back(10 + u * std::cos(th) - v * std::sin(th), -5 + u * std::sin(th) + v * std::cos(th));
  }
  const CircleFitResult r = FitEllipse(pts, CircleFitOptions{});
  EXPECT_NEAR(r.ellipse.cx, 10, 1e-3);
  EXPECT_NEAR(r.ellipse.cy, -5, 1e-3);
  EXPECT_NEAR(r.ellipse.a, a, 1e-2);
  EXPECT_NEAR(r.ellipse.b, b, 1e-2);
  EXPECT_NEAR(r.ellipse.angle, th, 1e-4);
}

TEST(TopView, RimAndScaleFromSyntheticTopView) {
  testing::TopViewScene s;
  const cv::Mat img = testing::RenderTopView(s);
  const TopViewResult r = CalibrateTopView(ToRaster(img), TopViewOptions{});
  EXPECT_NEAR(r.view.rim.cx, s.cx, 0.3);
  EXPECT_NEAR(r.view.rim.cy, s.cy, 0.3);
  EXPECT_NEAR(r.view.rim.r, s.rim_r, 0.7);  // outer edge of the drawn rim
  EXPECT_NEAR(r.view.metres_per_px_axial, 0.14 / (2 * s.rim_r), 0.14 / (2 * s.rim_r) * 3e-3);
  // Pixel <-> surface round trip; the rim centre maps to (0, 0).
  const Eigen::Vector2d c = r.view.SurfaceFromPixel({r.view.rim.cx, r.view.rim.cy});
  EXPECT_NEAR(c.norm(), 0, 1e-12);
  const Eigen::Vector2d xz(0.01, -0.03);
  EXPECT_NEAR((r.view.SurfaceFromPixel(r.view.PixelFromSurface(xz)) - xz).norm(), 0, 1e-12);
  // z runs along image x (axis x): 100 px right of the centre is +100 * scale.
  EXPECT_NEAR(r.view.SurfaceFromPixel({r.view.rim.cx + 100, r.view.rim.cy}).y(), 100 * r.view.metres_per_px_axial,
              1e-12);
}

// With distortion: the image is warped by a known lens; the rim fitted in undistorted pixels is
// the circle again, and pixel -> surface -> pixel is consistent.
TEST(TopView, UndistortsWithIntrinsics) {
  testing::TopViewScene s;
  const cv::Mat ideal = testing::RenderTopView(s);
  Intrinsics k = Intrinsics::Ideal(s.width, s.height, 700);
  k.distortion = {-0.15, 0.05, 0, 0, 0};
  // Distorted image: for each distorted pixel, sample the ideal image at the undistorted one.
  cv::Mat mapx(ideal.size(), CV_32F), mapy(ideal.size(), CV_32F);
  for (int y = 0; y < ideal.rows; ++y)
    for (int x = 0; x < ideal.cols; ++x) {
      const Eigen::Vector2d u = UndistortPixel(k, Eigen::Vector2d(x, y));
      mapx.at<float>(y, x) = static_cast<float>(u.x());
      mapy.at<float>(y, x) = static_cast<float>(u.y());
    }
  cv::Mat distorted;
  cv::remap(ideal, distorted, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  const TopViewResult with = CalibrateTopView(ToRaster(distorted), TopViewOptions{}, &k);
  EXPECT_NEAR(with.view.rim.cx, s.cx, 0.5);
  EXPECT_NEAR(with.view.rim.r, s.rim_r, 1.0);
  const TopViewResult without = CalibrateTopView(ToRaster(distorted), TopViewOptions{});
  EXPECT_GT(std::abs(without.view.rim.r - s.rim_r), 3.0);  // barrel distortion shrinks the rim
  const Eigen::Vector2d xz(0.02, 0.04);
  EXPECT_NEAR((with.view.SurfaceFromPixel(with.view.PixelFromSurface(xz)) - xz).norm(), 0, 1e-9);
}

TEST(TopView, PerspectiveAndTiltCorrections) {
  Circle rim{100, 100, 50};
  TopViewOptions o;
  o.diameter = 0.1;
  o.camera_distance = 1.0;
  o.surface_height = -0.02;
  o.repose_angle = 23.0 * M_PI / 180;
  const TopView v = MakeTopView(rim, o);
  EXPECT_NEAR(v.metres_per_px_axial, 0.1 / 100 * 1.02, 1e-15);
  EXPECT_NEAR(v.metres_per_px_streamwise, 0.1 / 100 * 1.02 / std::cos(o.repose_angle), 1e-15);
}

TEST(TopView, NoTumblerIsAClearError) {
  cv::Mat img(400, 500, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::rectangle(img, cv::Rect(50, 60, 300, 200), cv::Scalar(200, 200, 200), cv::FILLED);  // not round
  try {
    CalibrateTopView(ToRaster(img), TopViewOptions{}, nullptr, "box.png");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("box.png: no tumbler outline found"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tumbler::calibration
