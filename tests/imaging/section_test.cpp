// Cross-section segmentation on synthetic gelatin sections with a known label mask and known
// band edges (tests/imaging/synthetic_images.h).
#include "tumbler/imaging/section.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "imaging/synthetic_images.h"
#include "tumbler/core/error.h"

namespace tumbler::imaging {
namespace {

using testing::RenderSection;
using testing::SectionScene;

using testing::LabelIoU;
using testing::ToRaster;
struct EdgeError {
  double mean_abs = 0;
  int rows = 0;
};
// Mean |measured - true| band edge over the rows reported at least 2 bead diameters below the
// surface and away from the shell.
EdgeError BandEdgeError(const SectionResult& r, const SectionScene& s) {
  EdgeError e;
  double sum = 0;
  for (const auto& b : r.band) {
    if (b.y < s.surface_y + 4 * s.bead_r || b.left_at_wall || b.right_at_wall) continue;
    sum += std::abs(b.left - s.Left(b.y)) + std::abs(b.right - s.Right(b.y));
    e.rows += 1;
  }
  e.mean_abs = e.rows ? sum / (2 * e.rows) : 1e9;
  return e;
}

TEST(Section, CleanSectionIoUAndBandEdges) {
  SectionScene s;
  const testing::SectionImage img = RenderSection(s);
  const SectionResult r = SegmentSection(ToRaster(img.image), SectionOptions{}, "synthetic");
  EXPECT_NEAR(r.circle.cx, s.cx, 1.0);
  EXPECT_NEAR(r.circle.cy, s.cy, 1.0);
  EXPECT_NEAR(r.circle.r, s.r + 3, 1.5);  // the outer edge of the 3-px shell
  EXPECT_GE(LabelIoU(r.labels, img.labels, 3), 0.9);
  EXPECT_GE(LabelIoU(r.labels, img.labels, 2), 0.9);
  EXPECT_GE(LabelIoU(r.labels, img.labels, 1), 0.85);
  ASSERT_TRUE(r.surface_found);
  EXPECT_NEAR(r.surface_y, s.surface_y, 2 * s.bead_r);
  const EdgeError e = BandEdgeError(r, s);
  EXPECT_GT(e.rows, 20);
  EXPECT_LT(e.mean_abs, s.bead_r) << r.BriefReport();  // within a bead radius on average
  const double fr_light = double(cv::countNonZero(img.labels == 3)) / cv::countNonZero(img.labels > 0);
  EXPECT_NEAR(r.fraction_light, fr_light, 0.1 * fr_light);
}

TEST(Section, DeformationVsDepthAsObservations) {
  SectionScene s;
  const testing::SectionImage img = RenderSection(s);
  const SectionResult r = SegmentSection(ToRaster(img.image), SectionOptions{}, "synthetic");
  const ObservationTable t = MakeSectionBandTable(r, 0.01);
  std::string why;
  ASSERT_TRUE(t.IsValid(&why)) << why;
  ASSERT_GT(t.rows(), 20u);
  const double scale = 0.14 / (2 * s.r);
  const auto& depth = t.Real("depth");
  const auto& left = t.Real("left");
  const auto& y_px = t.Real("y_px");
  // Every row against the truth in metres; depth below the measured surface.
  double worst = 0;
  for (size_t i = 0; i < t.rows(); ++i) {
    const double y = y_px[i];
    EXPECT_NEAR(depth[i], (y - r.surface_y) * r.metres_per_px, 1e-12);
    if (y < s.surface_y + 4 * s.bead_r || t.Integer("left_at_wall")[i]) continue;
    worst = std::max(worst, std::abs(left[i] - (s.Left(y) - s.cx) * scale));
  }
  EXPECT_LT(worst, 3 * s.bead_r * scale);
  EXPECT_EQ(t.Real("plane_x")[0], 0.01);
}

TEST(Section, UnevenIllumination) {
  SectionScene s;
  s.gradient = 0.25;
  const testing::SectionImage img = RenderSection(s);
  const SectionResult r = SegmentSection(ToRaster(img.image), SectionOptions{}, "synthetic");
  EXPECT_GE(LabelIoU(r.labels, img.labels, 3), 0.85);
  EXPECT_GE(LabelIoU(r.labels, img.labels, 2), 0.85);
  EXPECT_LT(BandEdgeError(r, s).mean_abs, 2 * s.bead_r);
}

TEST(Section, BandTouchingTheWall) {
  SectionScene s;
  s.band_left = -s.r;  // the band reaches the shell on the left
  s.band_right = -150;
  const testing::SectionImage img = RenderSection(s);
  const SectionResult r = SegmentSection(ToRaster(img.image), SectionOptions{}, "synthetic");
  EXPECT_GE(LabelIoU(r.labels, img.labels, 3), 0.9);
  // Rows are reported only where both edges are inside; the right edges still match.
  int at_wall = 0;
  for (const auto& b : r.band) {
    at_wall += b.left_at_wall;
    if (b.y > s.surface_y + 4 * s.bead_r) {
      EXPECT_NEAR(b.right, s.Right(b.y), 3 * s.bead_r) << b.y;
    }
  }
  EXPECT_GT(at_wall, static_cast<int>(r.band.size()) / 2);  // the left edge is the wall
}

TEST(Section, LabelsWrittenAtomicallyAndReadBack) {
  SectionScene s;
  const testing::SectionImage img = RenderSection(s);
  const SectionResult r = SegmentSection(ToRaster(img.image), SectionOptions{}, "synthetic");
  const std::filesystem::path p = std::filesystem::path(TUMBLER_TEST_TMP) / "labels_rt.png";
  WriteLabels(r, p);
  const cv::Mat back = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_8U);
  ASSERT_EQ(back.cols, s.width);
  EXPECT_EQ(back.at<std::uint8_t>(0, 0), 0);
  EXPECT_EQ(back.at<std::uint8_t>(cvRound(s.cy - 0.5 * s.r), cvRound(s.cx)), 1);  // gelatin above the bed
  EXPECT_EQ(cv::countNonZero(back !=
                             cv::Mat(back.rows, back.cols, CV_8U,
                                     r.labels.data.data() ? const_cast<std::uint8_t*>(r.labels.data.data()) : nullptr)),
            0);
}

TEST(Section, NoTumblerIsAClearError) {
  cv::Mat img(480, 640, CV_8UC3);
  cv::randu(img, 0, 255);
  try {
    SegmentSection(ToRaster(img), SectionOptions{}, "empty.jpg");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.jpg: no tumbler outline found"), std::string::npos);
  }
}

TEST(Section, ReducedWorkResolutionKeepsIoU) {
  SectionScene s;
  s.width = 1600;
  s.height = 1280;
  s.cx = 800;
  s.cy = 640;
  s.r = 580;
  s.surface_y = 840;
  s.bead_r = 18;
  s.band_left *= 2;
  s.band_right *= 2;
  s.drift *= 2;
  const testing::SectionImage img = RenderSection(s);
  SectionOptions o;
  o.max_work_side_px = 800;
  const SectionResult r = SegmentSection(ToRaster(img.image), o, "synthetic");
  EXPECT_GE(LabelIoU(r.labels, img.labels, 3), 0.88);
  EXPECT_GE(LabelIoU(r.labels, img.labels, 2), 0.88);
  EXPECT_LT(BandEdgeError(r, s).mean_abs, s.bead_r);
}

}  // namespace
}  // namespace tumbler::imaging

