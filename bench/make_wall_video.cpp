// make_wall_video: renders a short wall-camera video of a spherical tumbler with a KNOWN tracer
// history, through the refracting acrylic shell (tumbler::calibration::WallCamera), and writes
//   OUT/wall.mp4         the video (H.264, 30 fps)
//   OUT/wallcam.json     the wall camera (intrinsics, pose, shell) to pass to `tumbler track`
//   OUT/truth.csv        per frame: frame, visible, x, y (px, OpenCV convention), z (m), phi (rad)
//   OUT/truth.json       parameters, the sightings (cycle, z) and the true passes (z, dz, n)
// It does not call the `tumbler` command; it links the libraries for the camera model and the
// free-surface level only. Usage: make_wall_video OUT_DIR
//
// Scene: D = 14 cm sphere (inner), 3 mm acrylic, n = 1.49, fill 30 %, 10 rpm; beads of 3 mm in
// a hexagonal packing on the wall rotating rigidly with it (solid-body rotation in the fixed
// bed); one red tracer bead seen in cycles 0, 1 and 3 at known axial positions z_k. The
// tracer crosses phi = 0 (straight above the camera) at t_k; t_{k+1} - t_k = T (tau/T(z_k) +
// tau/T(z_{k+1}))/2 with tau/T = 1/2 + asin(h/r(z))/pi (paper Sec. II).
// Rendering: the wall point (z, phi) of 3 x 3 sub-samples per pixel is traced once through
// the shell; a frame colours each sub-sample from the bead pattern at (z, r(z) (phi - w t)).
// The truth pixel of the tracer is PixelFromWall of its centre (the image of the small disk is
// centred on it to ~0.01 px).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/hash01.h"

namespace {

using tumbler::Hash01;
using tumbler::calibration::Intrinsics;
using tumbler::calibration::Shell;
using tumbler::calibration::WallCamera;

constexpr double kPi = std::numbers::pi;

// Wall points of the 3 x 3 sub-samples of every pixel (traced once through the shell).
struct Sample {
  bool ok;
  float z, phi;
};
std::vector<Sample> TraceWall(const WallCamera& cam, int W, int H, int kSub) {
  std::vector<Sample> map(static_cast<std::size_t>(W) * H * kSub * kSub);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int sy = 0; sy < kSub; ++sy)
        for (int sx = 0; sx < kSub; ++sx) {
          const Eigen::Vector2d px(x - 0.5 + (sx + 0.5) / kSub, y - 0.5 + (sy + 0.5) / kSub);
          const auto hit = cam.WallFromPixel(px);
          map[((static_cast<std::size_t>(y) * W + x) * kSub + sy) * kSub + sx] = {
              hit.ok(), static_cast<float>(hit.wall.z), static_cast<float>(hit.wall.phi)};
        }
  return map;
}

// The beads on the wall, rotating rigidly with it: a hexagonal packing (spacing a, rows `row`
// apart, radius rb) of grey beads, the tracer at (zt, phit) when in the bed, under uneven light.
struct BeadPattern {
  double Ri = 0, omega = 0, a = 0, row = 0, rb = 0;
  int W = 0, H = 0;
  bool in_bed = false;
  double zt = 0, phit = 0;
  cv::Vec3d tracer_bgr{45, 55, 215}, gap{30, 30, 30};

