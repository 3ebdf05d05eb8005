#include "tumbler/imaging/band.h"

#include <algorithm>
#include <cmath>
#include <regex>
#include <utility>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/core/band_peak.h"
#include "tumbler/core/error.h"
#include "tumbler/core/store.h"

namespace tumbler::imaging {
namespace {

using calibration::ImageAxis;

cv::Mat Wrap(const calibration::Raster& r) {
  return cv::Mat(r.height, r.width, CV_8UC(r.channels), const_cast<std::uint8_t*>(r.data.data()));
}

calibration::Raster ToRaster(const cv::Mat& m) {
  calibration::Raster r;
  r.width = m.cols;
  r.height = m.rows;
  r.channels = m.channels();
  r.data.resize(m.total() * m.elemSize());
  for (int y = 0; y < m.rows; ++y)
    std::copy(m.ptr<std::uint8_t>(y), m.ptr<std::uint8_t>(y) + m.cols * m.elemSize(), r.row(y));
  return r;
}

// Monomials u^i v^j, i + j <= order, in normalised coordinates.
int NumTerms(int order) { return (order + 1) * (order + 2) / 2; }
void Monomials(int order, double u, double v, double* out) {
  int k = 0;
  for (int d = 0; d <= order; ++d)
    for (int i = d; i >= 0; --i) out[k++] = std::pow(u, i) * std::pow(v, d - i);
}

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

bool BandOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (roi_width < 0 || roi_height < 0 || roi_x < 0 || roi_y < 0) return fail("roi: expected x,y,w,h >= 0 (px)");
  if (roi_width > 0 && roi_height <= 0) return fail("roi: height must be > 0 (px)");
  if (!(streamwise_fraction > 0 && streamwise_fraction <= 1)) return fail("streamwise fraction: expected (0, 1]");
  if (bin_px < 1) return fail("bin: expected >= 1 px");
  if (saturation_level < 1 || saturation_level > 256) return fail("saturation level: expected 1..256");
  if (background_order < 0 || background_order > 3) return fail("background order: expected 0..3");
  if (!(light_threshold >= 0) || !std::isfinite(light_threshold)) return fail("light threshold: expected >= 0");
  if (!(smoothing_px >= 0) || !std::isfinite(smoothing_px)) return fail("smoothing: expected >= 0 px");
  if (!(margin_fraction >= 0 && margin_fraction < 0.5)) return fail("margin fraction: expected [0, 0.5)");
  if (!(min_column_fraction >= 0 && min_column_fraction < 1)) return fail("min column fraction: expected [0, 1)");
  if (!fit.IsValid(why)) return false;
  return top_view.IsValid(why);
}

std::string BandResult::BriefReport() const {
  if (!peak.ok) return "band: not measured: " + peak.message;
  std::string s =
      fmt::format("band: centre {:.2f} +- {:.2f} px, sigma {:.2f} px", peak.center, peak.center_err, peak.sigma);
  if (has_scale)
    s += fmt::format(" (z = {:.2f} +- {:.2f} mm, sigma {:.2f} mm)", 1e3 * center_m, 1e3 * center_err_m, 1e3 * sigma_m);
  return s;
}

bool RotationsFromFileName(const std::string& path, double* rotations) {
  const std::string stem = std::filesystem::path(path).stem().string();
  static const std::regex digits("[0-9]+");
  std::string last;
  for (auto it = std::sregex_iterator(stem.begin(), stem.end(), digits); it != std::sregex_iterator(); ++it)
    last = it->str();
  if (last.empty()) return false;
  *rotations = std::stod(last);
  return true;
}

ObservationTable MakeBandTable(const std::vector<double>& rotations, const std::vector<BandResult>& results) {
  if (rotations.size() != results.size())
    throw InputError(fmt::format("band table: {} rotation values for {} images", rotations.size(), results.size()));
  ObservationTable t;
  t.name = tables::kBand;
  std::vector<double> c, s, e, cp, sp, ep;
  for (const BandResult& r : results) {
    if (!r.has_scale) throw InputError("band table: an image has no metre scale (rim not found)");
    c.push_back(r.center_m);
    s.push_back(r.sigma_m);
    e.push_back(r.center_err_m);
    cp.push_back(r.peak.center);
    sp.push_back(r.peak.sigma);
    ep.push_back(r.peak.center_err);
  }
  t.AddReal("rotations", "1", rotations);
  t.AddReal("center", "m", c);
  t.AddReal("sigma", "m", s);
  t.AddReal("center_err", "m", e);
  t.AddReal("center_px", "px", cp);
  t.AddReal("sigma_px", "px", sp);
  t.AddReal("center_err_px", "px", ep);
  t.attributes["source"] = "tumbler band";
  return t;
}

void WriteBandStore(const std::filesystem::path& file, const std::vector<double>& rotations,
                    const std::vector<BandResult>& results, const BandSource& source) {
  StoreWriterOptions so;
  so.author = source.author;
  StoreWriter w(file, so);
  FileMeta meta;
  meta.kind = FileKind::kExperiment;
  meta.source_name = source.calib_name;
  meta.source = source.calib_text;
  meta.extra["diameter_m"] = source.diameter;
  w.WriteMeta(meta);
  w.WriteTable(MakeBandTable(rotations, results));
  w.Commit();
}

namespace {

// The image as BGR, undistorted when the intrinsics have distortion (checked against the image
// size); `raster` holds it when it is not the input itself.
cv::Mat PrepareImage(const calibration::Raster& image, const calibration::Intrinsics* intrinsics,
                     const std::string& what, calibration::Raster& raster, const calibration::Raster*& src) {
  cv::Mat bgr = Wrap(image);
  if (image.channels == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
  src = &image;
  if (intrinsics && intrinsics->HasDistortion()) {
    if (intrinsics->width != image.width || intrinsics->height != image.height)
      throw InputError(fmt::format("{}: image is {}x{} px but the calibration is for {}x{}", what, image.width,
                                   image.height, intrinsics->width, intrinsics->height));
    const cv::Mat K =
        (cv::Mat_<double>(3, 3) << intrinsics->fx, 0, intrinsics->cx, 0, intrinsics->fy, intrinsics->cy, 0, 0, 1);
    const cv::Mat D(1, 5, CV_64F, const_cast<double*>(intrinsics->distortion.data()));
    cv::Mat und;
    cv::undistort(bgr, und, K, D, K);
    bgr = und;
    raster = ToRaster(bgr);
    src = &raster;
  } else if (image.channels == 1) {
    raster = ToRaster(bgr);
    src = &raster;
  }
  return bgr;
}

// The free-surface region inside the rim: the largest textured blob (local coefficient of
// variation of the grey level over ~r/40 above 4 x the smooth shell's, at least 0.04), closed
// and opened at ~r/25, eroded by the options' margin.
cv::Mat TexturedRegion(const cv::Mat& grey, const calibration::Circle& rim, const BandOptions& options,
                       const std::string& what) {
  const int W = grey.cols, H = grey.rows;
  const double r = rim.r;
  cv::Mat region = cv::Mat::zeros(H, W, CV_8U);
  cv::Mat inside = cv::Mat::zeros(H, W, CV_8U);
  cv::circle(inside, cv::Point2d(rim.cx, rim.cy), static_cast<int>(0.985 * r), 255, cv::FILLED);
  const int win = std::max(3, static_cast<int>(r / 40) | 1);
  cv::Mat gf, m1, m2;
  grey.convertTo(gf, CV_32F);
  cv::boxFilter(gf, m1, CV_32F, cv::Size(win, win));
  cv::boxFilter(gf.mul(gf), m2, CV_32F, cv::Size(win, win));
  cv::Mat sd;
  cv::sqrt(cv::max(m2 - m1.mul(m1), 0.0), sd);
  // Coefficient of variation (texture relative to brightness: insensitive to illumination);
  // the noise level from the median of the smooth shell annulus just inside the rim.
  cv::Mat cv_map = sd / (m1 + 8.0f);
  std::vector<double> ann;
  for (int k = 0; k < 720; ++k) {
    const double th = 2 * M_PI * k / 720;
    for (double f : {0.95, 0.965}) {
      const int x = static_cast<int>(rim.cx + f * r * std::cos(th));
      const int y = static_cast<int>(rim.cy + f * r * std::sin(th));
      if (x >= 0 && y >= 0 && x < W && y < H) ann.push_back(cv_map.at<float>(y, x));
    }
  }
  const double tex_thr = std::max(0.04, 4 * MedianOf(ann));
  cv::Mat tex = (cv_map > tex_thr) & inside;
  const int kc = std::max(3, static_cast<int>(r / 25) | 1);
  cv::morphologyEx(tex, tex, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(kc, kc)));
  cv::morphologyEx(tex, tex, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(kc, kc)));
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(tex, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  if (contours.empty()) throw InputError(what + ": no free surface (bead texture) found inside the rim");
  size_t best = 0;
  for (size_t i = 1; i < contours.size(); ++i)
    if (cv::contourArea(contours[i]) > cv::contourArea(contours[best])) best = i;
  cv::drawContours(region, contours, static_cast<int>(best), 255, cv::FILLED);
  region &= inside;
  const int me = static_cast<int>(options.margin_fraction * r);
  if (me > 0) cv::erode(region, region, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * me + 1, 2 * me + 1)));
  if (cv::countNonZero(region) < 100) throw InputError(what + ": free surface region too small");
  return region;
}

