#include "tumbler/imaging/section.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/core/band_edges.h"
#include "tumbler/core/error.h"
#include "tumbler/core/section_band.h"
#include "tumbler/core/store.h"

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
  return fmt::format(
      "section: circle ({:.1f}, {:.1f}) r {:.1f} px; light {:.3f}, dark {:.3f}, "
      "gelatin {:.3f}; free surface {}; band on {} rows",
      circle.cx, circle.cy, circle.r, fraction_light, fraction_dark, fraction_gelatin,
      surface_found ? fmt::format("at y = {:.1f} px", surface_y) : std::string("not found"), band.size());
}

ObservationTable MakeSectionBandTable(const SectionResult& r, double plane_x) {
  if (!r.surface_found) throw InputError("section: no free surface found, so no depth for the band");
  std::vector<core::SectionBandRow> rows;
  std::vector<double> y, lp, rp;
  for (const SectionBandRow& b : r.band) {
    core::SectionBandRow row;
    row.plane_x = plane_x;
    row.depth = (b.y - r.surface_y) * r.metres_per_px;
    row.y = (r.circle.cy - b.y) * r.metres_per_px;  // image y grows downward; the circle's centre is the axis
    row.left = (b.left - r.circle.cx) * r.metres_per_px;
    row.right = (b.right - r.circle.cx) * r.metres_per_px;
    row.level = b.level;
    row.left_at_wall = b.left_at_wall;
    row.right_at_wall = b.right_at_wall;
    rows.push_back(row);
    y.push_back(b.y);
    lp.push_back(b.left);
    rp.push_back(b.right);
  }
  ObservationTable t = core::MakeSectionBandTable(rows, "tumbler section");
  t.AddReal("y_px", "px", y);
  t.AddReal("left_px", "px", lp);
  t.AddReal("right_px", "px", rp);
  return t;
}

void WriteLabels(const SectionResult& result, const std::filesystem::path& file) {
  calibration::WritePng(result.labels, file);
}

void WriteSectionStore(const std::filesystem::path& file, const SectionResult& result, double plane_x,
                       const std::string& image, double diameter, const std::string& author) {
  StoreWriterOptions so;
  so.author = author;
  StoreWriter w(file, so);
  FileMeta meta;
  meta.kind = FileKind::kExperiment;
  meta.source_name = image;
  meta.extra["diameter_m"] = diameter;
  w.WriteMeta(meta);
  w.WriteTable(MakeSectionBandTable(result, plane_x));
  w.Commit();
}

namespace {

// Gelatin/bead decision and lightness of every 8-bit colour quantised to 5 bits per channel
// (32768 bins, the bin centres converted to Lab once): one table read per pixel.
constexpr int kQ = 5, kQShift = 8 - kQ, kQSize = 1 << (3 * kQ);
inline int QIndex(const std::uint8_t* bgr) {
  return ((bgr[0] >> kQShift) << (2 * kQ)) | ((bgr[1] >> kQShift) << kQ) | (bgr[2] >> kQShift);
}

// Lab (8-bit scaling, as cv::cvtColor on CV_8UC3) of the centres of the 32768 colour bins.
const cv::Mat& BinLab() {
  static const cv::Mat lab = [] {
    cv::Mat bgr(1, kQSize, CV_8UC3);
    for (int i = 0; i < kQSize; ++i) {
      const int b = i >> (2 * kQ), g = (i >> kQ) & ((1 << kQ) - 1), r = i & ((1 << kQ) - 1);
      const int half = 1 << (kQShift - 1);
      bgr.at<cv::Vec3b>(0, i) =
          cv::Vec3b(static_cast<std::uint8_t>((b << kQShift) + half), static_cast<std::uint8_t>((g << kQShift) + half),
                    static_cast<std::uint8_t>((r << kQShift) + half));
    }
    cv::Mat out;
    cv::cvtColor(bgr, out, cv::COLOR_BGR2Lab);
    return out;
  }();
  return lab;
}

}  // namespace

