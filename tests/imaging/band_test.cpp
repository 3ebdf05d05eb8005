// Band centre on synthetic top views with known truth (tests/imaging/synthetic_images.h).
#include "tumbler/imaging/band.h"

#include <gtest/gtest.h>

#include "imaging/synthetic_images.h"
#include "tumbler/core/error.h"

namespace tumbler::imaging {
namespace {

using testing::RenderTopView;
using testing::TopViewScene;

using testing::ToRaster;
BandResult Measure(TopViewScene& s, BandOptions o = {}) {
  const cv::Mat img = RenderTopView(s);
  return MeasureBand(ToRaster(img), o, nullptr, "synthetic");
}

// Clean image: centre within 0.1 bead diameter (the goal), width within 10 %, and the
// metre scale from the rim (D = 0.14 m over 2 * 290 px).
TEST(Band, CleanImageCentreWithinATenthOfABead) {
  TopViewScene s;
  const BandResult r = Measure(s);
  ASSERT_TRUE(r.peak.ok) << r.peak.message;
  const double d = 2 * s.bead_r;
  EXPECT_NEAR(r.peak.center, s.band_center, 0.1 * d) << r.BriefReport();
  EXPECT_NEAR(r.peak.sigma, s.band_sigma, 0.1 * s.band_sigma);
  EXPECT_GT(r.peak.center_err, 0);
  EXPECT_LT(r.peak.center_err, 0.1 * d);
  ASSERT_TRUE(r.rim_found);
  EXPECT_NEAR(r.rim.r, s.rim_r, 1.0);
  EXPECT_NEAR(r.rim.cx, s.cx, 0.5);
  EXPECT_NEAR(r.metres_per_px, 0.14 / (2 * s.rim_r), 0.14 / (2 * s.rim_r) * 0.005);
  EXPECT_NEAR(r.center_m, (s.band_center - s.cx) * 0.14 / (2 * s.rim_r), 0.1 * d * r.metres_per_px);
}

// The band's true centre must be recovered, not the image centre: several positions, both axes.
TEST(Band, FollowsTheBandAlongEitherAxis) {
  for (bool axis_x : {true, false})
    for (double c : {200.0, 320.0, 420.0}) {
      TopViewScene s;
      s.axis_x = axis_x;
      s.band_center = c;
      s.seed = static_cast<unsigned>(c);
      BandOptions o;
      o.axis = axis_x ? calibration::ImageAxis::kX : calibration::ImageAxis::kY;
      const BandResult r = Measure(s, o);
      ASSERT_TRUE(r.peak.ok) << r.peak.message;
      EXPECT_NEAR(r.peak.center, c, 0.1 * 2 * s.bead_r) << "axis_x " << axis_x;
    }
}

// Uneven illumination: brightness 0.7..1.3 across the tumbler plus 15 % vignetting. Hard case:
// measured bias ~3 px (0.4 d) with the quadratic illumination model; tolerance half a bead.
TEST(Band, UnevenIllumination) {
  TopViewScene s;
  s.gradient = 0.3;  // brightness 0.7 .. 1.3 across the tumbler
  s.vignetting = 0.15;
  s.band_center = 420;
  const BandResult r = Measure(s);
  ASSERT_TRUE(r.peak.ok) << r.peak.message;
  EXPECT_NEAR(r.peak.center, s.band_center, 0.5 * 2 * s.bead_r) << r.BriefReport();
  EXPECT_NEAR(r.peak.sigma, s.band_sigma, 0.2 * s.band_sigma);
}

// The band on the bright side of a strong lighting gradient: the light beads' highlights
// saturate there. The centre must stay within the clean-image goal (0.1 bead diameter): the
// illumination is divided out of the plain grey level (Lab L* has an offset that division does
// not cancel) and saturated highlight specks count as light bead, not as glare.
TEST(Band, UnevenIlluminationAsGoodAsClean) {
  for (double centre : {380.0, 420.0, 450.0}) {
    TopViewScene s;
    s.gradient = 0.3;
    s.vignetting = 0.15;
    s.band_center = centre;
    s.seed = 11;
    const BandResult r = Measure(s);
    ASSERT_TRUE(r.peak.ok) << r.peak.message;
    EXPECT_NEAR(r.peak.center, s.band_center, 0.1 * 2 * s.bead_r) << centre << ": " << r.BriefReport();
  }
}

// A saturated glare spot on dark beads beside the band must not become a second band.
TEST(Band, GlareSpotIsClipped) {
  TopViewScene s;
  s.glare_amp = 500;
  s.glare_sigma = 18;
  s.glare_x = 400;
  s.glare_y = 300;
  const BandResult r = Measure(s);
  ASSERT_TRUE(r.peak.ok) << r.peak.message;
  EXPECT_GT(r.glare_pixels, 500);
  EXPECT_NEAR(r.peak.center, s.band_center, 0.15 * 2 * s.bead_r) << r.BriefReport();
  // Without clipping (saturation level above 255) the glare biases the fit.
  BandOptions o;
  o.saturation_level = 256;
  TopViewScene s2 = s;
  const BandResult r2 = Measure(s2, o);
  EXPECT_GT(std::abs(r2.peak.center - s.band_center) + std::abs(r2.peak.sigma - s.band_sigma),
            std::abs(r.peak.center - s.band_center) + std::abs(r.peak.sigma - s.band_sigma));
}

// Band touching the rim: the free surface ends inside the Gaussian; the fit of the truncated
// profile still finds the centre (to a bead diameter: half the band is missing).
TEST(Band, BandTouchingTheRim) {
  TopViewScene s;
  s.band_center = s.cx - s.surface_axial * s.rim_r + 25;  // 25 px inside the surface's end
  const BandResult r = Measure(s);
  ASSERT_TRUE(r.peak.ok) << r.peak.message;
  EXPECT_NEAR(r.peak.center, s.band_center, 2 * s.bead_r) << r.BriefReport();
}

// Very few light beads (peak probability 15 %): still found, with a larger error bar.
TEST(Band, VeryFewLightBeads) {
  TopViewScene s;
  s.band_peak = 0.15;
  s.random_assignment = true;
  const BandResult r = Measure(s);
  ASSERT_TRUE(r.peak.ok) << r.peak.message;
  EXPECT_LT(s.light_beads, 400);
  EXPECT_NEAR(r.peak.center, s.band_center, std::max(0.3 * 2 * s.bead_r, 3 * r.peak.center_err));
}

TEST(Band, GivenRoiWithoutRim) {
  TopViewScene s;
  const cv::Mat img = RenderTopView(s);
  cv::Mat crop = img(cv::Rect(120, 240, 400, 160)).clone();  // no rim in the picture
  BandOptions o;
  o.roi_width = crop.cols;
  o.roi_height = crop.rows;
  const BandResult r = MeasureBand(ToRaster(crop), o);
  ASSERT_TRUE(r.peak.ok) << r.peak.message;
  EXPECT_FALSE(r.has_scale);
  EXPECT_NEAR(r.peak.center + 120, s.band_center, 0.15 * 2 * s.bead_r);
}

TEST(Band, NoTumblerIsAClearError) {
  cv::Mat img(480, 640, CV_8UC3);
  cv::randu(img, 0, 255);
  try {
    MeasureBand(ToRaster(img), BandOptions{}, nullptr, "noise.png");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("noise.png: no tumbler outline found"), std::string::npos) << e.what();
  }
  cv::Mat flat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90));
  EXPECT_THROW(MeasureBand(ToRaster(flat), BandOptions{}), InputError);
}

