#pragma once
// Synthetic test images with known truth, drawn with OpenCV (header-only; used by the
// calibration/imaging/cli tests and the benchmarks until the renderer of the simulation side
// replaces them):
//  - RenderTopView: a top view of a tumbler: background, shell disk with a bright rim, the free
//    surface (an ellipse) packed with disk-shaped beads of two shades; bead i is light with
//    probability floor + (peak - floor) exp(-(a_i - centre)^2 / (2 sigma^2)) (a = coordinate
//    along the axis), so the light-fraction profile is that Gaussian: its centre is the truth.
//    Optional uneven illumination (linear gradient + vignetting), a saturated glare spot, noise.
//  - RenderSection: a gelatin cross section: a circle (the cut shell) filled with gelatin; below
//    the free-surface row, beads in gelatin, light where the bead centre lies inside the band
//    [left(y), right(y)] (a known deformation with depth), dark elsewhere; the label mask
//    (0 outside, 1 gelatin, 2 dark, 3 light) drawn with the same disks.
//  - ToRaster (an OpenCV image as the library's Raster) and LabelIoU (intersection over union of
//    one label between a measured label image and the truth mask).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/calibration/raster.h"

namespace tumbler::testing {

inline calibration::Raster ToRaster(const cv::Mat& m) {
  calibration::Raster r;
  r.width = m.cols;
  r.height = m.rows;
  r.channels = m.channels();
  r.data.assign(m.datastart, m.dataend);
  return r;
}

// IoU of label `cls` between a measured label image (one channel) and the truth mask (CV_8U);
// 1 when neither has the label.
inline double LabelIoU(const calibration::Raster& got, const cv::Mat& truth, int cls) {
  long long inter = 0, uni = 0;
  for (int y = 0; y < truth.rows; ++y) {
    const std::uint8_t* g = got.row(y);
    const std::uint8_t* t = truth.ptr<std::uint8_t>(y);
    for (int x = 0; x < truth.cols; ++x) {
      const bool a = g[x] == cls, b = t[x] == cls;
      inter += a && b;
      uni += a || b;
    }
  }
  return uni ? double(inter) / uni : 1.0;
}

struct TopViewScene {
  int width = 640, height = 640;              // px
  double cx = 320, cy = 320, rim_r = 290;     // rim circle, px
  double surface_axial = 0.92;                // free-surface semi-axis along the rotation axis / rim_r
  double surface_stream = 0.78;               // free-surface semi-axis streamwise / rim_r
  bool axis_x = true;                         // rotation axis along image x (else y)
  double bead_r = 4.0;                        // bead radius, px
  double band_center = 230;                   // image coordinate along the axis, px
  double band_sigma = 35;                     // px
  double band_peak = 0.95, band_floor = 0.0;  // light probability at the centre / far away
  double gradient = 0.0;                      // illumination: factor 1 + gradient * (x - cx) / rim_r (plus vignetting)
  double vignetting = 0.0;                    // factor 1 - vignetting * (rho / rim_r)^2
  double glare_amp = 0.0, glare_x = 0, glare_y = 0, glare_sigma = 20;  // additive Gaussian glare
  double noise = 3.0;                                                  // grey levels (Gaussian)
  unsigned seed = 1;
  cv::Vec3d light{190, 205, 215}, dark{60, 52, 48};  // BGR
  cv::Vec3d background{35, 30, 30}, shell{95, 90, 85}, rim_color{210, 210, 210};
  // Light/dark assignment: false = stratified (bead n is light when p > frac(n * golden ratio),
  // so the realised light fraction follows the Gaussian closely and its centre is the truth);
  // true = independent random draws (the realised centre scatters by ~sigma / sqrt(N_light)).
  bool random_assignment = false;
  int light_beads = -1;  // out: number of light beads drawn
};

inline cv::Mat Shade(const cv::Mat& img, const TopViewScene& s, std::mt19937& rng) {
  cv::Mat f;
  img.convertTo(f, CV_32FC3);
  std::normal_distribution<float> n(0.f, static_cast<float>(s.noise));
  for (int y = 0; y < f.rows; ++y) {
    cv::Vec3f* r = f.ptr<cv::Vec3f>(y);
    for (int x = 0; x < f.cols; ++x) {
      const double dx = x - s.cx, dy = y - s.cy;
      double g = (1 + s.gradient * dx / s.rim_r) * (1 - s.vignetting * (dx * dx + dy * dy) / (s.rim_r * s.rim_r));
      double add = 0;
      if (s.glare_amp > 0) {
        const double gx = x - s.glare_x, gy = y - s.glare_y;
        add = s.glare_amp * std::exp(-(gx * gx + gy * gy) / (2 * s.glare_sigma * s.glare_sigma));
      }
      for (int c = 0; c < 3; ++c) r[x][c] = static_cast<float>(r[x][c] * g + add + (s.noise > 0 ? n(rng) : 0.f));
    }
  }
  cv::Mat out;
  f.convertTo(out, CV_8UC3);
  return out;
}

// A bead as a shaded sphere: body, darker limb, highlight up-left (never saturating).
inline void DrawBead(cv::Mat& img, double x, double y, double r, const cv::Vec3d& c) {
  const int sh = 4;
  auto P = [&](double px, double py) { return cv::Point(cvRound(px * (1 << sh)), cvRound(py * (1 << sh))); };
  auto R = [&](double rr) { return std::max(1, cvRound(rr * (1 << sh))); };
  const cv::Vec3d limb = 0.65 * c;
  cv::Vec3d hi;
  for (int k = 0; k < 3; ++k) hi[k] = c[k] + 0.45 * (245 - c[k]);
  cv::circle(img, P(x, y), R(r), cv::Scalar(limb[0], limb[1], limb[2]), cv::FILLED, cv::LINE_AA, sh);
  cv::circle(img, P(x - 0.08 * r, y - 0.08 * r), R(0.78 * r), cv::Scalar(c[0], c[1], c[2]), cv::FILLED, cv::LINE_AA,
             sh);
  cv::circle(img, P(x - 0.3 * r, y - 0.3 * r), R(0.28 * r), cv::Scalar(hi[0], hi[1], hi[2]), cv::FILLED, cv::LINE_AA,
             sh);
}

// Hexagonal packing with jitter inside `inside(x, y)`; calls draw(x, y) per bead centre.
// draw(x, y, row, col): col counts half-spacings from x0 (so beads of one lattice column share it).
template <typename Inside, typename Draw>
void PackBeads(double x0, double y0, double x1, double y1, double r, double spacing_factor, std::mt19937& rng,
               Inside inside, Draw draw) {
  const double dx = spacing_factor * r, dy = dx * std::sqrt(3.0) / 2;
  std::uniform_real_distribution<double> jit(-0.12 * r, 0.12 * r);
  int row = 0;
  for (double y = y0; y <= y1; y += dy, ++row) {
    int col = row % 2;
    for (double x = x0 + (row % 2) * 0.5 * dx; x <= x1; x += dx, col += 2) {
      const double px = x + jit(rng), py = y + jit(rng);
      if (inside(px, py)) draw(px, py, row, col);
    }
  }
}

inline cv::Mat RenderTopView(TopViewScene& s) {
  std::mt19937 rng(s.seed);
  cv::Mat img(s.height, s.width, CV_8UC3, cv::Scalar(s.background[0], s.background[1], s.background[2]));
  const int sh = 4;  // sub-pixel bits for cv::circle
  auto P = [&](double x, double y) { return cv::Point(cvRound(x * (1 << sh)), cvRound(y * (1 << sh))); };
  auto R = [&](double r) { return cvRound(r * (1 << sh)); };
  cv::circle(img, P(s.cx, s.cy), R(s.rim_r), cv::Scalar(s.shell[0], s.shell[1], s.shell[2]), cv::FILLED, cv::LINE_AA,
             sh);
  cv::circle(img, P(s.cx, s.cy), R(s.rim_r - 2), cv::Scalar(s.rim_color[0], s.rim_color[1], s.rim_color[2]), 4,
             cv::LINE_AA, sh);
  const double aa = s.surface_axial * s.rim_r, bb = s.surface_stream * s.rim_r;
  const double ea = s.axis_x ? aa : bb, eb = s.axis_x ? bb : aa;  // semi-axes along image x, y
  // Interstitial shade of the bed.
  cv::ellipse(img, P(s.cx, s.cy), cv::Size(R(ea), R(eb)), 0, 0, 360,
              cv::Scalar(0.45 * s.dark[0], 0.45 * s.dark[1], 0.45 * s.dark[2]), cv::FILLED, cv::LINE_AA, sh);
  std::uniform_real_distribution<double> u01(0, 1), shade(0.9, 1.1);
  s.light_beads = 0;
  auto inside = [&](double x, double y) {
    const double u = (x - s.cx) / ea, v = (y - s.cy) / eb;
    return u * u + v * v <= 1.0;
  };
  PackBeads(s.cx - ea, s.cy - eb, s.cx + ea, s.cy + eb, s.bead_r, 2.1, rng, inside,
            [&](double x, double y, int row, int col) {
              const double a = s.axis_x ? x : y;
              const double d = (a - s.band_center) / s.band_sigma;
              const double p = s.band_floor + (s.band_peak - s.band_floor) * std::exp(-0.5 * d * d);
              // Stratified along the streamwise index of each lattice column (row for axis x).
              const int stream = s.axis_x ? row : col, axial = s.axis_x ? col : row;
              const double u = s.random_assignment
                                   ? u01(rng)
                                   : std::fmod(0.5 + stream * 0.6180339887498949 + axial * 0.7548776662466927, 1.0);
              const bool light = u < p;
              s.light_beads += light;
              DrawBead(img, x, y, s.bead_r, (light ? s.light : s.dark) * shade(rng));
            });
  return Shade(img, s, rng);
}

struct SectionScene {
  int width = 800, height = 640;              // px
  double cx = 400, cy = 320, r = 290;         // cut shell circle, px
  double surface_y = 420;                     // free-surface row, px (beads below)
  double bead_r = 9.0;                        // px
  double band_left = -180, band_right = -70;  // band edges at the surface, px from cx
  double drift = 18;                          // px: edges shifted by drift * cos(pi * depth / depth_max)
  double gradient = 0.0;                      // illumination factor 1 + gradient * (x - cx) / r
  double noise = 4.0;
  unsigned seed = 3;
  cv::Vec3d gelatin{70, 150, 200}, light{225, 232, 236}, dark{55, 48, 45}, background{25, 25, 25};
  cv::Vec3d shell{150, 150, 150};