namespace {

// The disk inside the rim: per image row the span [x_lo, x_hi) of pixel centres closer than rin
// to the centre, and the bounding box of all spans.
struct DiskSpans {
  std::vector<int> x_lo, x_hi;
  cv::Rect box;
};

DiskSpans InsideSpans(int W, int H, double cx, double cy, double rin, const std::string& what) {
  DiskSpans d{std::vector<int>(H, 0), std::vector<int>(H, 0), {}};
  int y_first = H, y_last = -1, bx0 = W, bx1 = -1;
  for (int y = 0; y < H; ++y) {
    const double dy = y - cy, h2 = rin * rin - dy * dy;
    if (h2 < 0) continue;
    const double half = std::sqrt(h2);
    d.x_lo[y] = std::max(0, static_cast<int>(std::ceil(cx - half)));
    d.x_hi[y] = std::min(W, static_cast<int>(std::floor(cx + half)) + 1);
    if (d.x_hi[y] <= d.x_lo[y]) {
      d.x_hi[y] = d.x_lo[y];
      continue;
    }
    y_first = std::min(y_first, y);
    y_last = y;
    bx0 = std::min(bx0, d.x_lo[y]);
    bx1 = std::max(bx1, d.x_hi[y]);
  }
  if (y_last < y_first) throw InputError(what + ": tumbler outline too small to segment");
  d.box = cv::Rect(bx0, y_first, bx1 - bx0, y_last - y_first + 1);
  if (d.box.area() < 300) throw InputError(what + ": tumbler outline too small to segment");
  return d;
}

// The work copy of the box (integer factor f: INTER_AREA block means) for the clustering and
// the lightness map: its blurred Lab and its inside mask.
struct WorkCopy {
  int f = 1;
  cv::Rect wbox;   // work px
  cv::Mat lab;     // 8-bit Lab, blurred
  cv::Mat inside;  // 255 inside the rim
};

WorkCopy MakeWorkCopy(const cv::Mat& full, const cv::Rect& box, double cx, double cy, double rin,
                      const SectionOptions& options) {
  WorkCopy w;
  const int work_side = options.max_work_side_px > 0 ? options.max_work_side_px : 2048;
  w.f = std::max(1, (std::max(box.width, box.height) + work_side - 1) / work_side);
  const int f = w.f;
  w.wbox = cv::Rect(box.x / f, box.y / f, box.width / f, box.height / f);
  cv::Mat wbgr;
  if (f > 1)
    cv::resize(full(cv::Rect(w.wbox.x * f, w.wbox.y * f, w.wbox.width * f, w.wbox.height * f)), wbgr, w.wbox.size(), 0,
               0, cv::INTER_AREA);
  else
    wbgr = full(box);
  const double wcx = (cx + 0.5) / f - 0.5 - w.wbox.x, wcy = (cy + 0.5) / f - 0.5 - w.wbox.y, wrin = rin / f;
  w.inside = cv::Mat::zeros(w.wbox.size(), CV_8U);
  cv::circle(w.inside, cv::Point(cvRound(wcx * 16), cvRound(wcy * 16)), cvRound(wrin * 16), 255, cv::FILLED, cv::LINE_8,
             4);
  cv::cvtColor(wbgr, w.lab, cv::COLOR_BGR2Lab);
  const double blur_w = options.blur_px > 0 ? options.blur_px / f : 0.7;
  cv::GaussianBlur(w.lab, w.lab, cv::Size(0, 0), blur_w);
  return w;
}

// ns inside pixels' weighted Lab (a, b times the chroma weight), uniform over the inscribed disk
// by rejection.
cv::Mat SampleInside(const WorkCopy& w, int ns, double chroma_weight, std::mt19937& rng) {
  std::uniform_int_distribution<int> px(0, w.wbox.width - 1), py(0, w.wbox.height - 1);
  cv::Mat samples(ns, 3, CV_32F);
  for (int i = 0; i < ns;) {
    const int x = px(rng), y = py(rng);
    if (!w.inside.at<std::uint8_t>(y, x)) continue;
    const cv::Vec3b v = w.lab.at<cv::Vec3b>(y, x);
    for (int c = 0; c < 3; ++c) samples.at<float>(i, c) = float(v[c] * (c ? chroma_weight : 1.0));
    ++i;
  }
  return samples;
}

using Centres = float[3][3];  // per class (0 gelatin, 1 dark, 2 light): weighted L, a, b

// The class (0 gelatin, 1 dark, 2 light) whose centre is nearest to the weighted colour.
inline int NearestCentre(float L, float a, float b, const Centres& cen) {
  float best = 1e30f;
  int bc = 0;
  for (int k = 0; k < 3; ++k) {
    const float d0 = L - cen[k][0], d1 = a - cen[k][1], d2 = b - cen[k][2];
    const float d = d0 * d0 + d1 * d1 + d2 * d2;
    if (d < best) {
      best = d;
      bc = k;
    }
  }
  return bc;
}

// Plain 3-means on the samples: darkest centre = dark, middle = gelatin, lightest = light.
void FitThreeMeans(const cv::Mat& samples, const cv::TermCriteria& crit, int attempts, Centres& cen) {
  cv::Mat km_labels, km_centers;
  cv::kmeans(samples, 3, km_labels, crit, attempts, cv::KMEANS_PP_CENTERS, km_centers);
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return km_centers.at<float>(a, 0) < km_centers.at<float>(b, 0); });
  const int cls_of_rank[3] = {1, 0, 2};
  for (int rank = 0; rank < 3; ++rank)
    for (int c = 0; c < 3; ++c) cen[cls_of_rank[rank]][c] = km_centers.at<float>(order[rank], c);
}

