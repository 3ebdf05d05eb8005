// Chessboard intrinsics on OpenCV's own sample photos (opencv-doc), against the reference
// left_intrinsics.yml shipped beside them (OpenCV's calibration sample, 13 views, flags =
// CALIB_FIX_ASPECT_RATIO, aspect 1).
#include "tumbler/calibration/chessboard.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/core/error.h"

namespace tumbler::calibration {
namespace {

namespace fs = std::filesystem;
const fs::path kData = "/usr/share/doc/opencv-doc/examples/data";

std::vector<fs::path> LeftViews() {
  std::vector<fs::path> v;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14})
    v.push_back(kData / (std::string(i < 10 ? "left0" : "left") + std::to_string(i) + ".jpg"));
  return v;
}

struct Reference {
  cv::Mat K, D, per_view;
  double avg = 0;
};

Reference ReadReference() {
  cv::FileStorage fsr((kData / "left_intrinsics.yml").string(), cv::FileStorage::READ);
  Reference r;
  fsr["camera_matrix"] >> r.K;
  fsr["distortion_coefficients"] >> r.D;
  fsr["per_view_reprojection_errors"] >> r.per_view;
  r.avg = double(fsr["avg_reprojection_error"]);
  return r;
}

class Chessboard : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kData / "left01.jpg")) GTEST_SKIP() << "opencv-doc sample data not installed";
  }
};

// Same data and settings as the reference (all 13 views, fixed aspect ratio, no outlier
// rejection): the same algorithm must land on the same solution. The reference was made by an
// older OpenCV whose corner refinement differs in detail, so agreement is to a small fraction of
// the parameters' own uncertainty: 0.5 % on f, 2 px on the principal point (its standard error
// for 13 views of 640x480 is ~1-2 px), 0.02 on k1 and the reprojection RMS within 0.05 px.
TEST_F(Chessboard, MatchesOpenCvReferenceOnSampleViews) {
  const Reference ref = ReadReference();
  ASSERT_FALSE(ref.K.empty());
  ChessboardOptions o;
  o.fix_aspect_ratio = true;
  o.outlier_factor = 0;
  const ChessboardCalibration c = CalibrateChessboard(LeftViews(), o);
  EXPECT_EQ(c.views_used, 13);
  EXPECT_EQ(c.intrinsics.width, 640);
  EXPECT_EQ(c.intrinsics.height, 480);
  const double fx = ref.K.at<double>(0, 0), cx = ref.K.at<double>(0, 2), cy = ref.K.at<double>(1, 2);
  EXPECT_NEAR(c.intrinsics.fx, fx, 0.005 * fx);
  EXPECT_NEAR(c.intrinsics.fy, c.intrinsics.fx, 1e-9);
  EXPECT_NEAR(c.intrinsics.cx, cx, 2.0);
  EXPECT_NEAR(c.intrinsics.cy, cy, 2.0);
  EXPECT_NEAR(c.intrinsics.distortion[0], ref.D.at<double>(0), 0.02);
  EXPECT_NEAR(c.rms, ref.avg, 0.05);
  // Per-view errors: the reference's worst view (left02, 1.18 px) is ours too.
  for (int v = 0; v < 13; ++v) EXPECT_NEAR(c.views[v].error_px, ref.per_view.at<float>(v), 0.1) << c.views[v].file;
}

// Default outlier rule (3 x median): the reference's own per-view errors flag left02
// (1.18 px vs median 0.19 px), so it must be dropped and reported, and the rest fit better.
TEST_F(Chessboard, DropsOutlierViewAndReportsIt) {
  const Reference ref = ReadReference();
  ChessboardOptions o;
  o.fix_aspect_ratio = true;
  const ChessboardCalibration c = CalibrateChessboard(LeftViews(), o);
  EXPECT_EQ(c.views_used, 12);
  EXPECT_FALSE(c.views[1].used);
  EXPECT_TRUE(c.views[1].found);
  EXPECT_NE(c.views[1].reason.find("outlier"), std::string::npos);
  EXPECT_LT(c.rms, ref.avg);
  // Dropping one view moves the parameters by less than their uncertainty.
  EXPECT_NEAR(c.intrinsics.fx, ref.K.at<double>(0, 0), 0.01 * ref.K.at<double>(0, 0));
  EXPECT_NEAR(c.intrinsics.cx, ref.K.at<double>(0, 2), 5.0);
  EXPECT_NEAR(c.intrinsics.cy, ref.K.at<double>(1, 2), 5.0);
}

// Views with no board are reported as dropped, not an error.
TEST_F(Chessboard, ViewsWithoutBoardAreDropped) {
  // Make two 640x480 photos without a board from other sample images.
  const fs::path tmp = fs::path(TUMBLER_TEST_TMP);
  std::vector<fs::path> views = LeftViews();
  views.resize(5);
  int n = 0;
  for (const char* name : {"baboon.jpg", "fruits.jpg"}) {
    cv::Mat img = cv::imread((kData / name).string());
    ASSERT_FALSE(img.empty());
    cv::Mat sized;
    cv::resize(img, sized, cv::Size(640, 480));
    const fs::path p = tmp / ("noboard_" + std::to_string(n++) + ".png");
    cv::imwrite(p.string(), sized);
    views.insert(views.begin() + 2, p);
  }
  ChessboardOptions o;
  o.outlier_factor = 0;
  const ChessboardCalibration c = CalibrateChessboard(views, o);
  EXPECT_EQ(c.views.size(), 7u);
  EXPECT_EQ(c.views_used, 5);
  EXPECT_FALSE(c.views[2].found);
  EXPECT_FALSE(c.views[3].found);
  EXPECT_NE(c.views[2].reason.find("no 9x6 board"), std::string::npos);
  // JSON keeps the intrinsics.h format and lists the views.
  const auto j = nlohmann::json::parse(c.ToJson());
  EXPECT_EQ(j["views_used"], 5);
  EXPECT_EQ(j["views"].size(), 7u);
  EXPECT_TRUE(j["views"][2]["error_px"].is_null());
  // Written and read back through the shared loader.
  const fs::path file = tmp / "calib_rt.json";
  WriteCalibration(c, file);
  const Intrinsics k = LoadIntrinsics(file);
  EXPECT_DOUBLE_EQ(k.fx, c.intrinsics.fx);
  EXPECT_DOUBLE_EQ(k.distortion[4], c.intrinsics.distortion[4]);
}

TEST_F(Chessboard, TooFewViewsIsAClearError) {
  std::vector<fs::path> views = {kData / "left01.jpg", kData / "left03.jpg"};
  try {
    CalibrateChessboard(views, ChessboardOptions{});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("need at least 3"), std::string::npos) << e.what();
  }
}

TEST_F(Chessboard, DifferentImageSizesAreAnError) {
  std::vector<fs::path> views = {kData / "left01.jpg", kData / "baboon.jpg"};
  EXPECT_THROW(CalibrateChessboard(views, ChessboardOptions{}), InputError);
}

}  // namespace
}  // namespace tumbler::calibration
