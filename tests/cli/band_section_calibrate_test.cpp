// End to end: `tumbler calibrate chessboard`, `tumbler band`, `tumbler section` on the samples in
// data_samples/ and OpenCV's own chessboard photos, against the truth written beside the samples.
#include <algorithm>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"
#include "tumbler/core/store.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::RunCli;
const fs::path kSamples = fs::path(TUMBLER_SOURCE_DIR) / "data_samples";
const fs::path kTmp = TUMBLER_TEST_TMP;
const fs::path kOpenCv = "/usr/share/doc/opencv-doc/examples/data";

TEST(CliCalibrate, ChessboardOnOpenCvSamples) {
  if (!fs::exists(kOpenCv / "left01.jpg")) GTEST_SKIP() << "opencv-doc not installed";
  std::string imgs;
  for (const char* n : {"left01", "left02", "left03", "left04", "left05", "left06", "left07", "left08", "left09",
                        "left11", "left12", "left13", "left14"})
    imgs += " '" + (kOpenCv / (std::string(n) + ".jpg")).string() + "'";
  const fs::path out = kTmp / "cli_calib.json";
  fs::remove(out);
  const auto r =
      RunCli("calibrate chessboard" + imgs + " --pattern 9x6 --square 0.025 -o '" + out.string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["views_used"], 12);  // left02 dropped as an outlier (1.2 px vs median 0.2 px)
  EXPECT_EQ(j["camera_matrix"].size(), 3u);
  EXPECT_EQ(j["image_size"][0], 640);
  EXPECT_LT(j["rms"].get<double>(), 0.4);
  EXPECT_NEAR(j["camera_matrix"][0][0].get<double>(), 536.0, 0.01 * 536.0);
  EXPECT_TRUE(fs::exists(out));
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(out))["distortion"].size(), 5u);
}

TEST(CliCalibrate, TooFewViewsAndBadPattern) {
  if (!fs::exists(kOpenCv / "left01.jpg")) GTEST_SKIP();
  const fs::path out = kTmp / "cli_calib_bad.json";
  fs::remove(out);
  auto r = RunCli("calibrate chessboard '" + (kOpenCv / "left01.jpg").string() + "' '" +
                  (kOpenCv / "baboon.jpg").string() + "' -o '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("tumbler: "), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  r = RunCli("calibrate chessboard '" + (kOpenCv / "left01.jpg").string() + "' --pattern 9by6 -o '" + out.string() +
             "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--pattern"), std::string::npos);
}

TEST(CliBand, SampleTopViewsVsTruthAndObservations) {
  std::ifstream truth(kSamples / "topview" / "truth.csv");
  ASSERT_TRUE(truth) << "data_samples/topview/truth.csv missing";
  std::string line, files;
  std::vector<double> centres;
  while (std::getline(truth, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    files += " '" + (kSamples / "topview" / line.substr(0, comma)).string() + "'";
    centres.push_back(std::stod(line.substr(comma + 1)));
  }
  ASSERT_EQ(centres.size(), 4u);
  const fs::path h5 = kTmp / "cli_band.h5";
  fs::remove(h5);
  const auto r = RunCli("band" + files + " --axis x -o '" + h5.string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["images"].size(), 4u);
  const double rots[] = {0, 4, 10, 25};
  for (size_t i = 0; i < 4; ++i) {
    const auto& e = j["images"][i];
    // JPEG samples with a 15 % lighting gradient, beads of d = 6 px: within 0.2 d = 1.2 px.
    EXPECT_NEAR(e["center_px"].get<double>(), centres[i], 1.2) << e["file"];
    EXPECT_GT(e["sigma_px"].get<double>(), 0);
    EXPECT_GT(e["center_err_px"].get<double>(), 0);
    EXPECT_TRUE(e.contains("center_m"));
    EXPECT_EQ(e["rotations"].get<double>(), rots[i]);
  }
  EXPECT_TRUE(fs::exists(h5));
  const auto info = RunCli("info '" + h5.string() + "' --json");
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("band"), std::string::npos);
}

