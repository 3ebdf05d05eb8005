// track_accuracy: accuracy and cost of the tracer tracker on generated frames with known truth
// (tests/imaging/synthetic_wall_video.h), in one table:
//  - Gaussian spot (s = 1.5 px, peak = the tracer colour) on flat grey, random sub-pixel
//    centres, white noise per channel set for a given SNR = peak / noise in the tracer channel
//    (1 = tracer colour, 0 = grey); 8-bit frames (quantisation noise counted in the CRB):
//    detection rate, false detections, RMS error per axis, bias, pixel-locking amplitude (largest
//    mean error over 10 bins of the sub-pixel phase), the Cramer-Rao bound per axis for the
//    pixel-integrated Gaussian in white noise (full 5-parameter Fisher matrix), time per
//    640x480 frame of Tracker::Detect (detection + localisation);
//  - shaded disk beads (r = 7 px) in a moving bead packing, clean and noisy;
//  - throughput on a 640x480 30 fps video (MJPG .avi and FFV1 .mkv), one core (affinity
//    pinned): decode-only frame rate vs decode + tracking (TrackVideo), best of 3 (more cases,
//    with the detection rate: bench/track_throughput);
//  - bias and pixel locking with their standard errors from 4000 small frames per condition.
// All times are process CPU time (the machine may be shared), per 640x480 frame.
//  - the method table (--methods): per localisation method, against the bead's geometric
//    centre: RMS and worst-phase bias on clean shaded beads with a highlight
//    (tests/imaging/phase_bias.h), RMS on motion-blurred noisy MJPG video, RMS on renders through
//    the curved wall (render/, shading on), and CPU time per localisation.
// --json FILE writes the knob file (docs/formats.md): the sub-pixel method and the
// localisation window (the ROI around each blob, half size in px; `tumbler track` takes it from
// the blob size) against CPU time per frame; --knobs runs only what that file needs.
// Usage: track_accuracy [--quick] [--bias-only] [--methods] [--knobs] [--json FILE]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <sched.h>
#include <time.h>

#include "../tests/imaging/phase_bias.h"
#include "../tests/imaging/synthetic_wall_video.h"
#include "../tests/render/synthetic_frames.h"
#include "cpu_clock.h"
#include "knob_file.h"
#include "tumbler/imaging/tracker.h"
#include "tumbler/render/render.h"
#include "video_decode.h"

namespace {

using namespace tumbler::imaging;
using tumbler::testing::RenderWallFrame;
using tumbler::testing::SyntheticTracer;
using tumbler::testing::SyntheticWallOptions;

const std::array<double, 3> kRgb{210, 50, 40};

double CpuNow() { return tumbler::bench::CpuSeconds(); }

// CRB per axis (px) of x0 for a pixel-integrated Gaussian spot of peak 1, width s, in white
// noise sigma (same units), parameters (x0, y0, A, s, b).
double CramerRao(double s, double sigma) {
  const int n = 31;
  const double c = 15.3;
  auto mu = [&](int x, int y, const Eigen::Matrix<double, 5, 1>& p) {
    const double s2 = std::sqrt(2.0) * p[3];
    const double px = 0.5 * (std::erf((x + 0.5 - p[0]) / s2) - std::erf((x - 0.5 - p[0]) / s2));
    const double py = 0.5 * (std::erf((y + 0.5 - p[1]) / s2) - std::erf((y - 0.5 - p[1]) / s2));
    return p[4] + p[2] * 2 * M_PI * p[3] * p[3] * px * py;
  };
  Eigen::Matrix<double, 5, 1> p;
  p << c, c - 0.2, 1.0, s, 0.0;
  Eigen::Matrix<double, 5, 5> F = Eigen::Matrix<double, 5, 5>::Zero();
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      Eigen::Matrix<double, 5, 1> g;
      for (int k = 0; k < 5; ++k) {
        Eigen::Matrix<double, 5, 1> a = p, b = p;
        a[k] += 1e-6;
        b[k] -= 1e-6;
        g[k] = (mu(x, y, a) - mu(x, y, b)) / 2e-6;
      }
      F += g * g.transpose() / (sigma * sigma);
    }
  return std::sqrt(F.inverse()(0, 0));
}