// The colour model: either two-stage (gelatin vs bead by chroma, then dark vs light by the
// beads' smoothed lightness) or three classes by plain 3-means; per 5-bit colour bin the
// gelatin decision and (3-means) the class.
struct ColourModel {
  bool two_stage = false;
  bool three_means_fitted = false;
  float gel_ab[2] = {0, 0}, bead_ab[2] = {0, 0};  // two-stage chroma centres (weighted)
  cv::Mat sample_labels;                          // two-stage: the 2-means label of each sample
  int gel_label = 0;                              // which of the two is gelatin
  Centres cen = {};
  std::vector<std::uint8_t> is_gel, bin_cls;  // per colour bin

  bool BeadByChroma(float a, float b) const {
    const float dg = (a - gel_ab[0]) * (a - gel_ab[0]) + (b - gel_ab[1]) * (b - gel_ab[1]);
    const float db = (a - bead_ab[0]) * (a - bead_ab[0]) + (b - bead_ab[1]) * (b - bead_ab[1]);
    return db <= dg;
  }
};

// Fills the per-bin tables from the model: gelatin by chroma (two-stage) or the nearest of the
// three centres.
void ClassifyBins(ColourModel& m, float cw) {
  const cv::Mat& bins = BinLab();
  m.is_gel.assign(kQSize, 0);
  m.bin_cls.assign(kQSize, 0);
  for (int i = 0; i < kQSize; ++i) {
    const cv::Vec3b v = bins.at<cv::Vec3b>(0, i);
    const float L = v[0], a = v[1] * cw, b = v[2] * cw;
    if (m.two_stage) {
      m.is_gel[i] = !m.BeadByChroma(a, b);
    } else {
      const int bc = NearestCentre(L, a, b, m.cen);
      m.bin_cls[i] = static_cast<std::uint8_t>(bc);
      m.is_gel[i] = bc == 0;
    }
  }
}

// First colour stage: two-stage when the 2-means on chroma separates gelatin from beads
// (centres >= 8 apart, >= 50 bead samples), otherwise plain 3-means.
ColourModel FitColourModel(const cv::Mat& samples, const cv::TermCriteria& crit, const SectionOptions& options) {
  ColourModel m;
  const float cw = static_cast<float>(options.chroma_weight);
  m.two_stage = options.method == SectionMethod::kTwoStage;
  if (m.two_stage) {
    cv::Mat ab = samples.colRange(1, 3).clone(), c2;
    cv::kmeans(ab, 2, m.sample_labels, crit, options.kmeans_attempts, cv::KMEANS_PP_CENTERS, c2);
    auto chroma = [&](int k) { return std::hypot(c2.at<float>(k, 0) / cw - 128, c2.at<float>(k, 1) / cw - 128); };
    const int g = chroma(0) > chroma(1) ? 0 : 1;
    m.gel_label = g;
    const double sep =
        std::hypot(c2.at<float>(0, 0) - c2.at<float>(1, 0), c2.at<float>(0, 1) - c2.at<float>(1, 1)) / cw;
    int n_bead = 0;
    for (int i = 0; i < samples.rows; ++i) n_bead += m.sample_labels.at<int>(i) != g;
    if (sep < 8 || n_bead < 50) {
      m.two_stage = false;  // gelatin not distinguishable by colour: plain k-means
    } else {
      m.gel_ab[0] = c2.at<float>(g, 0);
      m.gel_ab[1] = c2.at<float>(g, 1);
      m.bead_ab[0] = c2.at<float>(1 - g, 0);
      m.bead_ab[1] = c2.at<float>(1 - g, 1);
    }
  }
  if (!m.two_stage) {
    FitThreeMeans(samples, crit, options.kmeans_attempts, m.cen);
    m.three_means_fitted = true;
  }
  ClassifyBins(m, cw);
  return m;
}