  // The colour of sub-sample m of pixel (x, y) at time t.
  cv::Vec3d Colour(const Sample& m, double t, int x, int y) const {
    cv::Vec3d c(8, 8, 8);  // outside the tumbler
    if (m.ok) {
      const double r = std::sqrt(Ri * Ri - double(m.z) * m.z);
      const double u = r * (m.phi - omega * t);  // arc length in the rotating frame
      c = gap;
      bool tracer = false;
      if (in_bed) {
        const double ut = r * (phit - omega * t);
        const double d2 = (m.z - zt) * (m.z - zt) + (u - ut) * (u - ut);
        if (d2 < rb * rb) {
          c = tracer_bgr * (0.55 + 0.45 * std::sqrt(1 - d2 / (rb * rb)));
          tracer = true;
        }
      }
      if (!tracer) {
        const long j0 = static_cast<long>(std::floor(u / row));
        double best = 1e30;
        long bi = 0, bj = 0;
        for (long j = j0 - 1; j <= j0 + 2; ++j) {
          const double off = (j & 1) ? a / 2 : 0.0;
          const long i = std::lround((m.z - off) / a);
          for (long ii = i - 1; ii <= i + 1; ++ii) {
            const double dz = m.z - (ii * a + off), du = u - j * row;
            if (dz * dz + du * du < best) {
              best = dz * dz + du * du;
              bi = ii;
              bj = j;
            }
          }
        }
        if (best < rb * rb) {
          const double g = 150 + 30 * (2 * Hash01(bi, bj) - 1);
          c = cv::Vec3d(g, g, g) * (0.55 + 0.45 * std::sqrt(1 - best / (rb * rb)));
        }
      }
      // Uneven light: brighter in the middle of the image.
      const double ill = 1.0 - 0.25 * ((x - W / 2.0) * (x - W / 2.0) + (y - H / 2.0) * (y - H / 2.0)) / (W * W / 4.0);
      c *= ill;
    }
    return c;
  }
};

