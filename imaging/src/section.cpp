#include "tumbler/imaging/section.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/core/error.h"

namespace tumbler::imaging {
namespace {

cv::Mat Wrap(const calibration::Raster& r) {
  return cv::Mat(r.height, r.width, CV_8UC(r.channels), const_cast<std::uint8_t*>(r.data.data()));
}

}  // namespace

bool SectionOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(diameter > 0) || !std::isfinite(diameter)) return fail("diameter: expected a size > 0 (m)");
  if (!(rim_margin_px >= 0)) return fail("rim margin: expected >= 0 px");
  if (kmeans_samples < 100) return fail("kmeans samples: expected >= 100");
  if (kmeans_attempts < 1) return fail("kmeans attempts: expected >= 1");
  if (!(blur_px >= 0)) return fail("blur: expected >= 0 px");
  if (!(lightness_blur_px >= 0)) return fail("lightness blur: expected >= 0 px");
  if (!(chroma_weight > 0) || !std::isfinite(chroma_weight)) return fail("chroma weight: expected > 0");
  if (method != SectionMethod::kTwoStage && method != SectionMethod::kKmeans3) return fail("method: unknown");
  if (mode_px < 0 || (mode_px > 0 && mode_px % 2 == 0)) return fail("mode filter: expected 0 or an odd size (px)");
  if (!(surface_coverage > 0 && surface_coverage < 1)) return fail("surface coverage: expected (0, 1)");
  if (!(smoothing_px >= 0)) return fail("smoothing: expected >= 0 px");
  if (!(min_band_level > 0 && min_band_level <= 1)) return fail("min band level: expected (0, 1]");
  if (row_step_px < 0) return fail("row step: expected >= 0 px");
  if (!std::isfinite(plane_x)) return fail("plane x: expected a finite value (m)");
  if (max_work_side_px != 0 && max_work_side_px < 64) return fail("max work side: expected 0 or >= 64 px");
  return outline.IsValid(why);
}

std::string SectionResult::BriefReport() const {
  return fmt::format("section: circle ({:.1f}, {:.1f}) r {:.1f} px; light {:.3f}, dark {:.3f}, "
                     "gelatin {:.3f}; free surface {}; band on {} rows",
                     circle.cx, circle.cy, circle.r, fraction_light, fraction_dark, fraction_gelatin,
                     surface_found ? fmt::format("at y = {:.1f} px", surface_y) : std::string("not found"),
                     band.size());
}

ObservationTable MakeSectionBandTable(const SectionResult& r, double plane_x) {
  if (!r.surface_found) throw InputError("section: no free surface found, so no depth for the band");
  ObservationTable t;
  t.name = tables::kSectionBand;
  std::vector<double> px, depth, left, right, y, lp, rp;
  std::vector<std::int64_t> lw, rw;
  for (const SectionBandRow& b : r.band) {
    px.push_back(plane_x);
    depth.push_back((b.y - r.surface_y) * r.metres_per_px);
    left.push_back((b.left - r.circle.cx) * r.metres_per_px);
    right.push_back((b.right - r.circle.cx) * r.metres_per_px);
    y.push_back(b.y);
    lp.push_back(b.left);
    rp.push_back(b.right);
    lw.push_back(b.left_at_wall);
    rw.push_back(b.right_at_wall);
  }
  t.AddReal("plane_x", "m", px);
  t.AddReal("depth", "m", depth);
  t.AddReal("left", "m", left);
  t.AddReal("right", "m", right);
  t.AddReal("y_px", "px", y);
  t.AddReal("left_px", "px", lp);
  t.AddReal("right_px", "px", rp);
  t.AddInteger("left_at_wall", "1", lw);
  t.AddInteger("right_at_wall", "1", rw);
  t.attributes["source"] = "tumbler section";
  return t;
}

void WriteLabels(const SectionResult& result, const std::filesystem::path& file) {
  calibration::WritePng(result.labels, file);
}