// Work scale: bead (1) mask inside the rim by the blurred Lab and the model's rule, and the
// beads' lightness (0 elsewhere).
void WorkBeadMask(const WorkCopy& w, const ColourModel& m, float cw, cv::Mat& wbead, cv::Mat& wl) {
  wbead.create(w.wbox.size(), CV_8U);
  wl.create(w.wbox.size(), CV_32F);
  std::vector<std::uint8_t> ab_bead;  // two-stage: bead (1) per (a, b) of the 8-bit Lab
  if (m.two_stage) {
    ab_bead.resize(256 * 256);
    for (int a8 = 0; a8 < 256; ++a8)
      for (int b8 = 0; b8 < 256; ++b8) ab_bead[a8 * 256 + b8] = m.BeadByChroma(a8 * cw, b8 * cw);
  }
  for (int y = 0; y < w.wbox.height; ++y) {
    const cv::Vec3b* lr = w.lab.ptr<cv::Vec3b>(y);
    const std::uint8_t* ir = w.inside.ptr<std::uint8_t>(y);
    std::uint8_t* mk = wbead.ptr<std::uint8_t>(y);
    float* l = wl.ptr<float>(y);
    for (int x = 0; x < w.wbox.width; ++x) {
      const bool bead = m.two_stage ? ab_bead[lr[x][1] * 256 + lr[x][2]] != 0
                                    : NearestCentre(lr[x][0], lr[x][1] * cw, lr[x][2] * cw, m.cen) != 0;
      mk[x] = (bead && ir[x]) ? 1 : 0;
      l[x] = mk[x] ? static_cast<float>(lr[x][0]) : 0.f;
    }
  }
}

// Bead radius in work px from the unsmoothed colour classes at full resolution (every 4th row
// of the disk): along rows the bead/non-bead transitions count 2 / pi of the perimeter, so
// R = 4 A / (pi T). 0 when no transition is seen.
double BeadRadiusWork(const cv::Mat& full, const DiskSpans& d, const ColourModel& m, int f) {
  long long area = 0, trans = 0;
  for (int y = d.box.y; y < d.box.y + d.box.height; y += 4) {
    const std::uint8_t* p = full.ptr<std::uint8_t>(y);
    int prev = -1;
    for (int X = d.x_lo[y]; X < d.x_hi[y]; ++X) {
      const int bead = m.is_gel[QIndex(p + 3 * X)] ? 0 : 1;
      area += bead;
      if (prev >= 0) trans += bead != prev;
      prev = bead;
    }
  }
  return trans > 0 ? 4.0 * static_cast<double>(area) / (std::numbers::pi * static_cast<double>(trans)) / f : 0.0;
}

