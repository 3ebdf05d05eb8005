// Band-centre accuracy vs streamwise averaging and fit model, with time per image, on
// synthetic top views with known truth (tests/imaging/synthetic_images.h).
//   band_accuracy [--images N] [--samples DIR] [--knobs] [--json FILE]
// --samples DIR writes the small sample top views of data_samples/topview (and their truth).
// --json FILE writes the knob file (docs/formats.md): profile bins, loss, start and the
// streamwise fraction, each against CPU time per image; --knobs runs only those rows.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "../tests/imaging/synthetic_images.h"
#include "cpu_clock.h"
#include "knob_file.h"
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
    truth << name << ", " << s.band_center << ", " << s.band_sigma << ", " << s.cx << ", " << s.cy << ", " << s.rim_r
          << ", " << s.bead_r << "\n";
  }
}

// The synthetic top views of one condition: n images, band centres spread over [180, 460] px.
void MakeImages(const Condition& c, int n_images, std::vector<cv::Mat>* imgs,
                std::vector<testing::TopViewScene>* scenes) {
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
    imgs->push_back(testing::RenderTopView(s));
    scenes->push_back(s);
  }
}

struct Score {
  double mean_d = NAN, worst_d = NAN, cpu_s = NAN;  // centre error in bead d; CPU s per image
  int ok = 0, n = 0;
};

Score Evaluate(const std::vector<cv::Mat>& imgs, const std::vector<testing::TopViewScene>& scenes,
               const imaging::BandOptions& o) {
  Score sc;
  double sum = 0, worst = 0, cpu = 0;
  for (std::size_t k = 0; k < imgs.size(); ++k) {
    const calibration::Raster r = ToRaster(imgs[k]);
    const double c0 = tumbler::bench::CpuSeconds();
    const imaging::BandResult b = imaging::MeasureBand(r, o);
    cpu += tumbler::bench::CpuSeconds() - c0;
    ++sc.n;
    if (!b.peak.ok) continue;
    ++sc.ok;
    const double e = std::abs(b.peak.center - scenes[k].band_center) / (2 * scenes[k].bead_r);
    sum += e;
    worst = std::max(worst, e);
  }
  sc.mean_d = sc.ok ? sum / sc.ok : NAN;
  sc.worst_d = sc.ok ? worst : NAN;
  sc.cpu_s = cpu / std::max(1, sc.n);
  return sc;
}

