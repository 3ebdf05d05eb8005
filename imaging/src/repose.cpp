#include "tumbler/imaging/repose.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/core/error.h"
#include "tumbler/core/observations.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"

namespace tumbler::imaging {

bool ReposeOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(chord_fraction > 0.0 && chord_fraction <= 1.0))
    return fail(fmt::format("chord fraction: expected a number in (0, 1], got {}", chord_fraction));
  if (min_columns < 3) return fail(fmt::format("min columns: expected >= 3, got {}", min_columns));
  return true;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

cv::Mat Grey(const calibration::Raster& image) {
  cv::Mat m(image.height, image.width, image.channels == 1 ? CV_8UC1 : CV_8UC3,
            const_cast<std::uint8_t*>(image.data.data()));
  if (image.channels == 1) return m.clone();
  cv::Mat g;
  cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
  return g;
}

struct Edge {
  std::vector<double> x, y;  // column centre, sub-pixel top of the bed, px
};

// The top edge of the bed component in every column it occupies.
Edge TopEdge(const cv::Mat& grey, const cv::Mat& labels, int bed, double threshold) {
  Edge e;
  for (int x = 0; x < grey.cols; ++x) {
    int top = -1;
    for (int y = 0; y < grey.rows; ++y)
      if (labels.at<int>(y, x) == bed) {
        top = y;
        break;
      }
    if (top < 0) continue;
    double y_edge = top - 0.5;  // the bed starts in row `top`: its upper boundary, by default
    if (top > 0) {  // where the grey profile crosses the threshold between the pixel above and the first bed pixel
      const double above = grey.at<std::uint8_t>(top - 1, x), at = grey.at<std::uint8_t>(top, x);
      if (above > at) y_edge = (top - 1) + std::clamp((above - threshold) / (above - at), 0.0, 1.0);
    }
    e.x.push_back(x);
    e.y.push_back(y_edge);
  }
  return e;
}

struct LineFit {
  bool ok = false;
  double a = 0, b = 0, se_b = 0, rms = 0;
};

// Huber-weighted least squares y = a + b x by iteratively reweighted least squares.
LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  std::vector<double> w(n, 1.0), r(n);
  LineFit f;
  for (int it = 0; it < 20; ++it) {
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < n; ++i) {
      sw += w[i], sx += w[i] * x[i], sy += w[i] * y[i], sxx += w[i] * x[i] * x[i], sxy += w[i] * x[i] * y[i];
    }
    const double den = sw * sxx - sx * sx;
    if (!(den > 0)) return f;
    f.b = (sw * sxy - sx * sy) / den;
    f.a = (sy - f.b * sx) / sw;
    for (std::size_t i = 0; i < n; ++i) r[i] = y[i] - f.a - f.b * x[i];
    std::vector<double> abs_r(n);
    for (std::size_t i = 0; i < n; ++i) abs_r[i] = std::abs(r[i]);
    std::nth_element(abs_r.begin(), abs_r.begin() + n / 2, abs_r.end());
    const double sigma = std::max(1.4826 * abs_r[n / 2], 1e-3);
    const double k = 1.345 * sigma;
    for (std::size_t i = 0; i < n; ++i) w[i] = std::abs(r[i]) <= k ? 1.0 : k / std::abs(r[i]);
  }
  // Standard error of b: weighted residual variance, inflated for the columns' correlation.
  double sw = 0, sx = 0, sxx = 0, ss = 0, rho_num = 0, rho_den = 0;
  for (std::size_t i = 0; i < n; ++i)
    sw += w[i], sx += w[i] * x[i], sxx += w[i] * x[i] * x[i], ss += w[i] * r[i] * r[i];
  for (std::size_t i = 0; i + 1 < n; ++i) rho_num += r[i] * r[i + 1];
  for (std::size_t i = 0; i < n; ++i) rho_den += r[i] * r[i];
  const double rho = rho_den > 0 ? std::clamp(rho_num / rho_den, 0.0, 0.99) : 0.0;
  const double inflation = (1 + rho) / (1 - rho);
  const double var_r = ss / sw * n / std::max<double>(1.0, n - 2.0);
  const double sxx_c = sxx - sx * sx / sw;
  f.se_b = std::sqrt(var_r / sxx_c * inflation);
  f.rms = std::sqrt(rho_den / n);
  f.ok = std::isfinite(f.b) && std::isfinite(f.se_b);
  return f;
}

ReposeMeasurement NotMeasured(ReposeMeasurement m, std::string note) {
  m.ok = false;
  m.angle = m.angle_se = kNaN;
  m.note = std::move(note);
  return m;
}

}  // namespace

