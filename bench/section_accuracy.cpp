// Cross-section segmentation accuracy (IoU per class) and band-edge error vs image scale and
// method, with time per image including a 12-megapixel photo, on synthetic sections with a
// known label mask (tests/imaging/synthetic_images.h).
//   section_accuracy [--samples DIR] [--knobs] [--quick] [--json FILE]
// --samples DIR writes the small sample sections of data_samples/sections (and their truth).
// --json FILE writes the knob file (docs/formats.md): the method, the work copy's side (the
// scale the segmenter works at) and the photo's size, each as 1 - IoU and band-edge error
// against CPU time per image; --knobs runs only those rows; --quick takes the work-side knob
// on a 1600x1280 section instead of the 12 MP one.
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
#include <time.h>

#include "../tests/imaging/synthetic_images.h"
#include "cpu_clock.h"
#include "knob_file.h"
#include "tumbler/imaging/section.h"

using namespace tumbler;

namespace {

using testing::LabelIoU;
using testing::ToRaster;

double EdgeError(const imaging::SectionResult& r, const testing::SectionScene& s, int* rows) {
  double sum = 0;
  int n = 0;
  for (const auto& b : r.band) {
    if (b.y < s.surface_y + 4 * s.bead_r) continue;
    if (!b.left_at_wall) {
      sum += std::abs(b.left - s.Left(b.y));
      ++n;
    }
    if (!b.right_at_wall) {
      sum += std::abs(b.right - s.Right(b.y));
      ++n;
    }
  }
  *rows = n;
  return n ? sum / n : NAN;
}

testing::SectionScene Scaled(double k) {
  testing::SectionScene s;
  s.width = static_cast<int>(800 * k);
  s.height = static_cast<int>(640 * k);
  s.cx = 400 * k;
  s.cy = 320 * k;
  s.r = 290 * k;
  s.surface_y = 420 * k;
  s.bead_r = 9 * k;
  s.band_left *= k;
  s.band_right *= k;
  s.drift *= k;
  return s;
}

void WriteSamples(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ofstream truth(dir / "truth.csv");
  truth << "# file, cx, cy, r (gelatin circle; the shell adds 3 px), surface_y, bead_r, band_left_px, "
           "band_right_px (from cx at the surface), drift_px (edges shift by drift*cos(pi*depth/depth_max))\n";
  for (int i = 0; i < 2; ++i) {
    testing::SectionScene s = Scaled(0.75);
    s.seed = 40 + i;
    s.gradient = i ? 0.2 : 0.0;
    const testing::SectionImage img = testing::RenderSection(s);
    const std::string name = i ? "section_uneven.jpg" : "section_clean.jpg";
    cv::imwrite((dir / name).string(), img.image, {cv::IMWRITE_JPEG_QUALITY, 92});
    cv::imwrite((dir / (name.substr(0, name.size() - 4) + "_truth_labels.png")).string(), img.labels,
                {cv::IMWRITE_PNG_COMPRESSION, 9});
    truth << name << ", " << s.cx << ", " << s.cy << ", " << s.r << ", " << s.surface_y << ", " << s.bead_r << ", "
          << s.band_left << ", " << s.band_right << ", " << s.drift << "\n";
  }
}

double CpuNow() { return tumbler::bench::CpuSeconds(); }

struct Method {
  std::string name;
  imaging::SectionMethod method;
  int work_side;
};

testing::SectionScene TwelveMegapixel() {
  testing::SectionScene s;
  s.width = 4000;
  s.height = 3000;
  s.cx = 2000;
  s.cy = 1500;
  s.r = 1400;
  s.surface_y = 1500 + 0.35 * 1400;
  s.bead_r = 10;
  s.band_left = -0.6 * 1400;
  s.band_right = -0.25 * 1400;
  s.drift = 0.06 * 1400;
  return s;
}

struct Scored {
  double iou_light = NAN, iou_dark = NAN, iou_gel = NAN, edge_d = NAN, cpu_s = NAN;
};

Scored Score(const testing::SectionScene& s, const testing::SectionImage& img, const imaging::SectionOptions& o) {
  const calibration::Raster raster = ToRaster(img.image);
  Scored out;
  const double c0 = CpuNow();
  imaging::SectionResult r;
  try {
    r = imaging::SegmentSection(raster, o, "bench");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "section_accuracy: segmentation failed: %s\n", e.what());
    return out;
  }
  out.cpu_s = CpuNow() - c0;
  int rows = 0;
  out.edge_d = EdgeError(r, s, &rows) / (2 * s.bead_r);
  out.iou_light = LabelIoU(r.labels, img.labels, 3);
  out.iou_dark = LabelIoU(r.labels, img.labels, 2);
  out.iou_gel = LabelIoU(r.labels, img.labels, 1);
  return out;
}