namespace tumbler::imaging {
namespace {

// Beads as small against the cut circle as 1-mm beads in a 14-cm tumbler (bead radius / circle
// radius 0.007): the lightness smoothing must follow the bead size measured in the photo, not
// the circle's (a blur of 0.006 r spans a whole bead here and darkens the light beads' rims);
// under uneven light too.
TEST(Section, SmallBeadsAgainstTheCircleKeepIoU) {
  for (double gradient : {0.25}) {
    SectionScene s;
    s.width = 2100;
    s.height = 2100;
    s.cx = 1050;
    s.cy = 1050;
    s.r = 1000;
    s.surface_y = 1050 + 0.35 * 1000;
    s.bead_r = 7;
    s.band_left = -0.6 * 1000;
    s.band_right = -0.25 * 1000;
    s.drift = 0.06 * 1000;
    s.gradient = gradient;
    const testing::SectionImage img = RenderSection(s);
    const SectionResult r = SegmentSection(ToRaster(img.image), SectionOptions{}, "synthetic");
    EXPECT_GE(LabelIoU(r.labels, img.labels, 3), 0.9) << gradient;
    EXPECT_GE(LabelIoU(r.labels, img.labels, 2), 0.9) << gradient;
    EXPECT_GE(LabelIoU(r.labels, img.labels, 1), 0.9) << gradient;
    EXPECT_NEAR(r.bead_radius_px, s.bead_r, 0.3 * s.bead_r) << gradient;
    EXPECT_LT(BandEdgeError(r, s).mean_abs, 2 * s.bead_r) << gradient;
  }
}

}  // namespace
}  // namespace tumbler::imaging