ReposeMeasurement MeasureRepose(const calibration::Raster& image, const ReposeOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("repose: " + why);
  ReposeMeasurement m;
  if (image.empty() || (image.channels != 1 && image.channels != 3)) return NotMeasured(m, "empty image");
  cv::Mat grey = Grey(image);
  if (o.intrinsics && o.intrinsics->HasDistortion()) {
    const calibration::Intrinsics& k = *o.intrinsics;
    if (k.width != image.width || k.height != image.height)
      throw InputError(fmt::format("repose: the image is {}x{} px but the calibration is for {}x{}", image.width,
                                   image.height, k.width, k.height));
    const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    const cv::Mat D(1, 5, CV_64F, const_cast<double*>(k.distortion.data()));
    cv::Mat undistorted;
    cv::undistort(grey, undistorted, K, D, K);
    grey = undistorted;
  }
  double lo = 0, hi = 0;
  cv::minMaxLoc(grey, &lo, &hi);
  if (hi - lo < 20) return NotMeasured(m, fmt::format("no bed: the image is uniform (grey {:.0f}..{:.0f})", lo, hi));
  cv::Mat dark;
  m.threshold = cv::threshold(grey, dark, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(dark, labels, stats, centroids, 8, CV_32S);
  int bed = -1;
  for (int i = 1; i < n; ++i)
    if (bed < 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(bed, cv::CC_STAT_AREA)) bed = i;
  if (bed < 0 || stats.at<int>(bed, cv::CC_STAT_AREA) < 0.002 * grey.total())
    return NotMeasured(m, "no bed: no dark region of at least 0.2 % of the image");
  const int left = stats.at<int>(bed, cv::CC_STAT_LEFT), width = stats.at<int>(bed, cv::CC_STAT_WIDTH);
  m.left_px = left;
  m.right_px = left + width - 1;
  if (left == 0 || left + width == grey.cols)
    return NotMeasured(
        m, fmt::format("the bed touches the {} image border: its free surface is cut", left == 0 ? "left" : "right"));
  const Edge edge = TopEdge(grey, labels, bed, m.threshold);
  const double centre = 0.5 * (m.left_px + m.right_px), half = 0.5 * o.chord_fraction * (m.right_px - m.left_px);
  std::vector<double> x, y;
  for (std::size_t i = 0; i < edge.x.size(); ++i)
    if (std::abs(edge.x[i] - centre) <= half) x.push_back(edge.x[i]), y.push_back(edge.y[i]);
  m.columns = static_cast<int>(x.size());
  if (m.columns < o.min_columns)
    return NotMeasured(m, fmt::format("{} columns in the central {:.0f} % of the bed (at least {} are needed)",
                                      m.columns, 100 * o.chord_fraction, o.min_columns));
  const LineFit f = FitLine(x, y);
  if (!f.ok) return NotMeasured(m, "degenerate line fit");
  const double sign = o.rises == RisingSide::kRight ? 1.0 : -1.0;
  m.ok = true;
  m.angle = sign * std::atan(-f.b);
  m.angle_se = f.se_b / (1 + f.b * f.b);
  m.rms_px = f.rms;
  return m;
}

void WriteReposeStore(const std::filesystem::path& file, const std::vector<ReposeMeasurement>& ms,
                      const ReposeSource& source) {
  if (source.times.size() != ms.size())
    throw InputError(fmt::format("repose table: {} times for {} images", source.times.size(), ms.size()));
  ObservationTable t;
  t.name = "free_surface";
  std::vector<double> angle, se, rms;
  std::vector<std::int64_t> columns, ok, index;
  for (std::size_t i = 0; i < ms.size(); ++i) {
    angle.push_back(ms[i].angle);
    se.push_back(ms[i].angle_se);
    rms.push_back(ms[i].ok ? ms[i].rms_px : kNaN);
    columns.push_back(ms[i].columns);
    ok.push_back(ms[i].ok ? 1 : 0);
    index.push_back(static_cast<std::int64_t>(i));
  }
  const char* no_fit =
      "no measurement on this image (ok = False: no bed, a bed cut by the image border, too few columns)";
  t.AddReal("time", "s", source.times);
  t.AddReal("angle", "rad", angle).nan_meaning = no_fit;
  t.AddReal("angle_se", "rad", se).nan_meaning = no_fit;
  t.AddInteger("columns", "1", columns);
  t.AddReal("rms_px", "px", rms).nan_meaning = no_fit;
  t.AddBool("ok", ok);
  t.AddInteger("image", "1", index);
  t.attributes["source"] = "tumbler repose: free-surface line fit to end-on photos (imaging/repose.h)";
  t.attributes["image_width"] = std::to_string(source.image_width);
  t.attributes["image_height"] = std::to_string(source.image_height);
  t.attributes["chord_fraction"] = fmt::format("{:.17g}", source.options.chord_fraction);
  t.attributes["rises"] = source.options.rises == RisingSide::kRight ? "right" : "left";
  StoreWriterOptions so;
  so.author = source.author;
  StoreWriter w(file, so);
  FileMeta meta;
  meta.kind = source.kind;
  meta.source_name = "tumbler repose";
  for (std::size_t i = 0; i < source.images.size(); ++i) meta.source += source.images[i] + "\n";
  if (source.geometry) {
    TumblerKeys k;
    k.tumbler = *source.geometry;
    k.fill = source.fill;
    k.rpm = source.rpm;
    k.particle_diameter = source.particle_diameter;
    WriteTumblerKeys(k, &meta);
  }
  w.WriteMeta(meta);
  w.WriteTable(t);
  w.Commit();
}

}  // namespace tumbler::imaging