bool WriteKnobs(bool quick, const std::string& path) {
  tumbler::bench::KnobFile file("section_accuracy",
                                "synthetic gelatin sections with an uneven light (gradient 0.25), one "
                                "thread, CPU time of SegmentSection");
  const tumbler::bench::KnobTime time{"CPU time per image", "s"};
  auto metrics = [](tumbler::bench::Knob& k) {
    k.AddMetric("err_light", "1 - IoU, light beads", "1")
        .AddMetric("err_dark", "1 - IoU, dark beads", "1")
        .AddMetric("edge", "band-edge error (rows >= 4 bead radii below the surface)", "d");
  };
  auto row = [](tumbler::bench::Knob& k, const std::string& label, const Scored& sc) -> tumbler::bench::KnobRow& {
    std::printf("| %-26s | %.4f | %.4f | %.4f | %.3f | %.3f |\n", label.c_str(), sc.iou_light, sc.iou_dark, sc.iou_gel,
                sc.edge_d, sc.cpu_s);
    std::fflush(stdout);
    return k.Row(label, sc.cpu_s)
        .Set("err_light", 1 - sc.iou_light)
        .Set("err_dark", 1 - sc.iou_dark)
        .Set("edge", sc.edge_d)
        .Extra("iou_gelatin", sc.iou_gel);
  };
  std::printf(
      "\n| knob value                 | IoU light | IoU dark | IoU gel | edge err (d) | CPU s |\n"
      "|---|---|---|---|---|---|\n");
  {
    auto& k = file.Add("method", "pixel classification", "", time);
    k.context = "1600x1280 section (circle r = 580 px, bead r = 18 px)";
    metrics(k);
    testing::SectionScene s = Scaled(2.0);
    s.gradient = 0.25;
    const testing::SectionImage img = testing::RenderSection(s);
    for (auto [m, name] : {std::pair{imaging::SectionMethod::kTwoStage, "two-stage"},
                           std::pair{imaging::SectionMethod::kKmeans3, "kmeans3"}}) {
      imaging::SectionOptions o;
      o.method = m;
      auto& r = row(k, name, Score(s, img, o));
      if (m == imaging::SectionOptions{}.method) r.Default();
    }
  }
  {
    testing::SectionScene s = quick ? Scaled(2.0) : TwelveMegapixel();
    s.gradient = 0.25;
    const testing::SectionImage img = testing::RenderSection(s);
    auto& k = file.Add("max_work_side_px", "side of the work copy (the scale it segments at)", "px", time);
    k.context = fmt::format("{}x{} section", s.width, s.height);
    metrics(k);
    const int full = std::max(s.width, s.height);
    for (int side : {400, 800, 1200, 2048, 4000}) {
      if (side > full && side != 2048) continue;
      imaging::SectionOptions o;
      o.max_work_side_px = side;
      const bool is_default = side == 2048;  // max_work_side_px = 0 means 2048
      const std::string label = side >= full ? fmt::format("{} px (full size)", side) : fmt::format("{} px", side);
      auto& r = row(k, label, Score(s, img, o));
      if (is_default) r.Default().Note("max_work_side_px = 0");
    }
  }
  {
    auto& k = file.Add("photo_size", "photo size (not a setting: the camera's resolution)", "px", time);
    k.context = "the same section photographed at each size; two-stage";
    metrics(k);
    for (double sc : {0.5, 0.75, 1.0, 2.0}) {
      testing::SectionScene s = Scaled(sc);
      s.gradient = 0.25;
      const testing::SectionImage img = testing::RenderSection(s);
      auto& r = row(k, fmt::format("{}x{}", s.width, s.height), Score(s, img, imaging::SectionOptions{}));
      if (sc == 0.75) r.Note("the size of data_samples/sections");
    }
  }
  return path.empty() || file.Write(path);
}

}  // namespace