// Second colour stage (two-stage): dark vs light by 2-means on the smoothed lightness of bead
// pixels; returns the split (in smoothed-lightness units) and sets the model's three centres.
// With too few bead pixels the model falls back to 3-means (and its bin tables are refilled).
float SplitLightness(const WorkCopy& w, const cv::Mat& wbead, const cv::Mat& wls, const cv::Mat& wm,
                     const cv::Mat& samples, const cv::TermCriteria& crit, const SectionOptions& options,
                     std::mt19937& rng, ColourModel& m) {
  const int ns = samples.rows;
  float l_split = 0;
  std::vector<float> bl;
  bl.reserve(static_cast<std::size_t>(ns));
  std::uniform_int_distribution<int> qx(0, w.wbox.width - 1), qy(0, w.wbox.height - 1);
  for (int tries = 0; tries < 50 * ns && static_cast<int>(bl.size()) < ns; ++tries) {
    const int x = qx(rng), y = qy(rng);
    if (wbead.at<std::uint8_t>(y, x)) bl.push_back(wls.at<float>(y, x) / std::max(wm.at<float>(y, x), 1e-3f));
  }
  if (m.two_stage && bl.size() >= 50) {
    cv::Mat lm(static_cast<int>(bl.size()), 1, CV_32F, bl.data()), ll, lc;
    cv::kmeans(lm, 2, ll, crit, options.kmeans_attempts, cv::KMEANS_PP_CENTERS, lc);
    const float lo = std::min(lc.at<float>(0), lc.at<float>(1)), hi = std::max(lc.at<float>(0), lc.at<float>(1));
    l_split = 0.5f * (lo + hi);
    double gl = 0;
    int ng = 0;
    for (int i = 0; i < ns; ++i)
      if (m.sample_labels.at<int>(i) == m.gel_label) {
        gl += samples.at<float>(i, 0);
        ++ng;
      }
    m.cen[0][0] = static_cast<float>(ng ? gl / ng : 0);
    m.cen[0][1] = m.gel_ab[0];
    m.cen[0][2] = m.gel_ab[1];
    m.cen[1][0] = lo;
    m.cen[1][1] = m.bead_ab[0];
    m.cen[1][2] = m.bead_ab[1];
    m.cen[2][0] = hi;
    m.cen[2][1] = m.bead_ab[0];
    m.cen[2][2] = m.bead_ab[1];
  } else if (m.two_stage) {
    m.two_stage = false;  // too few bead pixels for a split; classes from the 3-means below
  }
  if (!m.two_stage && !m.three_means_fitted) {
    FitThreeMeans(samples, crit, options.kmeans_attempts, m.cen);
    m.three_means_fitted = true;
    ClassifyBins(m, static_cast<float>(options.chroma_weight));
  }
  return l_split;
}

// Full resolution: class per pixel of the box (0 gelatin, 1 dark, 2 light; 3 outside); the
// two-stage dark/light comes from the work-scale light map.
cv::Mat ClassPerPixel(const cv::Mat& full, const DiskSpans& d, const WorkCopy& w, const ColourModel& m,
                      const cv::Mat& wlight) {
  const cv::Rect& box = d.box;
  const int f = w.f;
  cv::Mat cls(box.size(), CV_8U, cv::Scalar(3));
  std::vector<int> wcol(static_cast<std::size_t>(full.cols));  // full-resolution column -> work column
  for (int X = 0; X < full.cols; ++X) wcol[X] = std::clamp(X / f - w.wbox.x, 0, w.wbox.width - 1);
  cv::parallel_for_(cv::Range(0, box.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const int Y = box.y + y;
      const std::uint8_t* p = full.ptr<std::uint8_t>(Y);
      const int wy = std::clamp(Y / f - w.wbox.y, 0, w.wbox.height - 1);
      const std::uint8_t* lw = wlight.ptr<std::uint8_t>(wy);
      std::uint8_t* c = cls.ptr<std::uint8_t>(y) - box.x;
      for (int X = d.x_lo[Y]; X < d.x_hi[Y]; ++X) {
        const int q = QIndex(p + 3 * X);
        if (m.two_stage)
          c[X] = m.is_gel[q] ? 0 : (lw[wcol[X]] ? 2 : 1);
        else
          c[X] = m.bin_cls[q];
      }
    }
  });
  return cls;
}