// The region to measure: the options' ROI, or the textured free surface inside the rim.
cv::Mat SurfaceRegion(const cv::Mat& grey, const BandResult& res, const BandOptions& options, const std::string& what) {
  if (options.roi_width == 0) return TexturedRegion(grey, res.rim, options, what);
  cv::Mat region = cv::Mat::zeros(grey.rows, grey.cols, CV_8U);
  const cv::Rect roi = cv::Rect(options.roi_x, options.roi_y, options.roi_width, options.roi_height) &
                       cv::Rect(0, 0, grey.cols, grey.rows);
  if (roi.area() == 0) throw InputError(what + ": roi lies outside the image");
  region(roi).setTo(255);
  return region;
}

// Glare in the region: saturated blobs larger than a speck, out to twice their radius (the
// halo). Specks stay: a saturated highlight belongs to a light bead (under uneven light the
// light beads' highlights saturate on the bright side only; dropping them there would thin the
// band on that side and pull its centre toward the dark side).
cv::Mat GlareMask(const cv::Mat& bgr, const cv::Mat& region, const BandResult& res, const BandOptions& options) {
  cv::Mat chmax, sat;
  {
    std::vector<cv::Mat> chs;
    cv::split(bgr, chs);
    chmax = cv::max(cv::max(chs[0], chs[1]), chs[2]);
  }
  cv::threshold(chmax, sat, options.saturation_level - 1, 255, cv::THRESH_BINARY);
  sat &= region;
  if (cv::countNonZero(sat) == 0) return sat;
  const double min_area = res.rim_found ? M_PI * std::pow(0.02 * res.rim.r, 2) : 5e-4 * cv::countNonZero(region);
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(sat, labels, stats, cents);
  cv::Mat glare = cv::Mat::zeros(sat.size(), CV_8U);
  for (int i = 1; i < n; ++i) {
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < min_area) continue;
    const double rho = std::sqrt(area / M_PI);
    glare.setTo(255, labels == i);
    cv::circle(glare, cv::Point2d(cents.at<double>(i, 0), cents.at<double>(i, 1)),
               static_cast<int>(std::ceil(2 * rho + 2)), 255, cv::FILLED);
  }
  cv::dilate(glare, sat, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  return sat;
}