int main(int argc, char** argv) {
  bool knobs_only = false, quick = false;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--samples") && i + 1 < argc) {
      WriteSamples(argv[++i]);
      return 0;
    } else if (!std::strcmp(argv[i], "--knobs")) {
      knobs_only = true;
    } else if (!std::strcmp(argv[i], "--quick")) {
      quick = true;
    } else if (!std::strcmp(argv[i], "--json") && i + 1 < argc) {
      json_path = argv[++i];
    } else {
      std::fprintf(stderr, "usage: section_accuracy [--samples DIR] [--knobs] [--quick] [--json FILE]\n");
      return 2;
    }
  }
  if (!json_path.empty() || knobs_only) {
    if (!WriteKnobs(quick, json_path)) return 2;
    if (knobs_only) return 0;
  }
  const std::vector<Method> methods = {{"two-stage", imaging::SectionMethod::kTwoStage, 0},
                                       {"kmeans3", imaging::SectionMethod::kKmeans3, 0},
                                       {"two-stage @1000px", imaging::SectionMethod::kTwoStage, 1000}};
  std::printf(
      "section_accuracy: synthetic gelatin sections (circle r = 290 px x scale, bead r = 9 px x scale;\n"
      "12 MP: 4000x3000, r = 1400 px, bead r = 10 px as 1-mm beads in a 14-cm tumbler).\n"
      "Band-edge error: mean |measured - true| over rows >= 4 bead radii below the surface, px and bead d.\n\n");
  std::printf(
      "| image            | light  | method            | IoU light | IoU dark | IoU gel | edge err px | edge err (d) | "
      "ms/image | CPU ms |\n");
  std::printf(
      "|------------------|--------|-------------------|-----------|----------|---------|-------------|--------------|-"
      "---------|--------|\n");
  struct Case {
    std::string name;
    testing::SectionScene scene;
  };
  std::vector<Case> cases;
  for (double k : {0.5, 1.0, 2.0}) {
    char name[32];
    std::snprintf(name, sizeof name, "%dx%d", static_cast<int>(800 * k), static_cast<int>(640 * k));
    cases.push_back({name, Scaled(k)});
  }
  cases.push_back({"4000x3000 (12MP)", TwelveMegapixel()});
  for (const Case& c : cases)
    for (double gradient : {0.0, 0.25}) {
      testing::SectionScene s = c.scene;
      s.gradient = gradient;
      const testing::SectionImage img = testing::RenderSection(s);
      const calibration::Raster raster = ToRaster(img.image);
      for (const Method& m : methods) {
        if (m.work_side > 0 && std::max(s.width, s.height) <= m.work_side) continue;
        imaging::SectionOptions o;
        o.method = m.method;
        o.max_work_side_px = m.work_side;
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = CpuNow();
        imaging::SectionResult r;
        bool ok = true;
        try {
          r = imaging::SegmentSection(raster, o, c.name);
        } catch (const std::exception& e) {
          ok = false;
          std::printf("| %-16s | %-6s | %-17s | failed: %s\n", c.name.c_str(), gradient > 0 ? "uneven" : "even",
                      m.name.c_str(), e.what());
        }
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        const double cpu_ms = 1e3 * (CpuNow() - c0);
        if (!ok) continue;
        int rows = 0;
        const double ee = EdgeError(r, s, &rows);
        std::printf("| %-16s | %-6s | %-17s | %9.3f | %8.3f | %7.3f | %11.2f | %12.3f | %8.1f | %6.0f |\n",
                    c.name.c_str(), gradient > 0 ? "uneven" : "even", m.name.c_str(), LabelIoU(r.labels, img.labels, 3),
                    LabelIoU(r.labels, img.labels, 2), LabelIoU(r.labels, img.labels, 1), ee, ee / (2 * s.bead_r), ms,
                    cpu_ms);
        std::fflush(stdout);
      }
    }
  return 0;
}