// Mode filter: the class with the largest count in the window wins (ties: gelatin, dark, light
// in that order); written into the label image (0 outside, 1 gelatin, 2 dark, 3 light); sets
// the class fractions of the inside pixels.
void ModeFilterLabels(const cv::Mat& cls, const DiskSpans& d, int mode, cv::Mat& labels, SectionResult& res) {
  const cv::Rect& box = d.box;
  const int mh = mode / 2;
  std::vector<long long> cls_rows(static_cast<std::size_t>(box.height) * 3, 0);
  cv::parallel_for_(cv::Range(0, box.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const int Y = box.y + y;
      if (d.x_hi[Y] <= d.x_lo[Y]) continue;
      const int ya = std::max(0, y - mh), yb = std::min(box.height - 1, y + mh);
      const std::uint8_t* c = cls.ptr<std::uint8_t>(y);
      std::uint8_t* out = labels.ptr<std::uint8_t>(Y) + box.x;
      long long* nc = cls_rows.data() + 3 * static_cast<std::size_t>(y);
      for (int x = d.x_lo[Y] - box.x; x < d.x_hi[Y] - box.x; ++x) {
        const int xa = std::max(0, x - mh), xb = std::min(box.width - 1, x + mh);
        const std::uint8_t k0 = c[x];
        bool uniform = true;
        for (int yy = ya; yy <= yb && uniform; ++yy) {
          const std::uint8_t* cr = cls.ptr<std::uint8_t>(yy);
          for (int xx = xa; xx <= xb; ++xx) uniform &= cr[xx] == k0 || cr[xx] == 3;
        }
        int k = k0;
        if (!uniform) {
          int n3[4] = {0, 0, 0, 0};
          for (int yy = ya; yy <= yb; ++yy) {
            const std::uint8_t* cr = cls.ptr<std::uint8_t>(yy);
            for (int xx = xa; xx <= xb; ++xx) ++n3[cr[xx]];
          }
          k = 0;
          if (n3[1] > n3[0]) k = 1;
          if (n3[2] > n3[k]) k = 2;
        }
        out[x] = static_cast<std::uint8_t>(k + 1);  // 1 gelatin, 2 dark, 3 light
        ++nc[k];
      }
    }
  });
  long long n_in = 0, n_cls[3] = {0, 0, 0};
  for (int y = 0; y < box.height; ++y)
    for (int k = 0; k < 3; ++k) {
      n_cls[k] += cls_rows[3 * static_cast<std::size_t>(y) + k];
      n_in += cls_rows[3 * static_cast<std::size_t>(y) + k];
    }
  res.fraction_gelatin = double(n_cls[0]) / n_in;
  res.fraction_dark = double(n_cls[1]) / n_in;
  res.fraction_light = double(n_cls[2]) / n_in;
}

// Free surface: the first row from the top whose bead coverage, averaged over 2 hw + 1 rows,
// reaches the options' coverage.
void FindFreeSurface(const cv::Mat& labels, const DiskSpans& d, double r, double coverage, SectionResult& res) {
  const cv::Rect& box = d.box;
  std::vector<double> cover(labels.rows, 0.0);
  for (int y = box.y; y < box.y + box.height; ++y) {
    const std::uint8_t* row = labels.ptr<std::uint8_t>(y);
    int nin = 0, nb = 0;
    for (int x = d.x_lo[y]; x < d.x_hi[y]; ++x) {
      nin += row[x] != 0;
      nb += row[x] >= 2;
    }
    cover[y] = nin > 0 ? double(nb) / nin : 0.0;
  }
  const int hw = std::max(1, static_cast<int>(r / 100));
  for (int y = box.y + hw; y < box.y + box.height - hw; ++y) {
    double m = 0;
    for (int k = -hw; k <= hw; ++k) m += cover[y + k];
    if (m / (2 * hw + 1) >= coverage) {
      res.surface_found = true;
      res.surface_y = y;
      break;
    }
  }
}

