// track_throughput: decode-only frame rate vs decode + tracking (TrackVideo) on 640x480 30 fps
// videos, one core (affinity pinned, OpenCV single-threaded), process CPU time; decode-only and
// tracking runs alternate in this process, best of `reps` each, so the ratio comes from one run
// on one machine state; with the detection rate against the known tracer positions so a faster
// tracker cannot pass by losing sightings.
// Videos (tests/imaging/synthetic_wall_video.h: a grey bead packing of shaded beads with a
// highlight, moving with the wall at 3 px/frame, motion blur 3 px, noise 3 grey levels), each
// as MJPG .avi (lossy, what a camera records) and FFV1 .mkv (lossless):
//  - "tracer always": the tracer rides the wall through every frame;
//  - "tracer 1/3": the tracer is in view one frame in three, in sightings of 25 frames,
//    entering at a random place (the real experiment: seen now and then);
//  - "no tracer": only grey beads (most of an experiment's frames).
// Search: "roi" = the default (while a sighting is open only the window around its predicted
// position, the whole frame at block resolution otherwise); "full" = the whole frame every frame.
// --json FILE writes the knob file (docs/formats.md) from the MJPG videos: the sub-pixel method
// (tracer in every frame) and full_scan_every (tracer 1/3: the whole frame every k frames while a
// sighting is open; 0 = only when needed) against CPU time per frame, decode included, with the
// RMS error against the truth and the fraction of visible frames missed.
// --knobs: only the knob file's rows (the MJPG videos with a tracer, no table of codecs).
// Usage: track_throughput [--quick] [--frames N] [--reps N] [--reuse] [--knobs] [--json FILE]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <sched.h>
#include <time.h>

#include "../tests/imaging/synthetic_wall_video.h"
#include "cpu_clock.h"
#include "knob_file.h"
#include "tumbler/imaging/tracker.h"
#include "video_decode.h"