// truth.json: the parameters, the cycles (z, crossing time, seen) and the true passes.
void WriteTruthJson(const std::filesystem::path& file, int kFrames, double fps, int W, int H, double rpm, double fill,
                    double inner_diameter, double bead_d, double h, int visible_frames,
                    const std::vector<double>& z_cycle, const std::vector<bool>& seen,
                    const std::vector<double>& t_cross) {
  std::ofstream js(file);
  js << "{\n  \"generator\": \"bench/make_wall_video.cpp\",\n"
     << "  \"frames\": " << kFrames << ", \"fps\": " << fps << ", \"width\": " << W << ", \"height\": " << H << ",\n"
     << "  \"rpm\": " << rpm << ", \"fill\": " << fill << ", \"inner_diameter_m\": " << inner_diameter
     << ", \"bead_diameter_m\": " << bead_d << ", \"level_m\": " << h << ",\n"
     << "  \"tracer_rgb\": [215, 55, 45],\n  \"visible_frames\": " << visible_frames << ",\n  \"cycles\": [";
  for (std::size_t c = 0; c < z_cycle.size(); ++c)
    js << (c ? ", " : "") << "{\"cycle\": " << c << ", \"z\": " << z_cycle[c] << ", \"t_cross\": " << t_cross[c]
       << ", \"seen\": " << (seen[c] && t_cross[c] < kFrames / fps ? "true" : "false") << "}";
  js << "],\n  \"passes\": [";
  int prev = -1;
  bool first = true;
  for (std::size_t c = 0; c < z_cycle.size(); ++c) {
    if (!seen[c] || t_cross[c] >= kFrames / fps) continue;
    if (prev >= 0) {
      const int n = static_cast<int>(c) - prev;
      js << (first ? "" : ", ") << "{\"z\": " << z_cycle[prev] << ", \"dz\": " << (z_cycle[c] - z_cycle[prev]) / n
         << ", \"n_passes\": " << n << "}";
      first = false;
    }
    prev = static_cast<int>(c);
  }
  js << "]\n}\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_wall_video OUT_DIR\n");
    return 2;
  }
  const std::filesystem::path out = argv[1];
  std::filesystem::create_directories(out);

  const int W = 320, H = 240, kFrames = 250, kSub = 3;
  const double fps = 30.0, rpm = 10.0, fill = 0.30, bead_d = 0.003;
  Shell shell;
  shell.inner_radius = 0.07;
  shell.thickness = 0.003;
  shell.refractive_index = 1.49;
  Intrinsics k = Intrinsics::Ideal(W, H, 230.0);
  k.distortion = {-0.05, 0.0, 0.0, 0.0, 0.0};
  const WallCamera cam = WallCamera::BelowSphere(k, shell, 0.06);
  const double Ri = shell.inner_radius, omega = rpm * 2 * kPi / 60, T = 60 / rpm;

  const tumbler::FreeSurface surf =
      tumbler::SolveFreeSurface(tumbler::Tumbler::Sphere(2 * Ri), tumbler::FreeSurfaceOptions{fill, 2});
  const double h = surf.level;
  auto tau = [&](double z) { return T * (0.5 + std::asin(h / std::sqrt(Ri * Ri - z * z)) / kPi); };

  // Tracer history: axial position in each cycle; seen in some cycles only.
  const std::vector<double> z_cycle = {-0.0100, -0.0080, -0.0050, -0.0040, -0.0010, 0.0};
  const std::vector<bool> seen = {true, true, false, true, false, false};
  std::vector<double> t_cross(z_cycle.size());
  t_cross[0] = 0.55;  // s
  for (std::size_t c = 1; c < z_cycle.size(); ++c)
    t_cross[c] = t_cross[c - 1] + 0.5 * (tau(z_cycle[c - 1]) + tau(z_cycle[c]));

  const std::vector<Sample> map = TraceWall(cam, W, H, kSub);

  const double a = bead_d * 1.03, row = a * std::sqrt(3.0) / 2, rb = bead_d / 2;
  // H.264 (lossy, 4:2:0 chroma: what many cameras write) keeps the sample under 2 MB.
  cv::VideoWriter writer((out / "wall.mp4").string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('a', 'v', 'c', '1'), fps,
                         cv::Size(W, H), true);
  if (!writer.isOpened()) {
    std::fprintf(stderr, "make_wall_video: cannot open the H.264 writer (FFmpeg with libx264)\n");
    return 1;
  }
  std::ofstream csv(out / "truth.csv");
  csv << "# frame, visible, x_px, y_px, z_m, phi_rad (tracer centre; pixel = PixelFromWall of it)\n";
  csv << "frame,visible,x,y,z,phi\n";
  std::mt19937 rng(2024);
  std::normal_distribution<double> noise(0, 2.5);
  BeadPattern pattern;
  pattern.Ri = Ri;
  pattern.omega = omega;
  pattern.a = a;
  pattern.row = row;
  pattern.rb = rb;
  pattern.W = W;
  pattern.H = H;
  int visible_frames = 0;
  for (int f = 0; f < kFrames; ++f) {
    const double t = f / fps;
    // The tracer: the cycle whose crossing is nearest; visible if seen in that cycle.
    int cyc = 0;
    for (std::size_t c = 0; c < t_cross.size(); ++c)
      if (std::abs(t - t_cross[c]) < std::abs(t - t_cross[cyc])) cyc = static_cast<int>(c);
    const double zt = z_cycle[cyc], phit = omega * (t - t_cross[cyc]);
    const bool in_bed = seen[cyc] && std::abs(phit) < 0.6;
    pattern.in_bed = in_bed;
    pattern.zt = zt;
    pattern.phit = phit;
    cv::Mat img(H, W, CV_8UC3);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        cv::Vec3d sum(0, 0, 0);
        for (int s = 0; s < kSub * kSub; ++s) {
          const Sample& m = map[(static_cast<std::size_t>(y) * W + x) * kSub * kSub + s];
          sum += pattern.Colour(m, t, x, y);
        }
        sum /= double(kSub * kSub);
        cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
        for (int ch = 0; ch < 3; ++ch) p[ch] = cv::saturate_cast<std::uint8_t>(sum[ch] + noise(rng));
      }
    writer.write(img);
    bool vis = false;
    Eigen::Vector2d px(0, 0);
    if (in_bed) {
      const auto back = cam.PixelFromWall(zt, phit);
      if (back.ok() && back.pixel.x() >= 0 && back.pixel.x() <= W - 1 && back.pixel.y() >= 0 &&
          back.pixel.y() <= H - 1) {
        vis = true;
        px = back.pixel;
        ++visible_frames;
      }
    }
    csv << f << ',' << (vis ? 1 : 0) << ',' << px.x() << ',' << px.y() << ',' << (vis ? zt : 0.0) << ','
        << (vis ? phit : 0.0) << '\n';
  }
  writer.release();
  std::ofstream(out / "wallcam.json") << tumbler::calibration::WallCameraToJson(cam) << "\n";

  WriteTruthJson(out / "truth.json", kFrames, fps, W, H, rpm, fill, 2 * Ri, bead_d, h, visible_frames, z_cycle, seen,
                 t_cross);
  std::printf("make_wall_video: %d frames, tracer visible in %d, level h = %.5f m -> %s\n", kFrames, visible_frames, h,
              out.string().c_str());
  return 0;
}
