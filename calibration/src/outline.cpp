#include "tumbler/calibration/outline.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "tumbler/core/error.h"

namespace tumbler::calibration {
namespace {

cv::Mat Wrap(const Raster& r) {
  return cv::Mat(r.height, r.width, CV_8UC(r.channels), const_cast<std::uint8_t*>(r.data.data()));
}

float Bilinear(const cv::Mat& f, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double ax = x - x0, ay = y - y0;
  const float* r0 = f.ptr<float>(y0);
  const float* r1 = f.ptr<float>(y0 + 1);
  return static_cast<float>((1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) +
                            ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]));
}

}  // namespace

bool OutlineOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (max_side_px < 64) return fail("outline max_side_px must be >= 64");
  if (rays < 16) return fail("outline rays must be >= 16");
  if (!(search_fraction > 0 && search_fraction < 0.5)) return fail("outline search_fraction must be in (0, 0.5)");
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction <= 1)) return fail("min_inlier_fraction must be in [0, 1]");
  if (!(min_radius_fraction > 0 && min_radius_fraction < 1)) return fail("min_radius_fraction must be in (0, 1)");
  return fit.IsValid(why);
}

Eigen::Vector2d UndistortPixel(const Intrinsics& k, const Eigen::Vector2d& pixel) {
  if (!k.HasDistortion()) return pixel;
  const Eigen::Vector2d xn = k.UnprojectToNormalized(pixel);
  return {k.fx * xn.x() + k.cx, k.fy * xn.y() + k.cy};
}

Eigen::Vector2d DistortPixel(const Intrinsics& k, const Eigen::Vector2d& u) {
  if (!k.HasDistortion()) return u;
  return k.ProjectNormalized(Eigen::Vector2d((u.x() - k.cx) / k.fx, (u.y() - k.cy) / k.fy));
}

namespace {

// Distance (Lab units, saturated at 255) of every pixel from the background colour, the median
// of a frame b pixels wide along the border.
cv::Mat BackgroundDistance(const cv::Mat& lab, int b) {
  std::vector<int> ch[3];
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3b* row = lab.ptr<cv::Vec3b>(y);
    for (int x = 0; x < lab.cols; ++x)
      if (y < b || y >= lab.rows - b || x < b || x >= lab.cols - b)
        for (int c = 0; c < 3; ++c) ch[c].push_back(row[x][c]);
  }
  double bg[3];
  for (int c = 0; c < 3; ++c) {
    std::nth_element(ch[c].begin(), ch[c].begin() + ch[c].size() / 2, ch[c].end());
    bg[c] = ch[c][ch[c].size() / 2];
  }
  cv::Mat dist(lab.size(), CV_8U);
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3b* row = lab.ptr<cv::Vec3b>(y);
    std::uint8_t* d = dist.ptr<std::uint8_t>(y);
    for (int x = 0; x < lab.cols; ++x) {
      const double dl = row[x][0] - bg[0], da = row[x][1] - bg[1], db = row[x][2] - bg[2];
      d[x] = cv::saturate_cast<std::uint8_t>(std::sqrt(dl * dl + da * da + db * db));
    }
  }
  return dist;
}

// The foreground threshold: clearly beyond the background's own spread (its 99th percentile
// along the border, doubled), at least 12 Lab units. (Otsu would split bright from dark beads.)
double ForegroundThreshold(const cv::Mat& dist, int b) {
  std::vector<std::uint8_t> border_d;
  for (int y = 0; y < dist.rows; ++y)
    for (int x = 0; x < dist.cols; ++x)
      if (y < b || y >= dist.rows - b || x < b || x >= dist.cols - b) border_d.push_back(dist.at<std::uint8_t>(y, x));
  std::nth_element(border_d.begin(), border_d.begin() + border_d.size() * 99 / 100, border_d.end());
  const double otsu = std::max(12.0, 2.0 * border_d[border_d.size() * 99 / 100]);
  return otsu;
}

