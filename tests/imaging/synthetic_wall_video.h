#pragma once
// Test support: synthetic wall-camera frames with a KNOWN tracer position.
//
// A frame is a hexagonal packing of grey beads (shaded disks, brightness varying bead to bead)
// translating along +y with the wall, and tracers of another colour at given sub-pixel
// centres. Anti-aliasing by supersampling (ss x ss samples per pixel). Optional: a Gaussian
// spot tracer instead of a disk (analytic, pixel-integrated with erf, for the Cramer-Rao
// comparison), white Gaussian noise of known sigma per channel, Gaussian blur, motion blur
// along y (a box of length L px: every bead and the tracer move together, so the blur of the
// frame is the convolution of the still frame with that box, centred on the exposure middle),
// uneven illumination (a multiplicative ramp across x), glare spots (saturated white disks), an
// off-centre specular highlight on every bead (the colour mixed toward white).
// The tracer's truth is its disk's geometric centre (x, y).
// Pixel convention (OpenCV): the centre of pixel (i, j) is (x, y) = (i, j).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "tumbler/core/hash01.h"

namespace tumbler::testing {

struct SyntheticTracer {
  double x = 0, y = 0;         // centre, px (OpenCV convention)
  double radius = 7.0;         // disk radius, px
  cv::Vec3d bgr{40, 50, 210};  // colour at full brightness (B, G, R)
};

struct Glare {
  double x = 0, y = 0, radius = 4.0;  // px
};

struct SyntheticWallOptions {
  int width = 320;
  int height = 240;
  double bead_radius = 7.0;        // px
  double spacing = 2.05;           // centre distance / radius... in radii
  double velocity = 2.0;           // px per frame along +y
  double bead_grey = 150.0;        // mean grey level of a bead (0..255)
  double bead_grey_spread = 25.0;  // +- range of the bead-to-bead grey level
  double gap_grey = 35.0;          // between the beads
  int supersample = 4;             // samples per pixel along each axis
  bool gaussian_spot = false;      // tracer as an analytic Gaussian spot on a flat background
  double spot_sigma = 1.5;         // px
  double flat_background = 128.0;  // grey level of the flat background (gaussian_spot mode)
  bool beads = true;               // false: no bead packing (flat background)
  double noise_sigma = 0.0;        // white noise per channel (0..255 units)
  double blur_sigma = 0.0;         // Gaussian blur, px
  double motion_blur = 0.0;        // box length along y, px
  double illumination_ramp = 0.0;  // brightness x-ramp: factor 1 - ramp/2 at x = 0 .. 1 + ramp/2
  // Specular highlight on every bead (tracer and grey): the colour mixed toward white by
  // highlight x exp(-q^2 / (2 highlight_size^2)), q = distance in radii from the point
  // highlight_offset radii up-left of the centre (the light's reflection; 0 = none).
  double highlight = 0.0;
  double highlight_offset = 0.35;  // radii, along (-1, -1) / sqrt(2)
  double highlight_size = 0.2;     // radii (Gaussian sigma)
  std::vector<Glare> glare;
};

// A bead's colour `c` at (u, v) radii from its centre, with the specular highlight.
inline cv::Vec3d Highlight(const SyntheticWallOptions& o, const cv::Vec3d& c, double u, double v) {
  if (o.highlight <= 0) return c;
  const double h = o.highlight_offset / std::sqrt(2.0);
  const double q2 = ((u + h) * (u + h) + (v + h) * (v + h)) / (o.highlight_size * o.highlight_size);
  const double m = o.highlight * std::exp(-0.5 * q2);
  return c + (cv::Vec3d(255, 255, 255) - c) * m;
}

// The Gaussian-spot frames: a flat background with each tracer a pixel-integrated Gaussian.
inline void AddGaussianSpots(const SyntheticWallOptions& o, const std::vector<SyntheticTracer>& tracers, cv::Mat& acc) {
  acc.setTo(cv::Scalar::all(o.flat_background));
  for (const SyntheticTracer& t : tracers) {
    const double grey = o.flat_background;
    const double s2 = std::sqrt(2.0) * o.spot_sigma;
    for (int y = 0; y < o.height; ++y) {
      const double py = 0.5 * (std::erf((y + 0.5 - t.y) / s2) - std::erf((y - 0.5 - t.y) / s2));
      if (py < 1e-12) continue;
      for (int x = 0; x < o.width; ++x) {
        const double px = 0.5 * (std::erf((x + 0.5 - t.x) / s2) - std::erf((x - 0.5 - t.x) / s2));
        // Peak of the continuous profile = 1 (the tracer colour); pixel integral of it.
        const double mu = px * py * 2 * M_PI * o.spot_sigma * o.spot_sigma;
        cv::Vec3d& p = acc.at<cv::Vec3d>(y, x);
        for (int c = 0; c < 3; ++c) p[c] += mu * (t.bgr[c] - grey);
      }
    }
  }
}

// The grey bead lattice (moving with the wall by `shift` along y) at sub-pixel (px, py); false
// where the point falls between beads (c unchanged).
inline bool LatticeColour(const SyntheticWallOptions& o, double px, double py, double shift, cv::Vec3d* c) {
  const double a = o.spacing * o.bead_radius;  // lattice constant along x
  const double row = a * std::sqrt(3.0) / 2;   // row spacing along y
  const double ly = py - shift;
  const long j0 = static_cast<long>(std::floor(ly / row));
  double best = 1e30;
  long bi = 0, bj = 0;
  for (long j = j0 - 1; j <= j0 + 2; ++j) {
    const double off = (j & 1) ? a / 2 : 0.0;
    const long i = static_cast<long>(std::lround((px - off) / a));
    for (long ii = i - 1; ii <= i + 1; ++ii) {
      const double dx = px - (ii * a + off), dy = ly - j * row;
      const double d2 = dx * dx + dy * dy;
      if (d2 < best) {
        best = d2;
        bi = ii;
        bj = j;
      }
    }
  }
  const double r2 = best / (o.bead_radius * o.bead_radius);
  if (!(r2 < 1)) return false;
  const double g = o.bead_grey + o.bead_grey_spread * (2 * Hash01(bi, bj) - 1);
  const double shade = 0.55 + 0.45 * std::sqrt(1 - r2);
  const double off = (bj & 1) ? a / 2 : 0.0;
  *c = Highlight(o, cv::Vec3d(g, g, g) * shade, (px - (bi * a + off)) / o.bead_radius, (ly - bj * row) / o.bead_radius);
  return true;
}

// Renders frame `frame` (the lattice offset is velocity * frame) with the tracers.
inline cv::Mat RenderWallFrame(const SyntheticWallOptions& o, int frame, const std::vector<SyntheticTracer>& tracers,
                               std::mt19937* rng) {
  cv::Mat acc(o.height, o.width, CV_64FC3, cv::Scalar::all(0));
  const double shift = o.velocity * frame;
  const int ss = std::max(1, o.supersample);
  if (o.gaussian_spot) {
    AddGaussianSpots(o, tracers, acc);
  } else {
    for (int y = 0; y < o.height; ++y) {
      for (int x = 0; x < o.width; ++x) {
        cv::Vec3d sum(0, 0, 0);
        for (int sy = 0; sy < ss; ++sy) {
          for (int sx = 0; sx < ss; ++sx) {
            const double px = x - 0.5 + (sx + 0.5) / ss, py = y - 0.5 + (sy + 0.5) / ss;
            cv::Vec3d c(o.gap_grey, o.gap_grey, o.gap_grey);
            bool done = false;
            for (const SyntheticTracer& t : tracers) {
              const double r2 = ((px - t.x) * (px - t.x) + (py - t.y) * (py - t.y)) / (t.radius * t.radius);
              if (r2 < 1) {
                const double shade = 0.55 + 0.45 * std::sqrt(1 - r2);
                c = Highlight(o, t.bgr * shade, (px - t.x) / t.radius, (py - t.y) / t.radius);
                done = true;
                break;
              }
            }
            if (!done && o.beads) {
              LatticeColour(o, px, py, shift, &c);
            } else if (!done) {
              c = cv::Vec3d(o.flat_background, o.flat_background, o.flat_background);
            }
            sum += c;
          }
        }
        acc.at<cv::Vec3d>(y, x) = sum / double(ss * ss);
      }
    }
  }
  if (o.motion_blur > 0) {
    // Box of length L centred on 0 along y, with fractional end taps.
    const double L = o.motion_blur;
    const int h = static_cast<int>(std::ceil(L / 2));
    cv::Mat k(2 * h + 1, 1, CV_64F, cv::Scalar(0));
    for (int i = -h; i <= h; ++i) {
      const double lo = std::max(i - 0.5, -L / 2), hi = std::min(i + 0.5, L / 2);
      k.at<double>(i + h) = std::max(0.0, hi - lo) / L;
    }
    cv::filter2D(acc, acc, -1, k, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  }
  if (o.blur_sigma > 0) cv::GaussianBlur(acc, acc, cv::Size(0, 0), o.blur_sigma);
  if (o.illumination_ramp != 0) {
    for (int y = 0; y < o.height; ++y)
      for (int x = 0; x < o.width; ++x)
        acc.at<cv::Vec3d>(y, x) *= 1 + o.illumination_ramp * (x / double(o.width - 1) - 0.5);
  }
  for (const Glare& g : o.glare)
    cv::circle(acc, cv::Point(int(g.x), int(g.y)), int(g.radius), cv::Scalar::all(255), -1, cv::LINE_AA);
  if (o.noise_sigma > 0 && rng) {
    std::normal_distribution<double> n(0, o.noise_sigma);
    for (int y = 0; y < o.height; ++y)
      for (int x = 0; x < o.width; ++x) {
        cv::Vec3d& p = acc.at<cv::Vec3d>(y, x);
        for (int c = 0; c < 3; ++c) p[c] += n(*rng);
      }
  }
  cv::Mat out;
  acc.convertTo(out, CV_8UC3);  // rounds and saturates
  return out;
}

// A tracer path: visible in frames [first, last], moving with the wall (velocity along y).
struct TracerPass {
  int first = 0, last = 0;
  double x = 0, y0 = 0;  // position at frame `first`, px
};

inline std::vector<SyntheticTracer> TracersAt(const std::vector<TracerPass>& passes, int frame, double velocity,
                                              const SyntheticTracer& look) {
  std::vector<SyntheticTracer> out;
  for (const TracerPass& p : passes) {
    if (frame < p.first || frame > p.last) continue;
    SyntheticTracer t = look;
    t.x = p.x;
    t.y = p.y0 + velocity * (frame - p.first);
    out.push_back(t);
  }
  return out;
}

// Writes a video; returns false if the codec is unavailable.
inline bool WriteVideo(const std::string& path, const std::string& fourcc, double fps,
                       const std::vector<cv::Mat>& frames) {
  if (frames.empty()) return false;
  cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]), fps,
                    frames[0].size(), true);
  if (!w.isOpened()) return false;
  for (const cv::Mat& f : frames) w.write(f);
  return true;
}

}  // namespace tumbler::testing