// The illumination B(u, v): a polynomial in the box's normalised coordinates fitted to
// log(1 + grey) of the dark beads (iteratively reweighted: first the pixels below the
// all-pixel fit, then within -4 .. +2.5 robust sigma of the median residual).
struct Illumination {
  int order = 0, nt = 0;
  double u0 = 0, v0 = 0, us = 1;
  Eigen::VectorXd coef;
  double sigma_dark = 0;  // robust spread of the dark beads' log grey about B

  double At(double x, double y, std::vector<double>& mono) const {
    Monomials(order, (x - u0) / us, (y - v0) / us, mono.data());
    double bgv = 0;
    for (int k = 0; k < nt; ++k) bgv += coef[k] * mono[k];
    return bgv;
  }
};

Illumination FitIllumination(const cv::Mat& grey, const std::vector<cv::Point>& pts, const cv::Rect& box, int order) {
  Illumination ill;
  ill.order = order;
  ill.nt = NumTerms(order);
  const int nt = ill.nt;
  const size_t stride = std::max<size_t>(1, pts.size() / 30000);
  ill.u0 = box.x + 0.5 * box.width;
  ill.v0 = box.y + 0.5 * box.height;
  ill.us = 0.5 * std::max(box.width, box.height);
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> ys;
  for (size_t i = 0; i < pts.size(); i += stride) {
    Eigen::VectorXd m(nt);
    Monomials(order, (pts[i].x - ill.u0) / ill.us, (pts[i].y - ill.v0) / ill.us, m.data());
    rows.push_back(m);
    ys.push_back(std::log1p(double(grey.at<std::uint8_t>(pts[i]))));
  }
  const size_t ns = rows.size();
  std::vector<char> keep(ns, 1);
  ill.coef = Eigen::VectorXd::Zero(nt);
  for (int it = 0; it < 8; ++it) {
    Eigen::MatrixXd A(nt, nt);
    A.setZero();
    Eigen::VectorXd b = Eigen::VectorXd::Zero(nt);
    int nk = 0;
    for (size_t i = 0; i < ns; ++i)
      if (keep[i]) {
        A.selfadjointView<Eigen::Lower>().rankUpdate(rows[i]);
        b += rows[i] * ys[i];
        ++nk;
      }
    if (nk < nt * 4) break;
    ill.coef = A.selfadjointView<Eigen::Lower>().ldlt().solve(b);
    std::vector<double> res_all(ns), res_kept;
    for (size_t i = 0; i < ns; ++i) {
      res_all[i] = ys[i] - rows[i].dot(ill.coef);
      if (keep[i]) res_kept.push_back(res_all[i]);
    }
    const double med = MedianOf(res_kept);
    std::vector<double> dev;
    for (double r : res_kept) dev.push_back(std::abs(r - med));
    ill.sigma_dark = 1.4826 * MedianOf(dev) + 1e-6;
    for (size_t i = 0; i < ns; ++i)
      keep[i] = it == 0 ? res_all[i] < 0
                        : (res_all[i] - med < 2.5 * ill.sigma_dark && res_all[i] - med > -4 * ill.sigma_dark);
  }
  return ill;
}