struct Row {
  std::string kase, method, snr;
  double rate = NAN, false_per_frame = NAN, rms = NAN, bx = NAN, by = NAN, lock = NAN, crb = NAN, ms = NAN, fps = NAN;
  int found = 0;
  // Larger of |bias x|, |bias y| and its 95 % half width (1.96 RMS / sqrt(found)).
  double Bias() const { return std::max(std::abs(bx), std::abs(by)); }
  double BiasCi() const { return found > 1 ? 1.96 * rms / std::sqrt(double(found)) : NAN; }
};

std::string F(double v, const char* fmt = "%.4f") {
  if (std::isnan(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

void Print(const std::vector<Row>& rows) {
  std::printf(
      "| case | method | SNR | det. rate | false/frame | RMS/axis [px] | bias x [px] | bias y [px] | lock [px] | "
      "CRB/axis [px] | RMS/CRB | ms/frame | fps |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", r.kase.c_str(),
                r.method.c_str(), r.snr.c_str(), F(r.rate, "%.3f").c_str(), F(r.false_per_frame, "%.3f").c_str(),
                F(r.rms).c_str(), F(r.bx, "%+.4f").c_str(), F(r.by, "%+.4f").c_str(), F(r.lock).c_str(),
                F(r.crb).c_str(), F(std::isnan(r.crb) ? NAN : r.rms / r.crb, "%.2f").c_str(), F(r.ms, "%.3f").c_str(),
                F(r.fps, "%.1f").c_str());
  }
}

TrackerOptions Options(LocalizeMethod m, double min_radius) {
  TrackerOptions o;
  o.tracer_colors = {kRgb};
  o.localize.method = m;
  o.localize.half_window = 0;
  o.min_radius = min_radius;
  return o;
}

// One accuracy condition: frames with the tracer at random sub-pixel centres. half_window:
// the localisation window (px; 0 = from the blob size; -1 = the case's usual: 5 px for the spot,
// from the blob size for the disk bead).
// cache: keep the rendered frames of this (case, SNR, frames, seed) for the next call (the knob
// rows evaluate several methods and windows on the same frames; the frames are the same either
// way, the random sequence is drawn in the same order).
struct Rendered {
  std::vector<cv::Mat> images;
  std::vector<SyntheticTracer> truth;
};
Row Accuracy(const std::string& kase, LocalizeMethod m, double snr, bool spot, int frames, std::uint32_t seed,
             int half_window = -1, bool cache = false) {
  static std::map<std::tuple<bool, double, int, std::uint32_t>, Rendered> rendered;
  SyntheticWallOptions so;
  so.width = 640;
  so.height = 480;
  so.supersample = 3;
  TrackerOptions to = Options(m, spot ? 1.2 : 3.0);
  if (spot) {
    so.gaussian_spot = true;
    so.spot_sigma = 1.5;
    so.flat_background = 128;
    to.grid_step = 2;
    to.localize.half_window = 5;
    to.localize.sigma_guess = 1.5;
  } else {
    so.bead_radius = 7;
    so.velocity = 2.0;
  }
  if (half_window >= 0) to.localize.half_window = half_window;
  Tracker tracker(to);
  const auto w = tracker.channel_weights_bgr(0);
  const double wnorm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  // SNR = peak (1) / sigma_c, sigma_c = sigma_rgb * |w|.
  so.noise_sigma = std::isinf(snr) ? 0.0 : 1.0 / (snr * wnorm);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  double se = 0, sx = 0, sy = 0, time = 0;
  int found = 0, wrong = 0;
  std::vector<double> bin_sum(10, 0.0);
  std::vector<int> bin_n(10, 0);
  const auto key = std::make_tuple(spot, snr, frames, seed);
  const bool have = cache && rendered.count(key) > 0;
  Rendered& keep = rendered[key];
  for (int f = 0; f < frames; ++f) {
    SyntheticTracer t;
    cv::Mat img;
    if (have) {
      t = keep.truth[f];
      img = keep.images[f];
    } else {
      t.radius = 7;
      t.bgr = cv::Vec3d(kRgb[2], kRgb[1], kRgb[0]);
      // Sub-pixel phase stratified over the frames (pixel-locking check), position random.
      t.x = 100 + std::floor(u(rng) * 440) + (f % 10 + u(rng)) / 10.0;
      t.y = 80 + std::floor(u(rng) * 320) + u(rng);
      img = RenderWallFrame(so, f, {t}, &rng);
      if (cache) {
        keep.truth.push_back(t);
        keep.images.push_back(img);
      }
    }
    const double a = CpuNow();
    const auto dets = tracker.Detect(f, {img.cols, img.rows, img.step[0], img.data});
    time += CpuNow() - a;
    bool ok = false;
    for (const Detection& d : dets) {
      const double ex = d.x - t.x, ey = d.y - t.y;
      if (!ok && std::hypot(ex, ey) < 3.0) {
        ok = true;
        se += ex * ex + ey * ey;
        sx += ex;
        sy += ey;
        const int b = std::min(9, static_cast<int>((t.x - std::floor(t.x)) * 10));
        bin_sum[b] += ex;
        ++bin_n[b];
      } else {
        ++wrong;
      }
    }
    found += ok;
  }
  if (!cache) rendered.erase(key);
  Row r;
  r.kase = kase;
  r.method = ToString(m);
  r.snr = std::isinf(snr) ? "clean" : F(snr, "%.0f");
  r.rate = double(found) / frames;
  r.found = found;
  r.false_per_frame = double(wrong) / frames;
  if (found > 0) {
    r.rms = std::sqrt(se / found / 2);
    r.bx = sx / found;
    r.by = sy / found;
    double lock = 0;
    for (int b = 0; b < 10; ++b)
      if (bin_n[b] > 0) lock = std::max(lock, std::abs(bin_sum[b] / bin_n[b]));
    r.lock = lock;
  }
  if (spot) {
    const double sigma_c = std::sqrt(so.noise_sigma * so.noise_sigma + 1.0 / 12.0) * wnorm;
    r.crb = CramerRao(1.5, sigma_c);
  }
  r.ms = 1e3 * time / frames;
  return r;
}

// Bias and pixel locking with enough samples to resolve 0.01 px: n small frames (48 x 48, the
// same spot, tracker and noise as the accuracy rows), sub-pixel phases stratified in x and y.
// Bias = mean error per axis +- its standard error; pixel locking = amplitude of the
// first harmonic of the x error vs the x phase phi (least squares e = c + A sin 2 pi phi +
// B cos 2 pi phi; sqrt(A^2 + B^2) +- its standard error), the systematic error a
// centroid-like estimator shows as it is pulled toward pixel centres.
void BiasRows(LocalizeMethod m, double snr, int n, std::uint32_t seed) {
  SyntheticWallOptions so;
  so.width = 48;
  so.height = 48;
  so.gaussian_spot = true;
  so.spot_sigma = 1.5;
  so.flat_background = 128;
  TrackerOptions to = Options(m, 1.2);
  to.grid_step = 2;
  to.localize.half_window = 5;
  to.localize.sigma_guess = 1.5;
  Tracker tracker(to);
  const auto w = tracker.channel_weights_bgr(0);
  const double wnorm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  so.noise_sigma = std::isinf(snr) ? 0.0 : 1.0 / (snr * wnorm);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> ex, ey, phx;
  int found = 0;
  for (int f = 0; f < n; ++f) {
    SyntheticTracer t;
    t.bgr = cv::Vec3d(kRgb[2], kRgb[1], kRgb[0]);
    t.x = 23 + (f % 20 + u(rng)) / 20.0;
    t.y = 23 + ((f / 20) % 20 + u(rng)) / 20.0;
    const cv::Mat img = RenderWallFrame(so, f, {t}, &rng);
    const auto dets = tracker.Detect(f, {img.cols, img.rows, img.step[0], img.data});
    for (const Detection& d : dets)
      if (std::hypot(d.x - t.x, d.y - t.y) < 3.0) {
        ex.push_back(d.x - t.x);
        ey.push_back(d.y - t.y);
        phx.push_back(t.x - std::floor(t.x));
        ++found;
        break;
      }
  }
  auto mean_se = [](const std::vector<double>& v, double* se) {
    double s = 0, s2 = 0;
    for (double x : v) s += x;
    const double mean = s / v.size();
    for (double x : v) s2 += (x - mean) * (x - mean);
    *se = std::sqrt(s2 / (v.size() - 1) / v.size());
    return mean;
  };
  double sex = 0, sey = 0;
  const double bx = mean_se(ex, &sex), by = mean_se(ey, &sey);
  Eigen::MatrixXd A(static_cast<Eigen::Index>(ex.size()), 3);
  Eigen::VectorXd b(static_cast<Eigen::Index>(ex.size()));
  for (std::size_t i = 0; i < ex.size(); ++i) {
    A(i, 0) = 1;
    A(i, 1) = std::sin(2 * M_PI * phx[i]);
    A(i, 2) = std::cos(2 * M_PI * phx[i]);
    b(i) = ex[i];
  }
  const Eigen::Vector3d c = A.colPivHouseholderQr().solve(b);
  const double res2 = (A * c - b).squaredNorm() / std::max<Eigen::Index>(1, A.rows() - 3);
  const Eigen::Matrix3d cov = res2 * (A.transpose() * A).inverse();
  const double amp = std::hypot(c[1], c[2]);
  const double amp_se =
      amp > 0 ? std::sqrt((c[1] * c[1] * cov(1, 1) + c[2] * c[2] * cov(2, 2) + 2 * c[1] * c[2] * cov(1, 2))) / amp
              : std::sqrt(cov(1, 1));
  std::printf("| %s | %s | %d | %.3f | %+.4f +- %.4f | %+.4f +- %.4f | %.4f +- %.4f |\n", ToString(m),
              std::isinf(snr) ? "clean" : F(snr, "%.0f").c_str(), n, double(found) / n, bx, sex, by, sey, amp, amp_se);
  std::fflush(stdout);
}

// Throughput: decode-only vs decode + track, best of `reps`.
void Throughput(const std::string& file, const std::string& label, LocalizeMethod m, int reps, std::vector<Row>* rows) {
  double best_decode = 1e30, best_track = 1e30;
  std::int64_t n = 0;
  for (int rep = 0; rep < reps; ++rep) {
    best_decode = std::min(best_decode, tumbler::bench::DecodeOnlySeconds(file, &n));
    {
      VideoSource src(file);
      TrackRunOptions o;
      o.tracker = Options(m, 3.0);
      const double a = CpuNow();
      const TrackResult r = TrackVideo(src, o);
      best_track = std::min(best_track, CpuNow() - a);
      if (rep == 0 && r.sightings.empty()) std::fprintf(stderr, "warning: no sighting in %s\n", file.c_str());
    }
  }
  Row d;
  d.kase = "throughput " + label + " 640x480";
  d.method = "decode only";
  d.ms = 1e3 * best_decode / n;
  d.fps = n / best_decode;
  Row t = d;
  t.method = std::string("decode + track (") + ToString(m) + ")";
  t.ms = 1e3 * best_track / n;
  t.fps = n / best_track;
  Row ratio;
  ratio.kase = d.kase;
  ratio.method = "track/decode fps ratio";
  ratio.rate = t.fps / d.fps;
  rows->push_back(d);
  rows->push_back(t);
  rows->push_back(ratio);
}

// The knob file: method and localisation window, each row an accuracy condition at SNR 10
// (the spot and the disk bead) with its CPU time per frame.
bool WriteKnobs(int frames, const std::string& path) {
  const LocalizeMethod methods[] = {LocalizeMethod::kDisk, LocalizeMethod::kCentroid, LocalizeMethod::kGaussian,
                                    LocalizeMethod::kRadialSymmetry};
  tumbler::bench::KnobFile file("track_accuracy",
                                fmt::format("{} frames of 640x480 per row (Gaussian spot s = 1.5 px; disk "
                                            "beads r = 7 px in a moving packing: {} frames), SNR 10, one core, "
                                            "CPU time of Tracker::Detect",
                                            frames, frames / 4));
  const tumbler::bench::KnobTime time{"CPU time per 640x480 frame (detection + localisation)", "s"};
  auto& m = file.Add("method", "sub-pixel method", "", time);
  m.AddMetric("rms_spot", "RMS error per axis, Gaussian spot s = 1.5 px", "px")
      .AddMetric("bias_spot", "|bias|, the larger axis, Gaussian spot", "px")
      .AddMetric("rms_disk", "RMS error per axis, disk bead r = 7 px in a packing", "px");
  std::printf(
      "\nKnob: sub-pixel method (SNR 10)\n\n| method | RMS spot px | bias spot px | RMS disk px | ms/frame "
      "|\n|---|---|---|---|---|\n");
  for (LocalizeMethod me : methods) {
    const Row sp = Accuracy("spot", me, 10.0, true, frames, 17, -1, true);
    const Row dk = Accuracy("disk", me, 10.0, false, frames / 4, 23, -1, true);
    auto& r = m.Row(ToString(me), 1e-3 * sp.ms)
                  .Set("rms_spot", sp.rms)
                  .Set("bias_spot", sp.Bias(), sp.BiasCi())
                  .Set("rms_disk", dk.rms)
                  .Extra("detection_rate_spot", sp.rate)
                  .Extra("detection_rate_disk", dk.rate);
    if (me == LocalizeOptions{}.method) r.Default();
    std::printf("| %s | %.4f | %.4f +- %.4f | %.4f | %.3f |\n", ToString(me), sp.rms, sp.Bias(), sp.BiasCi(), dk.rms,
                sp.ms);
    std::fflush(stdout);
  }
  const LocalizeMethod m_default = LocalizeOptions{}.method;
  auto& w = file.Add("half_window", fmt::format("localisation window (ROI) half size, {} method", ToString(m_default)),
                     "px", time);
  w.AddMetric("rms_disk", "RMS error per axis, disk bead r = 7 px in a packing", "px")
      .AddMetric("bias_disk", "|bias|, the larger axis, disk bead", "px")
      .AddMetric("rms_spot", "RMS error per axis, Gaussian spot s = 1.5 px", "px");
  std::printf(
      "\nKnob: localisation window, %s (SNR 10)\n\n| half window | RMS disk px | bias disk px | RMS spot px | ms/frame "
      "|\n|---|---|---|---|---|\n",
      ToString(m_default));
  for (int h : {3, 4, 6, 8, 12, 0}) {
    const Row dk = Accuracy("disk", m_default, 10.0, false, frames / 4, 23, h, true);
    const Row sp = Accuracy("spot", m_default, 10.0, true, frames, 17, h, true);
    const std::string label = h == 0 ? "from blob size" : std::to_string(h) + " px";
    auto& r = w.Row(label, 1e-3 * dk.ms)
                  .Set("rms_disk", dk.rms)
                  .Set("bias_disk", dk.Bias(), dk.BiasCi())
                  .Set("rms_spot", sp.rms)
                  .Extra("detection_rate_disk", dk.rate);
    if (h == 0) r.Default().Note("what tumbler track uses");
    std::printf("| %s | %.4f | %.4f +- %.4f | %.4f | %.3f |\n", label.c_str(), dk.rms, dk.Bias(), dk.BiasCi(), sp.rms,
                dk.ms);
    std::fflush(stdout);
  }
  return path.empty() || file.Write(path);
}

// --- The method table -------------------------------------------------------------------------

struct MethodRow {
  LocalizeMethod method;
  tumbler::testing::PhaseStats clean;  // clean shaded beads with a highlight
  double rms_blur = NAN;               // motion-blurred (5 px) noisy MJPG, px per axis
  int blur_found = 0, blur_total = 0;
  double rms_render = NAN;  // renders through the curved wall, px per axis
  int render_found = 0, render_total = 0;
  double us_per_localisation = NAN;  // CPU microseconds per LocalizeSpot call
};

// RMS per axis of Tracker::Detect against the tracer's centre over the frames of a video file.
double VideoRms(const std::string& file, const std::vector<cv::Point2d>& truth, LocalizeMethod m, int* found) {
  TrackerOptions to = Options(m, 3.0);
  Tracker tracker(to);
  VideoSource src(file);
  VideoFrame f;
  double se = 0;
  *found = 0;
  while (src.Next(&f)) {
    const cv::Point2d t = truth[static_cast<std::size_t>(f.index)];
    for (const Detection& d : tracker.Detect(f.index, f.image))
      if (std::hypot(d.x - t.x, d.y - t.y) < 3.0) {
        se += (d.x - t.x) * (d.x - t.x) + (d.y - t.y) * (d.y - t.y);
        ++*found;
        break;
      }
  }
  return *found ? std::sqrt(se / (2.0 * *found)) : NAN;
}

// Motion-blurred shaded beads with a highlight, blur 5 px along y (the wall's motion), Gaussian
// blur 0.7 px, noise 3 grey levels, written as MJPG (lossy) and read back.
std::vector<cv::Point2d> BlurredVideo(const std::string& file, int frames) {
  SyntheticWallOptions so = tumbler::testing::ShadedBeadsWithHighlight();
  so.width = 160;
  so.height = 120;
  so.supersample = 4;
  so.motion_blur = 5.0;
  so.blur_sigma = 0.7;
  so.noise_sigma = 3.0;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<cv::Mat> video;
  std::vector<cv::Point2d> truth;
  for (int f = 0; f < frames; ++f) {
    SyntheticTracer t;
    t.radius = 7;
    t.bgr = cv::Vec3d(kRgb[2], kRgb[1], kRgb[0]);
    t.x = 40 + 80 * u(rng);
    t.y = 30 + 60 * u(rng);
    video.push_back(RenderWallFrame(so, f, {t}, &rng));
    truth.emplace_back(t.x, t.y);
  }
  tumbler::testing::WriteVideo(file, "MJPG", 30.0, video);
  return truth;
}

// The default wall camera (320 x 240) through the 3 mm shell, beads shaded, the tracer at
// `n` wall points over the view; RMS against the camera model's pixel of its centre.
double RenderRms(LocalizeMethod m, int n, int* found) {
  namespace r = tumbler::render;
  r::WallViewOptions o;
  const double ri = 0.02, d = 0.002;
  o.camera = r::DefaultWallCamera(ri, 0.003, 320, 240);
  o.effects.shading = true;
  const r::WallRenderer renderer(o);
  TrackerOptions to = Options(m, 3.0);
  to.tracer_colors = {{215, 55, 45}};
  Tracker tracker(to);
  double se = 0;
  *found = 0;
  for (int k = 0; k < n; ++k) {
    const double z = -0.008 + 0.016 * ((k * 0.618034) - std::floor(k * 0.618034));
    const double phi = -0.3 + 0.6 * ((k * 0.754878) - std::floor(k * 0.754878));
    tumbler::Frame f;
    r::testing::WallLayer(&f, ri, d, 0.014, 0.9, z, phi);
    r::TracerTruth t;
    const tumbler::calibration::Raster img = renderer.Render(f, k, &t);
    if (!t.visible) continue;
    const BgrView v{img.width, img.height, static_cast<std::size_t>(img.width) * 3, img.data.data()};
    for (const Detection& det : tracker.Detect(k, v))
      if (std::hypot(det.x - t.x, det.y - t.y) < 3.0) {
        se += (det.x - t.x) * (det.x - t.x) + (det.y - t.y) * (det.y - t.y);
        ++*found;
        break;
      }
  }
  return *found ? std::sqrt(se / (2.0 * *found)) : NAN;
}

// CPU time of LocalizeSpot alone on the tracer channel of a clean shaded bead.
double MicrosPerLocalisation(LocalizeMethod m, int reps) {
  SyntheticWallOptions so = tumbler::testing::ShadedBeadsWithHighlight();
  so.width = 64;
  so.height = 64;
  SyntheticTracer t;
  t.radius = 7;
  t.bgr = cv::Vec3d(40, 50, 210);
  t.x = 31.37;
  t.y = 32.61;
  std::mt19937 rng(3);
  const cv::Mat img = RenderWallFrame(so, 0, {t}, &rng);
  Tracker tracker(Options(m, 3.0));
  const auto w = tracker.channel_weights_bgr(0);
  std::vector<float> ch(static_cast<std::size_t>(img.cols) * img.rows);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const std::uint8_t* p = img.ptr<std::uint8_t>(y) + 3 * x;
      ch[static_cast<std::size_t>(y) * img.cols + x] = static_cast<float>(w[0] * p[0] + w[1] * p[1] + w[2] * p[2]);
    }
  const FloatView fv{img.cols, img.rows, img.cols, ch.data()};
  LocalizeOptions lo;
  lo.method = m;
  lo.half_window = 11;  // what the tracker takes for a 14 px bead (half its blob + 3)
  lo.sigma_guess = 7 / 1.3;
  double sink = 0;
  const double a = CpuNow();
  for (int k = 0; k < reps; ++k)
    sink += LocalizeSpot(fv, Eigen::Vector2d(31.0 + 0.001 * (k % 7), 33.0), lo).position.x();
  const double s = CpuNow() - a;
  if (sink == 1234.5) std::printf(" ");
  return 1e6 * s / reps;
}

std::vector<MethodRow> MethodTable(bool quick) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "tumbler_track_methods";
  std::filesystem::create_directories(dir);
  const std::string blurred = (dir / "blurred.avi").string();
  const std::vector<cv::Point2d> truth = BlurredVideo(blurred, quick ? 60 : 200);
  std::vector<MethodRow> rows;
  for (LocalizeMethod m :
       {LocalizeMethod::kDisk, LocalizeMethod::kCentroid, LocalizeMethod::kGaussian, LocalizeMethod::kRadialSymmetry}) {
    MethodRow r;
    r.method = m;
    r.clean = tumbler::testing::MeasurePhaseBias(m, tumbler::testing::ShadedBeadsWithHighlight(), 1);
    r.blur_total = static_cast<int>(truth.size());
    r.rms_blur = VideoRms(blurred, truth, m, &r.blur_found);
    r.render_total = quick ? 12 : 40;
    r.rms_render = RenderRms(m, r.render_total, &r.render_found);
    r.us_per_localisation = MicrosPerLocalisation(m, quick ? 200 : 2000);
    rows.push_back(r);
  }
  return rows;
}