// The rendered sample series of the 4 cm tumbler: after 10 rotations the band has dispersed (its
// truth sidecar says band_found = false). That image is named on stderr and left out of the
// table; the four others are in it, each within max(0.1 d, 0.1 sigma) of its truth (the truth is
// the fit of the beads' light fraction by centre; for the wide bands after 1-5 rotations, sigma
// 2.5-4.5 d, the picture's disks and the centres differ by up to 0.12 d).
TEST(CliBand, DispersedBandIsLeftOutOfTheTableAndNamed) {
  const fs::path dir = kSamples / "rendered";
  std::string files;
  for (const char* f : {"top_rot_000.png", "top_rot_001.png", "top_rot_002.png", "top_rot_005.png", "top_rot_010.png"})
    files += " '" + (dir / f).string() + "'";
  const auto truth10 = nlohmann::json::parse(std::ifstream(dir / "top_rot_010.png.truth.json"));
  ASSERT_FALSE(truth10["band_found"].get<bool>());
  const fs::path h5 = kTmp / "cli_band_dispersed.h5";
  fs::remove(h5);
  const auto r = RunCli("band" + files + " --diameter 0.046 -o '" + h5.string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("top_rot_010.png: no band fitted, left out of"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["images"].size(), 5u);
  EXPECT_FALSE(j["images"][4]["ok"].get<bool>());
  EXPECT_NE(j["images"][4]["message"].get<std::string>().find("no band"), std::string::npos);
  const tumbler::StoreReader rd(h5);
  const tumbler::ObservationTable band = rd.ReadTable("band");
  ASSERT_EQ(band.rows(), 4u);
  const char* kept[] = {"top_rot_000.png", "top_rot_001.png", "top_rot_002.png", "top_rot_005.png"};
  for (std::size_t i = 0; i < 4; ++i) {
    const auto t = nlohmann::json::parse(std::ifstream(dir / (std::string(kept[i]) + ".truth.json")));
    ASSERT_TRUE(t["band_found"].get<bool>()) << kept[i];
    EXPECT_NEAR(band.Real("center")[i], t["band_center_m"].get<double>(),
                std::max(0.1 * 0.002, 0.1 * t["band_sigma_m"].get<double>()))
        << kept[i];
  }
  // Only the dispersed image: nothing fitted, nothing written, one line, exit 2.
  fs::remove(h5);
  const auto none =
      RunCli("band '" + (dir / "top_rot_010.png").string() + "' --diameter 0.046 -q -o '" + h5.string() + "'");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("no band fitted in any image"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(h5));
}

TEST(CliBand, PhotoWithoutTumblerIsAClearError) {
  if (!fs::exists(kOpenCv / "baboon.jpg")) GTEST_SKIP();
  const auto r = RunCli("band '" + (kOpenCv / "baboon.jpg").string() + "' --json -q");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no tumbler outline found"), std::string::npos) << r.err;
  EXPECT_EQ(tumbler::testing::LineCount(r.err), 1);
}

TEST(CliSection, SampleSectionLabelsAndBand) {
  const fs::path img = kSamples / "sections" / "section_clean.jpg";
  ASSERT_TRUE(fs::exists(img));
  const fs::path labels = kTmp / "cli_labels.png", obs = kTmp / "cli_section.h5";
  fs::remove(labels);
  fs::remove(obs);
  const auto r = RunCli("section '" + img.string() + "' -o '" + labels.string() + "' --observations '" + obs.string() +
                        "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // truth.csv: cx 300, cy 240, r 217.5 (+3 px shell)
  EXPECT_NEAR(j["circle"]["cx"].get<double>(), 300, 1.0);
  EXPECT_NEAR(j["circle"]["cy"].get<double>(), 240, 1.0);
  EXPECT_NEAR(j["circle"]["r"].get<double>(), 220.5, 1.5);
  const double fl = j["fractions"]["light"], fd = j["fractions"]["dark"], fg = j["fractions"]["gelatin"];
  EXPECT_NEAR(fl + fd + fg, 1.0, 1e-9);
  EXPECT_GT(fd, fl);
  EXPECT_GT(fg, fd);
  ASSERT_GT(j["band"].size(), 20u);
  for (const auto& b : j["band"]) EXPECT_LT(b["left"].get<double>(), b["right"].get<double>());
  EXPECT_TRUE(fs::exists(labels));
  EXPECT_TRUE(fs::exists(obs));
}

TEST(CliSection, NoTumblerIsAClearError) {
  if (!fs::exists(kOpenCv / "baboon.jpg")) GTEST_SKIP();
  const fs::path labels = kTmp / "cli_labels_none.png";
  fs::remove(labels);
  const auto r = RunCli("section '" + (kOpenCv / "baboon.jpg").string() + "' -o '" + labels.string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no tumbler outline found"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(labels));
}

}  // namespace