// q = log(1 + grey) - B for every valid pixel of the box (0 elsewhere); every 8th pixel along
// the diagonals is kept in `samples` for the thresholds.
cv::Mat LogRatioMap(const cv::Mat& grey, const cv::Mat& valid, const cv::Rect& box, const Illumination& ill,
                    std::vector<double>& samples) {
  cv::Mat q(grey.rows, grey.cols, CV_32F, cv::Scalar(0));
  std::vector<double> mono(ill.nt);
  for (int y = box.y; y < box.y + box.height; ++y) {
    const std::uint8_t* vm = valid.ptr<std::uint8_t>(y);
    const std::uint8_t* gl = grey.ptr<std::uint8_t>(y);
    float* qr = q.ptr<float>(y);
    for (int x = box.x; x < box.x + box.width; ++x) {
      if (!vm[x]) continue;
      qr[x] = static_cast<float>(std::log1p(double(gl[x])) - ill.At(x, y, mono));
      if (((x + y) & 7) == 0) samples.push_back(qr[x]);
    }
  }
  return q;
}

// The axial light profile: per axial pixel the (linear) light fraction over the middle
// streamwise fraction of the region, then in bins of bin_px, keeping bins with enough pixels.
void AxialProfile(const std::vector<cv::Point>& pts, const cv::Mat& q, double thr, double light_ratio_m1, int na,
                  const BandOptions& options, BandResult& res) {
  const bool ax = options.axis == ImageAxis::kX;
  std::vector<int> smin(na, 1 << 30), smax(na, -1);
  for (const cv::Point& p : pts) {
    const int a = ax ? p.x : p.y, s = ax ? p.y : p.x;
    smin[a] = std::min(smin[a], s);
    smax[a] = std::max(smax[a], s);
  }
  std::vector<double> cnt(na, 0), lit(na, 0);
  double total = 0, total_lit = 0;
  for (const cv::Point& p : pts) {
    const int a = ax ? p.x : p.y, s = ax ? p.y : p.x;
    const double mid = 0.5 * (smin[a] + smax[a]), half = 0.5 * (smax[a] - smin[a] + 1) * options.streamwise_fraction;
    if (std::abs(s - mid) > half) continue;
    // Linear light map: (L/B - 1) / (L_light/B - 1), so that bead-scale smoothing mixes light and
    // dark linearly (a thresholded map would shrink isolated light beads and narrow the band).
    const double qq = q.at<float>(p);
    const double l = options.binary_map ? double(qq > thr) : std::clamp((std::expm1(qq)) / light_ratio_m1, -0.5, 1.5);
    cnt[a] += 1;
    lit[a] += l;
    total += 1;
    total_lit += l;
  }
  res.light_fraction = total ? double(total_lit) / total : 0;
  std::vector<double> bc, bl, pos;
  for (int a0 = 0; a0 < na; a0 += options.bin_px) {
    double c = 0, l = 0, m = 0;
    for (int a = a0; a < std::min(na, a0 + options.bin_px); ++a) {
      c += cnt[a];
      l += lit[a];
      m += cnt[a] * a;
    }
    if (c > 0) {
      bc.push_back(c);
      bl.push_back(l);
      pos.push_back(m / c);
    }
  }
  const double cmax = bc.empty() ? 0 : *std::max_element(bc.begin(), bc.end());
  for (size_t i = 0; i < bc.size(); ++i)
    if (bc[i] >= options.min_column_fraction * cmax && bc[i] >= 3) {
      res.profile.position_px.push_back(pos[i]);
      res.profile.fraction.push_back(bl[i] / bc[i]);
      res.profile.pixels.push_back(bc[i]);
    }
}

}  // namespace