void PrintMethodTable(const std::vector<MethodRow>& rows) {
  std::printf("Localisation methods against the bead's geometric centre (one core, process CPU time):\n\n");
  std::printf(
      "| method | clean shaded + highlight: RMS/axis [px] | worst-phase bias [px] | max error [px] | "
      "blurred MJPG: RMS/axis [px] (found) | curved-wall render: RMS/axis [px] (found) | us/localisation |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const MethodRow& r : rows)
    std::printf("| %s | %.4f | %.4f | %.4f | %.4f (%d/%d) | %.4f (%d/%d) | %.1f |\n", ToString(r.method), r.clean.rms,
                r.clean.worst_bias, r.clean.max_error, r.rms_blur, r.blur_found, r.blur_total, r.rms_render,
                r.render_found, r.render_total, r.us_per_localisation);
  std::printf(
      "\nGoals: clean RMS <= 0.06 px and |bias| <= 0.02 px at any phase; blurred lossy RMS <= 0.12 px; "
      "renders through the wall <= 0.1 px.\n\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, bias_only = false, methods_only = false, knobs_only = false;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[i], "--bias-only"))
      bias_only = true;
    else if (!std::strcmp(argv[i], "--methods"))
      methods_only = true;
    else if (!std::strcmp(argv[i], "--knobs"))
      knobs_only = true;
    else if (!std::strcmp(argv[i], "--json") && i + 1 < argc)
      json_path = argv[++i];
    else {
      std::fprintf(stderr, "usage: track_accuracy [--quick] [--bias-only] [--methods] [--knobs] [--json FILE]\n");
      return 2;
    }
  }
  // One core for everything (decode threads included).
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(0, &set);
  sched_setaffinity(0, sizeof set, &set);
  cv::setNumThreads(1);

  if (methods_only) {
    PrintMethodTable(MethodTable(quick));
    return 0;
  }
  const int frames = quick ? 60 : 160;
  std::vector<Row> rows;
  const LocalizeMethod methods[] = {LocalizeMethod::kDisk, LocalizeMethod::kCentroid, LocalizeMethod::kGaussian,
                                    LocalizeMethod::kRadialSymmetry};
  if (!json_path.empty() || knobs_only) {
    if (!WriteKnobs(frames, json_path)) return 2;
    if (knobs_only) return 0;
  }
  if (!bias_only) {
    for (double snr : {double(INFINITY), 50.0, 20.0, 10.0, 6.0, 4.0})
      for (LocalizeMethod m : methods) rows.push_back(Accuracy("gaussian spot s=1.5px", m, snr, true, frames, 17));
    for (double snr : {double(INFINITY), 10.0})
      for (LocalizeMethod m : methods)
        rows.push_back(Accuracy("disk bead r=7px in packing", m, snr, false, frames / 4, 23));

    // Throughput videos.
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "tumbler_track_bench";
    std::filesystem::create_directories(dir);
    SyntheticWallOptions so;
    so.width = 640;
    so.height = 480;
    so.bead_radius = 8;
    so.supersample = 2;
    so.velocity = 3.0;
    so.noise_sigma = 3;
    const int nf = quick ? 60 : 150;
    std::vector<cv::Mat> video;
    std::mt19937 rng(5);
    for (int f = 0; f < nf; ++f) {
      SyntheticTracer t;
      t.radius = 8;
      t.bgr = cv::Vec3d(kRgb[2], kRgb[1], kRgb[0]);
      t.x = 320.3;
      t.y = 20 + 3.0 * (f % 140);
      video.push_back(RenderWallFrame(so, f, {t}, &rng));
    }
    const std::string mjpg = (dir / "bench.avi").string(), ffv1 = (dir / "bench.mkv").string();
    tumbler::testing::WriteVideo(mjpg, "MJPG", 30.0, video);
    tumbler::testing::WriteVideo(ffv1, "FFV1", 30.0, video);
    video.clear();
    Throughput(mjpg, "MJPG", LocalizeMethod::kGaussian, 3, &rows);
    Throughput(mjpg, "MJPG", LocalizeMethod::kRadialSymmetry, 3, &rows);
    Throughput(ffv1, "FFV1", LocalizeMethod::kGaussian, 3, &rows);
    Print(rows);
  }
  std::printf("\nBias and pixel locking (48x48 frames, Gaussian spot s = 1.5 px, phases stratified):\n\n");
  std::printf("| method | SNR | frames | det. rate | bias x [px] | bias y [px] | locking amplitude x [px] |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  const int nb = quick ? 1000 : 4000;
  for (double snr : {double(INFINITY), 10.0, 4.0})
    for (LocalizeMethod m : methods) BiasRows(m, snr, std::isinf(snr) ? nb / 4 : nb, 29);
  return 0;
}