// Light and bead fractions of each gf x gf block of the labels (block means).
void BlockFractions(const cv::Mat& labels, const DiskSpans& d, int gf, cv::Mat& light_f, cv::Mat& bead_f) {
  const int W = labels.cols, Wb = W / gf, Hb = labels.rows / gf;
  light_f = cv::Mat::zeros(Hb, Wb, CV_32F);
  bead_f = cv::Mat::zeros(Hb, Wb, CV_32F);
  const float inv = 1.0f / static_cast<float>(gf * gf);
  std::vector<int> bcol(static_cast<std::size_t>(W));
  for (int x = 0; x < W; ++x) bcol[x] = x / gf;
  cv::parallel_for_(cv::Range(0, Hb), [&](const cv::Range& rows) {
    for (int yb = rows.start; yb < rows.end; ++yb) {
      float* lf = light_f.ptr<float>(yb);
      float* bf = bead_f.ptr<float>(yb);
      for (int y = yb * gf; y < (yb + 1) * gf; ++y) {
        if (d.x_hi[y] <= d.x_lo[y]) continue;
        const std::uint8_t* row = labels.ptr<std::uint8_t>(y);
        for (int x = d.x_lo[y]; x < std::min(d.x_hi[y], Wb * gf); ++x) {
          const int xb = bcol[x];
          lf[xb] += row[x] == 3;
          bf[xb] += row[x] >= 2;
        }
      }
      for (int x = 0; x < Wb; ++x) {
        lf[x] *= inv;
        bf[x] *= inv;
      }
    }
  });
}

// Band per row below the surface: smoothed light fraction among bead pixels, on light/bead
// maps reduced by an integer factor (block means) so that the smoothing is a few map pixels
// wide; edges by the half-level rule shared with the simulated sections (core/band_edges.h).
std::vector<SectionBandRow> FindBandRows(const cv::Mat& labels, const DiskSpans& d, double cx, double cy, double r,
                                         double rin, double surface_y, const SectionOptions& options) {
  const double sm_full = options.smoothing_px > 0 ? options.smoothing_px : std::max(1.0, r / 40);
  const int gf = std::max(1, static_cast<int>(sm_full / 4));
  const double s = 1.0 / gf;
  const int Wb = labels.cols / gf, Hb = labels.rows / gf;
  cv::Mat light_f, bead_f;
  BlockFractions(labels, d, gf, light_f, bead_f);
  const double sm = std::max(1.0, sm_full * s);
  cv::GaussianBlur(light_f, light_f, cv::Size(0, 0), sm, 0.5 * sm);
  cv::GaussianBlur(bead_f, bead_f, cv::Size(0, 0), sm, 0.5 * sm);
  const double bcx = (cx + 0.5) * s - 0.5, bcy = (cy + 0.5) * s - 0.5, brin = rin * s;
  const int y_end = std::min(Hb, static_cast<int>(bcy + brin));
  const int y_start = static_cast<int>((surface_y + 0.5) * s - 0.5);
  const int step =
      options.row_step_px > 0 ? std::max(1, cvRound(options.row_step_px * s)) : std::max(1, (y_end - y_start) / 100);
  std::vector<SectionBandRow> band;
  std::vector<float> row_light(Wb);  // light fraction along the row
  for (int y = y_start; y < y_end; y += step) {
    const double dy = y - bcy;
    const double half = std::sqrt(std::max(0.0, brin * brin - dy * dy));
    const int x0 = std::max(0, static_cast<int>(std::ceil(bcx - half)));
    const int x1 = std::min(Wb - 1, static_cast<int>(std::floor(bcx + half)));
    if (x1 - x0 < 8) continue;
    const float* lr = light_f.ptr<float>(y);
    const float* br = bead_f.ptr<float>(y);
    for (int x = x0; x <= x1; ++x) row_light[x] = br[x] > 0.2f ? lr[x] / br[x] : 0.f;
    const core::HalfLevelEdges e = core::FindHalfLevelEdges<float>(row_light, x0, x1, options.min_band_level);
    if (!e.found) continue;  // no band in this row, or it runs into the shell
    SectionBandRow row;
    row.y = (y + 0.5) / s - 0.5;
    row.left = (e.left + 0.5) / s - 0.5;
    row.right = (e.right + 0.5) / s - 0.5;
    row.level = static_cast<float>(e.level);
    // The edge is a real band edge only if dark beads lie beyond it; otherwise the band runs
    // into the wall (smoothed dark-bead density never reaches 0.25 between edge and shell).
    float dark_l = 0, dark_r = 0;
    for (int x = x0; x <= e.left_index; ++x) dark_l = std::max(dark_l, br[x] - lr[x]);
    for (int x = e.right_index; x <= x1; ++x) dark_r = std::max(dark_r, br[x] - lr[x]);
    row.left_at_wall = dark_l < 0.25f;
    row.right_at_wall = dark_r < 0.25f;
    band.push_back(row);
  }
  return band;
}

}  // namespace