BandResult MeasureBand(const calibration::Raster& image, const BandOptions& options,
                       const calibration::Intrinsics* intrinsics, const std::string& what) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(what + ": band options: " + why);
  if (image.empty()) throw InputError(what + ": empty image");
  calibration::Raster work_raster;
  const calibration::Raster* src = nullptr;
  const cv::Mat bgr = PrepareImage(image, intrinsics, what, work_raster, src);
  BandResult res;
  // Rim (for the scale, and the region when no ROI is given). Undistortion is already done.
  try {
    const calibration::TopViewResult tv = calibration::CalibrateTopView(*src, options.top_view, nullptr, what);
    res.rim_found = true;
    res.rim = tv.view.rim;
    res.has_scale = true;
    res.metres_per_px = tv.view.metres_per_px_axial;
  } catch (const InputError& e) {
    if (options.roi_width == 0)
      throw InputError(std::string(e.what()) + "; give the free-surface region with --roi x,y,w,h");
  }

  // Brightness: the plain grey level (a weighted sum of the 8-bit channels), not Lab L*: an
  // illumination factor k scales grey by k (k^(1/gamma) for gamma-encoded values), while L*
  // = 116 Y^(1/3) - 16 has an offset, so dividing by the illumination would not cancel it.
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat region = SurfaceRegion(grey, res, options, what);
  const cv::Mat sat = GlareMask(bgr, region, res, options);
  // Bead-scale smoothing of the lightness: each bead's shading (limb, highlight) averages out,
  // so light and dark beads separate cleanly.
  {
    const double sm = options.smoothing_px > 0 ? options.smoothing_px
                      : res.rim_found          ? std::max(1.0, 0.006 * res.rim.r)
                                               : std::max(1.0, 0.003 * std::max(options.roi_width, options.roi_height));
    cv::GaussianBlur(grey, grey, cv::Size(0, 0), sm);
  }
  cv::Mat valid = region & ~sat;
  res.glare_pixels = cv::countNonZero(region & sat);
  const cv::Rect box = cv::boundingRect(valid);
  if (box.area() == 0) throw InputError(what + ": region fully covered by glare");
  res.roi_x = box.x;
  res.roi_y = box.y;
  res.roi_width = box.width;
  res.roi_height = box.height;

  std::vector<cv::Point> pts;
  cv::findNonZero(valid, pts);
  const Illumination ill = FitIllumination(grey, pts, box, options.background_order);
  std::vector<double> qs;
  const cv::Mat q = LogRatioMap(grey, valid, box, ill, qs);
  double thr = options.light_threshold;
  if (thr == 0) {  // automatic: half the median of what stands 4 sigma above the dark beads
    std::vector<double> cand;
    for (double v : qs)
      if (v > 4 * ill.sigma_dark) cand.push_back(v);
    if (cand.size() < std::max<size_t>(5, qs.size() / 2000)) {
      res.peak.message = "no light beads found in the region";
      return res;
    }
    thr = std::max(0.5 * MedianOf(cand), 4 * ill.sigma_dark);
  }
  // Light-bead level: median q of the pixels above the threshold.
  double light_ratio_m1 = 0;
  {
    std::vector<double> above;
    for (double v : qs)
      if (v > thr) above.push_back(v);
    light_ratio_m1 = above.empty() ? std::expm1(2 * thr) : std::expm1(MedianOf(above));
    if (!(light_ratio_m1 > 0)) light_ratio_m1 = 1.0;
  }
  res.light_threshold = thr;

  // Streamwise averaging. a = axial coordinate (column for axis x), s = streamwise.
  const bool ax = options.axis == ImageAxis::kX;
  AxialProfile(pts, q, thr, light_ratio_m1, ax ? bgr.cols : bgr.rows, options, res);
  const auto& P = res.profile;
  if (static_cast<int>(P.position_px.size()) < options.fit.NumParameters() + 3) {
    res.peak.message = fmt::format("profile too short ({} points)", P.position_px.size());
    return res;
  }
  core::BandFit band = core::FitBandProfile(P.position_px, P.fraction, P.pixels, options.fit);
  res.fit = std::move(band.fit);
  res.peak = std::move(band.peak);
  if (res.fit.peaks.empty()) return res;
  if (res.has_scale) {
    const double c0 = ax ? res.rim.cx : res.rim.cy;
    res.center_m = (res.peak.center - c0) * res.metres_per_px;
    res.sigma_m = res.peak.sigma * res.metres_per_px;
    res.center_err_m = res.peak.center_err * res.metres_per_px;
    res.sigma_err_m = res.peak.sigma_err * res.metres_per_px;
  }
  return res;
}

}  // namespace tumbler::imaging