namespace {

using namespace tumbler::imaging;
using tumbler::testing::RenderWallFrame;
using tumbler::testing::SyntheticTracer;
using tumbler::testing::SyntheticWallOptions;

const std::array<double, 3> kRgb{210, 50, 40};

double CpuNow() { return tumbler::bench::CpuSeconds(); }

struct Video {
  std::string label, file;
  std::vector<std::optional<cv::Point2d>> truth;  // per frame
};

bool g_reuse = false;  // --reuse: keep videos written by an earlier run with the same --frames

Video MakeVideo(const std::string& label, const std::filesystem::path& file, const char* fourcc, int frames, int mode,
                double noise) {
  SyntheticWallOptions so;
  so.highlight = 0.6;
  so.motion_blur = 3.0;
  so.width = 640;
  so.height = 480;
  so.bead_radius = 8;
  so.supersample = 2;
  so.velocity = 3.0;
  so.noise_sigma = noise;
  std::mt19937 rng(5), place(7);  // noise; where the tracer enters
  std::uniform_real_distribution<double> u(0, 1);
  Video v{label, file.string(), {}};
  std::vector<cv::Mat> video;
  const bool reuse = g_reuse && std::filesystem::exists(file);
  double x0 = 320.3, y0 = 20;
  for (int f = 0; f < frames; ++f) {
    std::vector<SyntheticTracer> tr;
    std::optional<cv::Point2d> truth;
    bool visible = mode == 0;
    int k = f;
    if (mode == 1) {
      k = f % 75;
      visible = k < 25;
      if (k == 0) {
        x0 = 40 + 560 * u(place) + 0.37;
        y0 = 20 + 300 * u(place) + 0.11;
      }
    }
    if (visible) {
      SyntheticTracer t;
      t.radius = 8;
      t.bgr = cv::Vec3d(kRgb[2], kRgb[1], kRgb[0]);
      t.x = x0;
      t.y = y0 + 3.0 * (mode == 0 ? f % 140 : k);
      tr.push_back(t);
      truth = cv::Point2d(t.x, t.y);
    }
    if (!reuse) video.push_back(RenderWallFrame(so, f, tr, &rng));
    v.truth.push_back(truth);
  }
  if (!reuse) tumbler::testing::WriteVideo(v.file, fourcc, 30.0, video);
  return v;
}

struct Result {
  double decode_ms = NAN, track_ms = NAN;  // CPU ms per frame, best of reps
  double fps_decode = NAN, fps_track = NAN;
  int hits = 0, visible = 0, wrong = 0;
  std::size_t sightings = 0;
  double rms = NAN;  // px per axis, detections that match the truth
  std::int64_t frames = 0;
};

// full_scan_every: TrackerOptions::full_scan_every (0 = the default "roi" search, 1 = "full").
Result Run(const Video& v, LocalizeMethod m, int full_scan_every, int reps) {
  Result out;
  double best_decode = 1e30, best_track = 1e30;
  std::int64_t n = 0;
  for (int rep = 0; rep < reps; ++rep) {
    best_decode = std::min(best_decode, tumbler::bench::DecodeOnlySeconds(v.file, &n));
    {
      VideoSource src(v.file);
      TrackRunOptions o;
      o.tracker.tracer_colors = {kRgb};
      o.tracker.localize.method = m;
      o.tracker.localize.half_window = 0;
      o.tracker.min_radius = 3.0;
      o.tracker.full_scan_every = full_scan_every;
      const double a = CpuNow();
      const TrackResult r = TrackVideo(src, o);
      best_track = std::min(best_track, CpuNow() - a);
      if (rep == 0) {
        std::vector<int> found(v.truth.size(), 0);
        double se = 0;
        int matched = 0;
        for (const Detection& d : r.detections) {
          const auto& t = v.truth[static_cast<std::size_t>(d.frame)];
          if (t && std::hypot(d.x - t->x, d.y - t->y) < 3.0 && !found[d.frame]) {
            found[d.frame] = 1;
            se += std::pow(d.x - t->x, 2) + std::pow(d.y - t->y, 2);
            ++matched;
          } else {
            ++out.wrong;
          }
        }
        for (std::size_t i = 0; i < v.truth.size(); ++i) {
          out.visible += v.truth[i].has_value();
          out.hits += found[i];
        }
        out.sightings = r.sightings.size();
        out.rms = matched ? std::sqrt(se / matched / 2) : NAN;
      }
    }
  }
  out.frames = n;
  out.decode_ms = 1e3 * best_decode / n;
  out.track_ms = 1e3 * best_track / n;
  out.fps_decode = n / best_decode;
  out.fps_track = n / best_track;
  return out;
}

void Print(const Video& v, const char* codec, LocalizeMethod m, const std::string& search, const Result& r) {
  std::printf(
      "| %-13s | %-5s | %-15s | %-6s | %6lld | %8.3f | %8.1f | %8.3f | %8.1f | %5.3f | %s | %5d | %4zu | %s |\n",
      v.label.c_str(), codec, ToString(m), search.c_str(), static_cast<long long>(r.frames), r.decode_ms, r.fps_decode,
      r.track_ms, r.fps_track, r.fps_track / r.fps_decode,
      r.visible ? (std::to_string(r.hits) + "/" + std::to_string(r.visible)).c_str() : "-", r.wrong, r.sightings,
      std::isfinite(r.rms) ? fmt::format("{:.3f}", r.rms).c_str() : "-");
  std::fflush(stdout);
}

std::string Search(int full_scan_every) {
  return full_scan_every == 0 ? "roi" : full_scan_every == 1 ? "full" : "1/" + std::to_string(full_scan_every);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, knobs_only = false;
  int frames = 0, reps = 3;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--reuse"))
      g_reuse = true;
    else if (!std::strcmp(argv[i], "--json") && i + 1 < argc)
      json_path = argv[++i];
    else if (!std::strcmp(argv[i], "--knobs"))
      knobs_only = true;
  }
  if (frames <= 0) frames = quick ? 75 : 300;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(0, &set);
  sched_setaffinity(0, sizeof set, &set);
  cv::setNumThreads(1);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "tumbler_track_throughput";
  std::filesystem::create_directories(dir);
  struct Case {
    const char* codec;
    Video video;
  };
  std::vector<Case> cases;
  for (const char* codec : {"MJPG", "FFV1"}) {
    if (knobs_only && std::string(codec) != "MJPG") continue;
    const std::string ext = std::string(codec) == "MJPG" ? ".avi" : ".mkv";
    cases.push_back({codec, MakeVideo("tracer always", dir / ("always" + ext), codec, frames, 0, 3)});
    cases.push_back({codec, MakeVideo("tracer 1/3", dir / ("third" + ext), codec, frames, 1, 3)});
    if (!knobs_only) cases.push_back({codec, MakeVideo("no tracer", dir / ("none" + ext), codec, frames, 2, 3)});
  }
  std::printf(
      "track_throughput: 640x480, 30 fps, motion blur 3 px, one core, process CPU time, decode-only and "
      "tracking alternating, best of %d\n\n",
      reps);
  std::printf(
      "| video         | codec | method          | search | frames | decode ms | decode fps | track ms | track fps | "
      "ratio | detected | false | sightings | RMS px |\n");
  std::printf(
      "|---------------|-------|-----------------|--------|--------|-----------|------------|----------|-----------|---"
      "----|----------|-------|-----------|--------|\n");
  if (!knobs_only) {
    for (const Case& c : cases) {
      Print(c.video, c.codec, LocalizeMethod::kDisk, "roi", Run(c.video, LocalizeMethod::kDisk, 0, reps));
      if (!quick) Print(c.video, c.codec, LocalizeMethod::kDisk, "full", Run(c.video, LocalizeMethod::kDisk, 1, reps));
      if (!quick && std::string(c.video.label) == "tracer always")
        Print(c.video, c.codec, LocalizeMethod::kGaussian, "roi", Run(c.video, LocalizeMethod::kGaussian, 0, reps));
    }
  }
  if (json_path.empty()) return 0;
  // The knob file, on the MJPG videos (cases[0]: tracer always, cases[1]: tracer 1/3).
  const LocalizeMethod m_default = LocalizeOptions{}.method;
  const int k_default = TrackerOptions{}.full_scan_every;
  tumbler::bench::KnobFile file("track_throughput",
                                fmt::format("{} frames of 640x480 MJPG per video, 30 fps, motion blur 3 px, one "
                                            "core (affinity pinned), CPU time best of {}",
                                            frames, reps));
  const tumbler::bench::KnobTime time{"CPU time per frame, decode + track", "s"};
  auto& method = file.Add("method", "sub-pixel method (tracer in every frame)", "", time);
  method.AddMetric("rms", "RMS error per axis against the truth", "px")
      .AddMetric("missed", "frames with the tracer visible but not detected", "1");
  for (LocalizeMethod m :
       {LocalizeMethod::kCentroid, LocalizeMethod::kGaussian, LocalizeMethod::kRadialSymmetry, LocalizeMethod::kDisk}) {
    const Result r = Run(cases[0].video, m, k_default, reps);
    Print(cases[0].video, cases[0].codec, m, Search(k_default), r);
    auto& row = method.Row(ToString(m), 1e-3 * r.track_ms)
                    .Set("rms", r.rms)
                    .Set("missed", r.visible ? 1.0 - double(r.hits) / r.visible : NAN)
                    .Extra("fps_track", r.fps_track)
                    .Extra("fps_decode_only", r.fps_decode)
                    .Extra("false_detections", r.wrong);
    if (m == m_default) row.Default();
  }
  auto& roi = file.Add("full_scan_every",
                       "search ROI: the whole frame every k frames while a sighting is open "
                       "(0 = only when needed)",
                       "frames", time);
  roi.AddMetric("rms", "RMS error per axis against the truth", "px")
      .AddMetric("missed", "frames with the tracer visible but not detected", "1");
  roi.context = fmt::format("video: the tracer in view one frame in three (sightings of 25 frames), {} method",
                            ToString(m_default));
  for (int k : {0, 1, 4, 16}) {
    const Result r = Run(cases[1].video, m_default, k, reps);
    Print(cases[1].video, cases[1].codec, m_default, Search(k), r);
    auto& row = roi.Row(std::to_string(k), 1e-3 * r.track_ms)
                    .Set("rms", r.rms)
                    .Set("missed", r.visible ? 1.0 - double(r.hits) / r.visible : NAN)
                    .Extra("fps_track", r.fps_track)
                    .Extra("false_detections", r.wrong);
    if (k == k_default) row.Default();
    if (k == 1) row.Note("every frame searched whole");
  }
  return file.Write(json_path) ? 0 : 2;
}