SectionResult SegmentSection(const calibration::Raster& image, const SectionOptions& options, const std::string& what) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(what + ": section options: " + why);
  if (image.empty()) throw InputError(what + ": empty image");
  SectionResult res;
  const calibration::Outline outline = calibration::FindOutline(image, options.outline, nullptr, what);
  res.circle = outline.circle;
  res.metres_per_px = options.diameter / (2 * res.circle.r);

  cv::Mat full = Wrap(image);
  if (image.channels == 1) cv::cvtColor(full, full, cv::COLOR_GRAY2BGR);
  const int W = full.cols, H = full.rows;
  const double cx = res.circle.cx, cy = res.circle.cy, r = res.circle.r;
  const double margin = options.rim_margin_px > 0 ? options.rim_margin_px : r / 150 + 1;
  const double rin = r - margin;
  const DiskSpans disk = InsideSpans(W, H, cx, cy, rin, what);
  const WorkCopy work = MakeWorkCopy(full, disk.box, cx, cy, rin, options);
  const int f = work.f;

  // Colour classes from k-means on a sample of inside pixels.
  std::mt19937 rng(options.seed);
  const int n_inside = cv::countNonZero(work.inside);
  if (n_inside < 300) throw InputError(what + ": tumbler outline too small to segment");
  const cv::Mat samples = SampleInside(work, std::min(options.kmeans_samples, n_inside), options.chroma_weight, rng);
  cv::setRNGSeed(static_cast<int>(options.seed));
  const auto crit = cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.05);
  const float cw = static_cast<float>(options.chroma_weight);
  ColourModel model = FitColourModel(samples, crit, options);

  // Work scale: bead mask, bead size, lightness of the beads smoothed over bead pixels only
  // (normalised convolution: gelatin around a dark bead does not lighten it) at about a third
  // of a bead radius (a dark bead's highlight stays dark).
  cv::Mat wbead, wl;
  WorkBeadMask(work, model, cw, wbead, wl);
  const double rb = BeadRadiusWork(full, disk, model, f);
  const double bead_r_w = rb > 0 ? rb : 0.006 * r / f;
  res.bead_radius_px = bead_r_w * f;
  const double lblur = options.lightness_blur_px > 0 ? options.lightness_blur_px / f : std::max(0.7, 0.35 * bead_r_w);
  cv::Mat wm, wls;
  wbead.convertTo(wm, CV_32F);
  cv::GaussianBlur(wl, wls, cv::Size(0, 0), lblur);
  cv::GaussianBlur(wm, wm, cv::Size(0, 0), lblur);
  const float l_split = SplitLightness(work, wbead, wls, wm, samples, crit, options, rng, model);
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 3; ++c) res.class_lab[k][c] = model.cen[k][c] / (c ? cw : 1.0f);
  // Work-scale dark (0) / light (1) of the beads.
  cv::Mat wlight(work.wbox.size(), CV_8U);
  for (int y = 0; y < work.wbox.height; ++y) {
    const float* a = wls.ptr<float>(y);
    const float* m = wm.ptr<float>(y);
    std::uint8_t* o = wlight.ptr<std::uint8_t>(y);
    for (int x = 0; x < work.wbox.width; ++x) o[x] = (m[x] > 1e-3f && a[x] >= l_split * m[x]) ? 1 : 0;
  }

  const cv::Mat cls = ClassPerPixel(full, disk, work, model, wlight);
  res.labels.width = W;
  res.labels.height = H;
  res.labels.channels = 1;
  res.labels.data.assign(static_cast<std::size_t>(W) * H, 0);
  cv::Mat labels(H, W, CV_8U, res.labels.data.data());
  ModeFilterLabels(cls, disk, options.mode_px > 0 ? options.mode_px : 3, labels, res);
  FindFreeSurface(labels, disk, r, options.surface_coverage, res);
  if (res.surface_found) res.band = FindBandRows(labels, disk, cx, cy, r, rin, res.surface_y, options);
  return res;
}

}  // namespace tumbler::imaging