// The grey image, smoothed (sigma 1 px), in the tiles the search annulus [t0, t1] about the
// circle g crosses (a 12-megapixel photo needs a fifth of it); the other tiles are left unset
// (no ray reads them).
cv::Mat SmoothedGreyNearCircle(const cv::Mat& full, int channels, const Circle& g, double t0, double t1) {
  cv::Mat greyf(full.rows, full.cols, CV_32F);
  constexpr int kTile = 64, kPad = 4;  // the blur kernel (sigma 1 px) is 9 px wide
  cv::Mat grey, gf, gb;
  for (int ty = 0; ty < full.rows; ty += kTile)
    for (int tx = 0; tx < full.cols; tx += kTile) {
      const cv::Rect tile = cv::Rect(tx, ty, kTile, kTile) & cv::Rect(0, 0, full.cols, full.rows);
      // Nearest and farthest point of the tile from the centre.
      const double nx = std::clamp(g.cx, double(tile.x), double(tile.x + tile.width)) - g.cx;
      const double ny = std::clamp(g.cy, double(tile.y), double(tile.y + tile.height)) - g.cy;
      const double fx = std::max(std::abs(tile.x - g.cx), std::abs(tile.x + tile.width - g.cx));
      const double fy = std::max(std::abs(tile.y - g.cy), std::abs(tile.y + tile.height - g.cy));
      if (std::hypot(nx, ny) > t1 + 2 || std::hypot(fx, fy) < t0 - 2) continue;
      const cv::Rect padded = cv::Rect(tile.x - kPad, tile.y - kPad, tile.width + 2 * kPad, tile.height + 2 * kPad) &
                              cv::Rect(0, 0, full.cols, full.rows);
      if (channels == 3)
        cv::cvtColor(full(padded), grey, cv::COLOR_BGR2GRAY);
      else
        grey = full(padded);
      grey.convertTo(gf, CV_32F);
      // Border pixels of the image as before (reflect 101); inside, the pad supplies real pixels.
      cv::GaussianBlur(gf, gb, cv::Size(9, 9), 1.0);
      gb(cv::Rect(tile.x - padded.x, tile.y - padded.y, tile.width, tile.height)).copyTo(greyf(tile));
    }
  return greyf;
}

// Sub-pixel edge points along `rays` rays from the circle's centre: per ray the outermost
// gradient maximum of at least half the ray's largest, refined by a parabola.
std::vector<Eigen::Vector2d> EdgePointsAlongRays(const cv::Mat& greyf, const Circle& g, double t0, double t1,
                                                 double step, int rays, int width, int height) {
  std::vector<Eigen::Vector2d> points;
  const int ns = static_cast<int>((t1 - t0) / step) + 1;
  std::vector<float> prof(ns), grad(ns);
  for (int k = 0; k < rays; ++k) {
    const double th = 2 * M_PI * k / rays;
    const double dx = std::cos(th), dy = std::sin(th);
    int n = 0;
    for (; n < ns; ++n) {
      const double t = t0 + n * step, x = g.cx + t * dx, y = g.cy + t * dy;
      if (x < 0 || y < 0 || x >= width - 1 || y >= height - 1) break;
      prof[n] = Bilinear(greyf, x, y);
    }
    if (n < 8) continue;
    float gmax = 0;
    for (int i = 1; i + 1 < n; ++i) {
      grad[i] = std::abs(prof[i + 1] - prof[i - 1]) / float(2 * step);
      gmax = std::max(gmax, grad[i]);
    }
    if (gmax < 2.0f) continue;  // no edge on this ray (grey levels per px)
    int pick = -1;
    for (int i = n - 3; i >= 2; --i)
      if (grad[i] >= 0.5f * gmax && grad[i] >= grad[i - 1] && grad[i] >= grad[i + 1]) {
        pick = i;
        break;
      }
    if (pick < 0) continue;
    const double gm = grad[pick - 1], g0 = grad[pick], gp = grad[pick + 1];
    const double den = gm - 2 * g0 + gp;
    const double off = den != 0 ? std::clamp(0.5 * (gm - gp) / den, -0.5, 0.5) : 0.0;
    const double t = t0 + (pick + off) * step;
    Eigen::Vector2d p(g.cx + t * dx, g.cy + t * dy);
    points.push_back(p);
  }
  return points;
}

}  // namespace