  double DepthMax() const { return cy + r - surface_y; }
  double Shift(double y) const { return drift * std::cos(M_PI * (y - surface_y) / DepthMax()); }
  double Left(double y) const { return cx + band_left + Shift(y); }    // true left edge at row y, px
  double Right(double y) const { return cx + band_right + Shift(y); }  // true right edge at row y, px
};

struct SectionImage {
  cv::Mat image;   // BGR
  cv::Mat labels;  // CV_8U: 0 outside, 1 gelatin, 2 dark, 3 light
};

inline SectionImage RenderSection(const SectionScene& s) {
  std::mt19937 rng(s.seed);
  SectionImage out;
  out.image = cv::Mat(s.height, s.width, CV_8UC3, cv::Scalar(s.background[0], s.background[1], s.background[2]));
  out.labels = cv::Mat::zeros(s.height, s.width, CV_8U);
  const int sh = 4;
  auto P = [&](double x, double y) { return cv::Point(cvRound(x * (1 << sh)), cvRound(y * (1 << sh))); };
  auto R = [&](double r) { return cvRound(r * (1 << sh)); };
  cv::circle(out.image, P(s.cx, s.cy), R(s.r + 3), cv::Scalar(s.shell[0], s.shell[1], s.shell[2]), cv::FILLED,
             cv::LINE_AA, sh);
  cv::circle(out.image, P(s.cx, s.cy), R(s.r), cv::Scalar(s.gelatin[0], s.gelatin[1], s.gelatin[2]), cv::FILLED,
             cv::LINE_AA, sh);
  cv::circle(out.labels, P(s.cx, s.cy), R(s.r), cv::Scalar(1), cv::FILLED, cv::LINE_8, sh);
  std::uniform_real_distribution<double> shade(0.92, 1.08);
  auto inside = [&](double x, double y) {
    return y >= s.surface_y + s.bead_r && std::hypot(x - s.cx, y - s.cy) <= s.r - s.bead_r;
  };
  PackBeads(s.cx - s.r, s.surface_y + s.bead_r, s.cx + s.r, s.cy + s.r, s.bead_r, 2.25, rng, inside,
            [&](double x, double y, int, int) {
              const bool light = x >= s.Left(y) && x <= s.Right(y);
              DrawBead(out.image, x, y, s.bead_r, (light ? s.light : s.dark) * shade(rng));
              cv::circle(out.labels, P(x, y), R(s.bead_r), cv::Scalar(light ? 3 : 2), cv::FILLED, cv::LINE_8, sh);
            });
  TopViewScene shading;
  shading.cx = s.cx;
  shading.cy = s.cy;
  shading.rim_r = s.r;
  shading.gradient = s.gradient;
  shading.noise = s.noise;
  out.image = Shade(out.image, shading, rng);
  return out;
}

}  // namespace tumbler::testing