TEST(Band, NoLightBeadsIsReportedNotThrown) {
  TopViewScene s;
  s.band_peak = 0;
  const BandResult r = Measure(s);
  EXPECT_FALSE(r.peak.ok);
}

// A band whose centre lies beyond the end of the free surface (40 px outside it): only its tail
// is seen, the profile has no peak, and the fit's centre would be an extrapolation past the end
// of the data (as for a band dispersed over many rotations, where the fit puts a wide Gaussian at
// the edge). No band position is given: ok = false, with a message that says why.
TEST(Band, CentreBeyondTheProfileIsFlaggedNotPlacedAtTheEdge) {
  TopViewScene s;
  s.band_center = s.cx - s.surface_axial * s.rim_r - 40;
  const BandResult r = Measure(s);
  EXPECT_FALSE(r.peak.ok) << r.BriefReport();
  EXPECT_NE(r.peak.message.find("lies outside the measured profile"), std::string::npos) << r.peak.message;
}

TEST(Band, RotationsFromFileNames) {
  double r = -1;
  EXPECT_TRUE(RotationsFromFileName("/x/rot_004.png", &r));
  EXPECT_EQ(r, 4);
  EXPECT_TRUE(RotationsFromFileName("run2_band25.jpg", &r));
  EXPECT_EQ(r, 25);
  EXPECT_FALSE(RotationsFromFileName("band.png", &r));
}

}  // namespace
}  // namespace tumbler::imaging