SectionResult SegmentSection(const calibration::Raster& image, const SectionOptions& options,
                             const std::string& what) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(what + ": section options: " + why);
  if (image.empty()) throw InputError(what + ": empty image");
  SectionResult res;
  const calibration::Outline outline = calibration::FindOutline(image, options.outline, nullptr, what);
  res.circle = outline.circle;
  res.metres_per_px = options.diameter / (2 * res.circle.r);

  cv::Mat bgr = Wrap(image);
  if (image.channels == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
  // Optional work copy at reduced resolution.
  double s = 1.0;
  if (options.max_work_side_px > 0 && std::max(bgr.cols, bgr.rows) > options.max_work_side_px) {
    s = double(options.max_work_side_px) / std::max(bgr.cols, bgr.rows);
    cv::Mat small;
    cv::resize(bgr, small, cv::Size(), s, s, cv::INTER_AREA);
    bgr = small;
  }
  const double cx = (res.circle.cx + 0.5) * s - 0.5, cy = (res.circle.cy + 0.5) * s - 0.5;
  const double r = res.circle.r * s;
  const int W = bgr.cols, H = bgr.rows;
  const double margin = options.rim_margin_px > 0 ? options.rim_margin_px * s : r / 150 + 1;
  const double rin = r - margin;

  // Inside mask and the rows/columns it spans.
  cv::Mat inside = cv::Mat::zeros(H, W, CV_8U);
  cv::circle(inside, cv::Point(cvRound(cx * 16), cvRound(cy * 16)), cvRound(rin * 16), 255, cv::FILLED, cv::LINE_8, 4);
  const cv::Rect box = cv::boundingRect(inside);

  cv::Mat lab;
  cv::cvtColor(bgr(box), lab, cv::COLOR_BGR2Lab);
  const double blur = options.blur_px > 0 ? options.blur_px * s : std::max(0.7, r / 600);
  cv::GaussianBlur(lab, lab, cv::Size(0, 0), blur);
  const cv::Mat in_box = inside(box);
  // Lightness for the dark/light decision, smoothed at the bead scale (a dark bead's highlight
  // must not pass for a light bead).
  cv::Mat lightness;
  cv::extractChannel(lab, lightness, 0);
  const double lblur = options.lightness_blur_px > 0 ? options.lightness_blur_px * s : 0.006 * r;
  if (lblur > blur) cv::GaussianBlur(lightness, lightness, cv::Size(0, 0), std::sqrt(lblur * lblur - blur * blur));

  // k-means on a sample of inside pixels.
  std::vector<cv::Point> in_pts;
  cv::findNonZero(in_box, in_pts);
  if (in_pts.size() < 300) throw InputError(what + ": tumbler outline too small to segment");
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<size_t> pick(0, in_pts.size() - 1);
  const int ns = std::min<int>(options.kmeans_samples, static_cast<int>(in_pts.size()));
  cv::Mat samples(ns, 3, CV_32F);
  for (int i = 0; i < ns; ++i) {
    const cv::Vec3b v = lab.at<cv::Vec3b>(in_pts[pick(rng)]);
    for (int c = 0; c < 3; ++c) samples.at<float>(i, c) = float(v[c] * (c ? options.chroma_weight : 1.0));
  }
  cv::setRNGSeed(static_cast<int>(options.seed));
  const auto crit = cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.05);
  // Class centres (gelatin, dark, light) in the weighted space (L, w a, w b) and, for the
  // two-stage method, the chroma centres and the lightness split.
  float cen[3][3];
  const float cw = static_cast<float>(options.chroma_weight);
  bool two_stage = options.method == SectionMethod::kTwoStage;
  float gel_ab[2] = {0, 0}, bead_ab[2] = {0, 0}, l_split = 0;
  if (two_stage) {
    cv::Mat ab = samples.colRange(1, 3).clone();
    cv::Mat lab2, c2;
    cv::kmeans(ab, 2, lab2, crit, options.kmeans_attempts, cv::KMEANS_PP_CENTERS, c2);
    auto chroma = [&](int k) { return std::hypot(c2.at<float>(k, 0) / cw - 128, c2.at<float>(k, 1) / cw - 128); };
    const int g = chroma(0) > chroma(1) ? 0 : 1;
    const double sep = std::hypot(c2.at<float>(0, 0) - c2.at<float>(1, 0), c2.at<float>(0, 1) - c2.at<float>(1, 1)) / cw;
    std::vector<float> bead_l;
    for (int i = 0; i < ns; ++i)
      if (lab2.at<int>(i) != g) bead_l.push_back(samples.at<float>(i, 0));
    if (sep < 8 || bead_l.size() < 50) {
      two_stage = false;  // gelatin not distinguishable by colour: plain k-means
    } else {
      gel_ab[0] = c2.at<float>(g, 0);
      gel_ab[1] = c2.at<float>(g, 1);
      bead_ab[0] = c2.at<float>(1 - g, 0);
      bead_ab[1] = c2.at<float>(1 - g, 1);
      cv::Mat lm(static_cast<int>(bead_l.size()), 1, CV_32F, bead_l.data()), ll, lc;
      cv::kmeans(lm, 2, ll, crit, options.kmeans_attempts, cv::KMEANS_PP_CENTERS, lc);
      const float lo = std::min(lc.at<float>(0), lc.at<float>(1)), hi = std::max(lc.at<float>(0), lc.at<float>(1));
      l_split = 0.5f * (lo + hi);
      cen[0][0] = 0;  // gelatin lightness: mean of gelatin samples
      double gl = 0;
      int ng = 0;
      for (int i = 0; i < ns; ++i)
        if (lab2.at<int>(i) == g) { gl += samples.at<float>(i, 0); ++ng; }
      cen[0][0] = static_cast<float>(ng ? gl / ng : 0);
      cen[0][1] = gel_ab[0]; cen[0][2] = gel_ab[1];
      cen[1][0] = lo; cen[1][1] = bead_ab[0]; cen[1][2] = bead_ab[1];
      cen[2][0] = hi; cen[2][1] = bead_ab[0]; cen[2][2] = bead_ab[1];
    }
  }
  if (!two_stage) {
    cv::Mat km_labels, centers;
    cv::kmeans(samples, 3, km_labels, crit, options.kmeans_attempts, cv::KMEANS_PP_CENTERS, centers);
    int order[3] = {0, 1, 2};
    std::sort(order, order + 3, [&](int a, int b) { return centers.at<float>(a, 0) < centers.at<float>(b, 0); });
    const int cls_of_rank[3] = {1, 0, 2};  // darkest = dark, middle = gelatin, lightest = light
    for (int rank = 0; rank < 3; ++rank)
      for (int c = 0; c < 3; ++c) cen[cls_of_rank[rank]][c] = centers.at<float>(order[rank], c);
  }
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 3; ++c) res.class_lab[k][c] = cen[k][c] / (c ? cw : 1.0f);
  // Per pixel -> class masks (0/1 per class).
  cv::Mat cls_mask[3];
  for (auto& m : cls_mask) m = cv::Mat::zeros(box.size(), CV_8U);
  for (int y = 0; y < box.height; ++y) {
    const cv::Vec3b* lr = lab.ptr<cv::Vec3b>(y);
    const std::uint8_t* lrl = lightness.ptr<std::uint8_t>(y);
    const std::uint8_t* ir = in_box.ptr<std::uint8_t>(y);
    std::uint8_t* m0 = cls_mask[0].ptr<std::uint8_t>(y);
    std::uint8_t* m1 = cls_mask[1].ptr<std::uint8_t>(y);
    std::uint8_t* m2 = cls_mask[2].ptr<std::uint8_t>(y);
    for (int x = 0; x < box.width; ++x) {
      if (!ir[x]) continue;
      const float L = lr[x][0], a = lr[x][1] * cw, b = lr[x][2] * cw;
      int bc = 0;
      if (two_stage) {
        const float dg = (a - gel_ab[0]) * (a - gel_ab[0]) + (b - gel_ab[1]) * (b - gel_ab[1]);
        const float db = (a - bead_ab[0]) * (a - bead_ab[0]) + (b - bead_ab[1]) * (b - bead_ab[1]);
        bc = dg < db ? 0 : (lrl[x] < l_split ? 1 : 2);
      } else {
        float best = 1e30f;
        for (int k = 0; k < 3; ++k) {
          const float d0 = L - cen[k][0], d1 = a - cen[k][1], d2 = b - cen[k][2];
          const float d = d0 * d0 + d1 * d1 + d2 * d2;
          if (d < best) {
            best = d;
            bc = k;
          }
        }
      }
      (bc == 0 ? m0 : bc == 1 ? m1 : m2)[x] = 1;
    }
  }
  // Mode filter: the class with the largest count in the window wins.
  const int mode = options.mode_px > 0 ? options.mode_px : 3;
  cv::Mat cnt[3];
  for (int k = 0; k < 3; ++k) cv::boxFilter(cls_mask[k], cnt[k], CV_16U, cv::Size(mode, mode), cv::Point(-1, -1), false);
  cv::Mat lab_small = cv::Mat::zeros(H, W, CV_8U);
  cv::Mat lb = lab_small(box);
  long long n_in = 0, n_cls[3] = {0, 0, 0};
  for (int y = 0; y < box.height; ++y) {
    const std::uint8_t* ir = in_box.ptr<std::uint8_t>(y);
    const std::uint16_t* c0 = cnt[0].ptr<std::uint16_t>(y);
    const std::uint16_t* c1 = cnt[1].ptr<std::uint16_t>(y);
    const std::uint16_t* c2 = cnt[2].ptr<std::uint16_t>(y);
    std::uint8_t* out = lb.ptr<std::uint8_t>(y);
    for (int x = 0; x < box.width; ++x) {
      if (!ir[x]) continue;
      int k = 0;
      if (c1[x] > c0[x]) k = 1;
      if (c2[x] > (k == 0 ? c0[x] : c1[x])) k = 2;
      out[x] = static_cast<std::uint8_t>(k + 1);  // 1 gelatin, 2 dark, 3 light
      ++n_in;
      ++n_cls[k];
    }
  }
  res.fraction_gelatin = double(n_cls[0]) / n_in;
  res.fraction_dark = double(n_cls[1]) / n_in;
  res.fraction_light = double(n_cls[2]) / n_in;

  // Free surface: bead coverage per row.
  std::vector<double> cover(H, 0.0);
  for (int y = box.y; y < box.y + box.height; ++y) {
    const std::uint8_t* row = lab_small.ptr<std::uint8_t>(y);
    int nin = 0, nb = 0;
    for (int x = box.x; x < box.x + box.width; ++x) {
      nin += row[x] != 0;
      nb += row[x] >= 2;
    }
    cover[y] = nin > 0 ? double(nb) / nin : 0.0;
  }
  const int hw = std::max(1, static_cast<int>(r / 100));
  for (int y = box.y + hw; y < box.y + box.height - hw; ++y) {
    double m = 0;
    for (int k = -hw; k <= hw; ++k) m += cover[y + k];
    if (m / (2 * hw + 1) >= options.surface_coverage) {
      res.surface_found = true;
      res.surface_y = y;
      break;
    }
  }

  // Band per row: smoothed light fraction among bead pixels.
  if (res.surface_found) {
    cv::Mat light_f, bead_f;
    cv::Mat l8 = (lab_small == 3), b8 = (lab_small >= 2);
    l8.convertTo(light_f, CV_32F, 1.0 / 255);
    b8.convertTo(bead_f, CV_32F, 1.0 / 255);
    const double sm = options.smoothing_px > 0 ? options.smoothing_px * s : std::max(1.0, r / 40);
    cv::GaussianBlur(light_f, light_f, cv::Size(0, 0), sm, 0.5 * sm);
    cv::GaussianBlur(bead_f, bead_f, cv::Size(0, 0), sm, 0.5 * sm);
    const int y_end = static_cast<int>(cy + rin);
    const int step = options.row_step_px > 0 ? std::max(1, cvRound(options.row_step_px * s))
                                             : std::max(1, (y_end - static_cast<int>(res.surface_y)) / 100);
    std::vector<float> f(W);
    for (int y = static_cast<int>(res.surface_y); y < y_end; y += step) {
      const double dy = y - cy;
      const double half = std::sqrt(std::max(0.0, rin * rin - dy * dy));
      const int x0 = std::max(0, static_cast<int>(std::ceil(cx - half))), x1 = std::min(W - 1, static_cast<int>(std::floor(cx + half)));
      if (x1 - x0 < 8) continue;
      const float* lr = light_f.ptr<float>(y);
      const float* br = bead_f.ptr<float>(y);
      int xm = -1;
      float level = 0;
      for (int x = x0; x <= x1; ++x) {
        f[x] = br[x] > 0.2f ? lr[x] / br[x] : 0.f;
        if (f[x] > level) {
          level = f[x];
          xm = x;
        }
      }
      if (xm < 0 || level < options.min_band_level) continue;
      const float h = 0.5f * level;
      int a = xm;
      while (a > x0 && f[a] >= h) --a;
      int b = xm;
      while (b < x1 && f[b] >= h) ++b;
      if (f[a] >= h || f[b] >= h) continue;  // runs into the shell
      const double left = a + (h - f[a]) / (f[a + 1] - f[a]);
      const double right = (b - 1) + (f[b - 1] - h) / (f[b - 1] - f[b]);
      SectionBandRow row;
      row.y = (y + 0.5) / s - 0.5;
      row.left = (left + 0.5) / s - 0.5;
      row.right = (right + 0.5) / s - 0.5;
      row.level = level;
      // Within a smoothing length of the shell: the band runs into the wall there.
      // The edge is a real band edge only if dark beads lie beyond it; otherwise the band runs
      // into the wall (smoothed dark-bead density never reaches 0.25 between edge and shell).
      float dark_l = 0, dark_r = 0;
      for (int x = x0; x <= a; ++x) dark_l = std::max(dark_l, br[x] - lr[x]);
      for (int x = b; x <= x1; ++x) dark_r = std::max(dark_r, br[x] - lr[x]);
      row.left_at_wall = dark_l < 0.25f;
      row.right_at_wall = dark_r < 0.25f;
      res.band.push_back(row);
    }
    res.surface_y = (res.surface_y + 0.5) / s - 0.5;
  }

  // Labels at full resolution.
  cv::Mat labels;
  if (s < 1) {
    cv::resize(lab_small, labels, image.channels ? cv::Size(image.width, image.height) : cv::Size(), 0, 0, cv::INTER_NEAREST);
  } else {
    labels = lab_small;
  }
  res.labels.width = labels.cols;
  res.labels.height = labels.rows;
  res.labels.channels = 1;
  res.labels.data.assign(labels.datastart, labels.dataend);
  return res;
}

}  // namespace tumbler::imaging