Outline FindOutline(const Raster& image, const OutlineOptions& options, const Intrinsics* intrinsics,
                    const std::string& what) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(what + ": " + why);
  if (image.empty() || (image.channels != 3 && image.channels != 1))
    throw InputError(what + ": empty image or unsupported channel count");
  auto none = [&](const std::string& detail) {
    return InputError(what + ": no tumbler outline found (" + detail +
                      "); expected the tumbler as a round region against a plain background");
  };
  cv::Mat full = Wrap(image), bgr;
  if (image.channels == 1)
    cv::cvtColor(full, bgr, cv::COLOR_GRAY2BGR);
  else
    bgr = full;
  const int long_side = std::max(image.width, image.height);
  const double s = std::min(1.0, double(options.max_side_px) / long_side);
  cv::Mat small;
  if (s < 1)
    cv::resize(bgr, small, cv::Size(), s, s, cv::INTER_AREA);
  else
    small = bgr;
  cv::Mat lab;
  cv::cvtColor(small, lab, cv::COLOR_BGR2Lab);

  const int b = std::max(2, static_cast<int>(0.02 * std::min(small.cols, small.rows)));
  const cv::Mat dist = BackgroundDistance(lab, b);
  const double otsu = ForegroundThreshold(dist, b);
  cv::Mat mask;
  cv::threshold(dist, mask, otsu, 255, cv::THRESH_BINARY);
  const cv::Mat k5 = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5));
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, k5);
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, k5);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  if (contours.empty())
    throw none(
        fmt::format("no region stands out from the background along the border, whose own spread is {:.0f} "
                    "Lab units: a uniform or an all-noise image?",
                    otsu / 2.0));
  size_t best = 0;
  double best_area = 0;
  for (size_t i = 0; i < contours.size(); ++i) {
    const double a = cv::contourArea(contours[i]);
    if (a > best_area) {
      best_area = a;
      best = i;
    }
  }
  const double min_side = std::min(image.width, image.height);
  std::vector<Eigen::Vector2d> cpts;
  for (const cv::Point& p : contours[best]) cpts.emplace_back((p.x + 0.5) / s - 0.5, (p.y + 0.5) / s - 0.5);
  if (cpts.size() < 16) throw none("foreground too small");
  CircleFitOptions first = options.fit;
  first.loss_scale_px = std::max(first.loss_scale_px, 2.0 / s);
  first.inlier_px = std::max(first.inlier_px, 3.0 / s);
  const CircleFitResult c0 = FitCircle(cpts, first);
  const Circle& g = c0.circle;
  const double area_full = best_area / (s * s);
  const double round = area_full / (M_PI * g.r * g.r);
  if (!(g.r >= options.min_radius_fraction * min_side))
    throw none(
        fmt::format("largest region has radius {:.0f} px < {:.0f} px", g.r, options.min_radius_fraction * min_side));
  if (round < 0.7 || round > 1.2 || c0.inlier_fraction() < options.min_inlier_fraction)
    throw none(
        fmt::format("largest region is not round: area / (pi r^2) = {:.2f}, {:.0f}% of its "
                    "contour on a circle",
                    round, 100 * c0.inlier_fraction()));
  if (g.cx < 0 || g.cy < 0 || g.cx > image.width || g.cy > image.height) throw none("circle centre outside the image");

  // Sub-pixel edge points along rays at full resolution.
  const double step = 0.5;
  const double t0 = g.r * (1 - options.search_fraction), t1 = g.r * (1 + options.search_fraction);
  const cv::Mat greyf = SmoothedGreyNearCircle(full, image.channels, g, t0, t1);
  Outline out;
  out.points = EdgePointsAlongRays(greyf, g, t0, t1, step, options.rays, image.width, image.height);
  if (static_cast<int>(out.points.size()) < std::max(8, options.rays / 4))
    throw none(fmt::format("only {} of {} rays cross a clear edge", out.points.size(), options.rays));
  if (intrinsics) {
    for (auto& p : out.points) p = UndistortPixel(*intrinsics, p);
    out.undistorted = true;
  }
  out.fit = options.ellipse ? FitEllipse(out.points, options.fit) : FitCircle(out.points, options.fit);
  if (out.fit.inlier_fraction() < options.min_inlier_fraction)
    throw none(fmt::format("only {:.0f}% of the edge points lie on one {}", 100 * out.fit.inlier_fraction(),
                           options.ellipse ? "ellipse" : "circle"));
  out.circle = out.fit.circle;
  out.ellipse = out.fit.ellipse;
  if (options.ellipse) {  // the circle of equal area, centred on the ellipse
    out.circle = {out.ellipse.cx, out.ellipse.cy, std::sqrt(out.ellipse.a * out.ellipse.b)};
  }
  return out;
}

}  // namespace tumbler::calibration
