// Band-centre accuracy vs streamwise averaging and fit model, with time per image, on
// synthetic top views with known truth (tests/imaging/synthetic_images.h).
//   band_accuracy [--images N] [--samples DIR]
// --samples DIR writes the small sample top views of data_samples/topview (and their truth).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "../tests/imaging/synthetic_images.h"
#include "tumbler/imaging/band.h"

using namespace tumbler;

namespace {

using testing::ToRaster;

struct Variant {
  std::string name;
  double fraction = 0.8;
  int bin = 1;
  core::Baseline baseline = core::Baseline::kConstant;
  bool centroid = false;  // first moment of the profile above its median, instead of a fit
};

struct Condition {
  std::string name;
  double gradient = 0, vignetting = 0, glare = 0;
};

double Centroid(const imaging::BandProfile& p) {
  std::vector<double> f = p.fraction;
  std::vector<double> s = f;
  std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
  const double base = s[s.size() / 2];
  double m0 = 0, m1 = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    const double w = std::max(0.0, f[i] - base) * p.pixels[i];
    m0 += w;
    m1 += w * p.position_px[i];
  }
  return m0 > 0 ? m1 / m0 : NAN;
}

void WriteSamples(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ofstream truth(dir / "truth.csv");
  truth << "# file, band_center_px (image x), band_sigma_px, rim_cx, rim_cy, rim_r_px, bead_r_px; "
           "rim diameter 0.14 m\n";
  const double centres[] = {230, 200, 260, 300};  // like the paper: the band moves with rotations
  const int rots[] = {0, 4, 10, 25};
  for (int i = 0; i < 4; ++i) {
    testing::TopViewScene s;
    s.width = s.height = 480;
    s.cx = s.cy = 240;
    s.rim_r = 220;
    s.bead_r = 3;
    s.band_center = centres[i] * 480.0 / 640;
    s.band_sigma = 26 + 3 * i;
    s.gradient = 0.15;
    s.seed = 100 + i;
    char name[64];
    std::snprintf(name, sizeof name, "rot_%03d.jpg", rots[i]);
    cv::imwrite((dir / name).string(), testing::RenderTopView(s), {cv::IMWRITE_JPEG_QUALITY, 92});
    truth << name << ", " << s.band_center << ", " << s.band_sigma << ", " << s.cx << ", " << s.cy << ", "
          << s.rim_r << ", " << s.bead_r << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  int n_images = 6;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--images") && i + 1 < argc) n_images = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--samples") && i + 1 < argc) {
      WriteSamples(argv[++i]);
      return 0;
    }
  }
  const std::vector<Variant> variants = {
      {"gauss+const, 80% streamwise", 0.8, 1, core::Baseline::kConstant, false},
      {"gauss+const, 100% streamwise", 1.0, 1, core::Baseline::kConstant, false},
      {"gauss+const, 50% streamwise", 0.5, 1, core::Baseline::kConstant, false},
      {"gauss+const, 20% streamwise", 0.2, 1, core::Baseline::kConstant, false},
      {"gauss+const, 80%, 8-px bins", 0.8, 8, core::Baseline::kConstant, false},
      {"gauss+linear, 80%", 0.8, 1, core::Baseline::kLinear, false},
      {"gauss (no baseline), 80%", 0.8, 1, core::Baseline::kNone, false},
      {"centroid (no fit), 80%", 0.8, 1, core::Baseline::kConstant, true},
  };
  const std::vector<Condition> conditions = {
      {"clean", 0, 0, 0}, {"uneven light", 0.3, 0.15, 0}, {"glare spot", 0, 0, 500}};
  std::printf("band_accuracy: %d synthetic 640x640 top views per condition (rim r = 290 px, bead d = 8 px,\n"
              "band sigma 35 px, centre uniform in [180, 460] px); error = |fitted - true centre|\n\n", n_images);
  std::printf("| condition    | method                        | mean err px | mean err (d) | max err (d) | ok  | ms/image |\n");
  std::printf("|--------------|-------------------------------|-------------|--------------|-------------|-----|----------|\n");
  for (const Condition& c : conditions) {
    std::vector<cv::Mat> imgs;
    std::vector<testing::TopViewScene> scenes;
    for (int k = 0; k < n_images; ++k) {
      testing::TopViewScene s;
      s.band_center = 180 + 280.0 * (k + 0.5) / n_images;
      s.seed = 7 + k;
      s.gradient = c.gradient;
      s.vignetting = c.vignetting;
      if (c.glare > 0) {
        s.glare_amp = c.glare;
        s.glare_sigma = 18;
        s.glare_x = s.band_center + 90 * ((k % 2) ? 1 : -1);
        s.glare_y = 250;
      }
      imgs.push_back(testing::RenderTopView(s));
      scenes.push_back(s);
    }
    for (const Variant& v : variants) {
      imaging::BandOptions o;
      o.streamwise_fraction = v.fraction;
      o.bin_px = v.bin;
      o.fit.baseline = v.baseline;
      double sum = 0, worst = 0, ms = 0;
      int ok = 0;
      for (int k = 0; k < n_images; ++k) {
        const calibration::Raster r = ToRaster(imgs[k]);
        const auto t0 = std::chrono::steady_clock::now();
        const imaging::BandResult b = imaging::MeasureBand(r, o);
        ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        const double centre = v.centroid ? Centroid(b.profile) : b.peak.center;
        if (!v.centroid && !b.peak.ok) continue;
        ++ok;
        const double e = std::abs(centre - scenes[k].band_center);
        sum += e;
        worst = std::max(worst, e);
      }
      const double d = 2 * scenes[0].bead_r;
      std::printf("| %-12s | %-29s | %11.2f | %12.3f | %11.3f | %d/%d | %8.1f |\n", c.name.c_str(), v.name.c_str(),
                  ok ? sum / ok : NAN, ok ? sum / ok / d : NAN, worst / d, ok, n_images, ms / n_images);
    }
  }
  // Time per image vs image size (clean, default options).
  std::printf("\n| image       | centre err (d) | ms/image |\n|-------------|----------------|----------|\n");
  for (double scale : {1.0, 2.0, 4.0}) {
    testing::TopViewScene s;
    s.width = s.height = static_cast<int>(640 * scale);
    s.cx = s.cy = 320 * scale;
    s.rim_r = 290 * scale;
    s.bead_r = 4 * scale;
    s.band_center = 250 * scale;
    s.band_sigma = 35 * scale;
    const cv::Mat img = testing::RenderTopView(s);
    const calibration::Raster r = ToRaster(img);
    const auto t0 = std::chrono::steady_clock::now();
    const imaging::BandResult b = imaging::MeasureBand(r, imaging::BandOptions{});
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("| %4dx%-4d   | %14.3f | %8.1f |\n", s.width, s.height, std::abs(b.peak.center - s.band_center) / (2 * s.bead_r), ms);
  }
  return 0;
}