// The knob file: each knob's values on the clean, uneven-light and glare images.
bool WriteKnobs(int n_images, const std::vector<Condition>& conditions, const std::string& path) {
  std::vector<std::vector<cv::Mat>> imgs(conditions.size());
  std::vector<std::vector<testing::TopViewScene>> scenes(conditions.size());
  for (std::size_t c = 0; c < conditions.size(); ++c) MakeImages(conditions[c], n_images, &imgs[c], &scenes[c]);
  tumbler::bench::KnobFile file("band_accuracy",
                                fmt::format("{} synthetic 640x640 top views per condition (rim r = 290 px, bead d = "
                                            "8 px, band sigma 35 px), one thread, CPU time of MeasureBand",
                                            n_images));
  const tumbler::bench::KnobTime time{"CPU time per image (MeasureBand, whole)", "s"};
  struct Value {
    std::string label;
    imaging::BandOptions o;
    bool is_default = false;
    std::string note;
  };
  auto add = [&](const std::string& key, const std::string& name, const std::string& unit,
                 const std::vector<Value>& values) {
    auto& k = file.Add(key, name, unit, time);
    for (const Condition& c : conditions) {
      k.AddMetric(c.name, "mean centre error, " + c.name, "d");
    }
    std::printf("\nKnob: %s\n\n| value | %ss/image |\n|---|", name.c_str(),
                [&] {
                  std::string h;
                  for (const Condition& c : conditions) h += c.name + " err (d) | ";
                  return h;
                }()
                    .c_str());
    for (std::size_t c = 0; c <= conditions.size(); ++c) std::printf("---|");
    std::printf("\n");
    for (const Value& v : values) {
      double cpu = 0;
      std::string cells;
      auto& row = k.Row(v.label, 0.0);
      for (std::size_t c = 0; c < conditions.size(); ++c) {
        const Score sc = Evaluate(imgs[c], scenes[c], v.o);
        cpu += sc.cpu_s / conditions.size();
        row.Set(conditions[c].name, sc.mean_d).Extra("found_" + conditions[c].name, sc.ok);
        cells += fmt::format("{:.3f} ({}/{}) | ", sc.mean_d, sc.ok, sc.n);
      }
      row.time = cpu;
      if (v.is_default) row.Default();
      if (!v.note.empty()) row.Note(v.note);
      std::printf("| %s | %s%.4f |\n", v.label.c_str(), cells.c_str(), cpu);
      std::fflush(stdout);
    }
  };
  const imaging::BandOptions d;
  std::vector<Value> bins;
  for (int b : {1, 2, 4, 8, 16}) {
    Value v{std::to_string(b) + " px", d, b == d.bin_px, ""};
    v.o.bin_px = b;
    bins.push_back(v);
  }
  add("bin_px", "profile bin width", "px", bins);
  std::vector<Value> loss;
  for (auto [l, name] : {std::pair{core::RobustLoss::kNone, "none"}, std::pair{core::RobustLoss::kHuber, "huber"},
                         std::pair{core::RobustLoss::kCauchy, "cauchy"}}) {
    Value v{name, d, l == d.fit.loss, ""};
    v.o.fit.loss = l;
    loss.push_back(v);
  }
  add("loss", "loss of the profile fit", "", loss);
  std::vector<Value> start;
  start.push_back({"automatic", d, true, "from the smoothed profile, extra starts when poor"});
  {
    Value v{"automatic, no extra starts", d, false, ""};
    v.o.fit.max_extra_starts = 0;
    start.push_back(v);
  }
  {
    // One fixed user start for every image (the band centres lie in 180..460 px), 40 % too
    // wide, in the packed order baseline, amplitude, centre, sigma.
    Value v{"given, fixed", d, false, "baseline 0.1, amplitude 0.5, centre 320 px, sigma 49 px for every image"};
    v.o.fit.start = {0.1, 0.5, 320.0, 1.4 * 35.0};
    start.push_back(v);
  }
  add("start", "start of the profile fit", "", start);
  std::vector<Value> frac;
  for (double f : {0.2, 0.5, 0.8, 1.0}) {
    Value v{fmt::format("{:.0f} %", 100 * f), d, f == d.streamwise_fraction, ""};
    v.o.streamwise_fraction = f;
    frac.push_back(v);
  }
  add("streamwise_fraction", "streamwise fraction averaged", "1", frac);
  return path.empty() || file.Write(path);
}

}  // namespace

int main(int argc, char** argv) {
  int n_images = 6;
  bool knobs_only = false;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--images") && i + 1 < argc)
      n_images = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--knobs"))
      knobs_only = true;
    else if (!std::strcmp(argv[i], "--json") && i + 1 < argc)
      json_path = argv[++i];
    else if (!std::strcmp(argv[i], "--samples") && i + 1 < argc) {
      WriteSamples(argv[++i]);
      return 0;
    } else {
      std::fprintf(stderr, "usage: band_accuracy [--images N] [--samples DIR] [--knobs] [--json FILE]\n");
      return 2;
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
  if (!json_path.empty() || knobs_only) {
    if (!WriteKnobs(n_images, conditions, json_path)) return 2;
    if (knobs_only) return 0;
  }
  std::printf(
      "band_accuracy: %d synthetic 640x640 top views per condition (rim r = 290 px, bead d = 8 px,\n"
      "band sigma 35 px, centre uniform in [180, 460] px); error = |fitted - true centre|\n\n",
      n_images);
  std::printf(
      "| condition    | method                        | mean err px | mean err (d) | max err (d) | ok  | ms/image |\n");
  std::printf(
      "|--------------|-------------------------------|-------------|--------------|-------------|-----|----------|\n");
  for (const Condition& c : conditions) {
    std::vector<cv::Mat> imgs;
    std::vector<testing::TopViewScene> scenes;
    MakeImages(c, n_images, &imgs, &scenes);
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
    std::printf("| %4dx%-4d   | %14.3f | %8.1f |\n", s.width, s.height,
                std::abs(b.peak.center - s.band_center) / (2 * s.bead_r), ms);
  }
  return 0;
}
