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
// Usage: track_throughput [--quick] [--frames N] [--reps N] [--reuse]
#include <sched.h>
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "../tests/imaging/synthetic_wall_video.h"
#include "cpu_clock.h"
#include "video_decode.h"
#include "tumbler/imaging/tracker.h"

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

void Run(const Video& v, const char* codec, LocalizeMethod m, bool roi, int reps) {
  double best_decode = 1e30, best_track = 1e30;
  std::int64_t n = 0;
  int hits = 0, visible = 0, wrong = 0;
  std::size_t sightings = 0;
  for (int rep = 0; rep < reps; ++rep) {
    best_decode = std::min(best_decode, tumbler::bench::DecodeOnlySeconds(v.file, &n));
    {
      VideoSource src(v.file);
      TrackRunOptions o;
      o.tracker.tracer_colors = {kRgb};
      o.tracker.localize.method = m;
      o.tracker.localize.half_window = 0;
      o.tracker.min_radius = 3.0;
      o.tracker.full_scan_every = roi ? 0 : 1;
      const double a = CpuNow();
      const TrackResult r = TrackVideo(src, o);
      best_track = std::min(best_track, CpuNow() - a);
      if (rep == 0) {
        std::vector<int> found(v.truth.size(), 0);
        for (const Detection& d : r.detections) {
          const auto& t = v.truth[static_cast<std::size_t>(d.frame)];
          if (t && std::hypot(d.x - t->x, d.y - t->y) < 3.0 && !found[d.frame]) found[d.frame] = 1;
          else ++wrong;
        }
        for (std::size_t i = 0; i < v.truth.size(); ++i) {
          visible += v.truth[i].has_value();
          hits += found[i];
        }
        sightings = r.sightings.size();
      }
    }
  }
  const double fd = n / best_decode, ft = n / best_track;
  std::printf("| %-13s | %-5s | %-15s | %-4s | %6lld | %8.3f | %8.1f | %8.3f | %8.1f | %5.3f | %s | %5d | %4zu |\n",
              v.label.c_str(), codec, ToString(m), roi ? "roi" : "full", static_cast<long long>(n), 1e3 * best_decode / n,
              fd, 1e3 * best_track / n, ft, ft / fd,
              visible ? (std::to_string(hits) + "/" + std::to_string(visible)).c_str() : "-", wrong, sightings);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int frames = 0, reps = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--reuse")) g_reuse = true;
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
    const std::string ext = std::string(codec) == "MJPG" ? ".avi" : ".mkv";
    cases.push_back({codec, MakeVideo("tracer always", dir / ("always" + ext), codec, frames, 0, 3)});
    cases.push_back({codec, MakeVideo("tracer 1/3", dir / ("third" + ext), codec, frames, 1, 3)});
    cases.push_back({codec, MakeVideo("no tracer", dir / ("none" + ext), codec, frames, 2, 3)});
  }
  std::printf("track_throughput: 640x480, 30 fps, motion blur 3 px, one core, process CPU time, decode-only and "
              "tracking alternating, best of %d\n\n", reps);
  std::printf("| video         | codec | method          | search | frames | decode ms | decode fps | track ms | track fps | ratio | detected | false | sightings |\n");
  std::printf("|---------------|-------|-----------------|--------|--------|-----------|------------|----------|-----------|-------|----------|-------|-----------|\n");
  for (const Case& c : cases) {
    Run(c.video, c.codec, LocalizeMethod::kDisk, true, reps);
    if (!quick) Run(c.video, c.codec, LocalizeMethod::kDisk, false, reps);
    if (!quick && std::string(c.video.label) == "tracer always") Run(c.video, c.codec, LocalizeMethod::kGaussian, true, reps);
  }
  return 0;
}
