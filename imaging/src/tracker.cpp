#include "tumbler/imaging/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/core/error.h"

namespace tumbler::imaging {

namespace {

constexpr int kLutBits = 6;                 // 64^3 entries
constexpr int kLutSize = 1 << (3 * kLutBits);
constexpr int kLutShift = 8 - kLutBits;

inline int LutIndex(const std::uint8_t* bgr) {
  return ((bgr[2] >> kLutShift) << (2 * kLutBits)) | ((bgr[1] >> kLutShift) << kLutBits) |
         (bgr[0] >> kLutShift);
}

// Lab (a*, b*) after normalising the lightness (max channel -> 255) of n RGB colours (0..255).
void NormalizedAb(const std::vector<cv::Vec3f>& rgb, std::vector<cv::Vec2f>* ab) {
  cv::Mat m(static_cast<int>(rgb.size()), 1, CV_32FC3);
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    const cv::Vec3f c = rgb[i];
    const float mx = std::max({c[0], c[1], c[2], 1e-3f});
    // cvtColor with RGB2Lab on float expects 0..1.
    m.at<cv::Vec3f>(static_cast<int>(i)) = cv::Vec3f(c[0] / mx, c[1] / mx, c[2] / mx);
  }
  cv::Mat lab;
  cv::cvtColor(m, lab, cv::COLOR_RGB2Lab);
  ab->resize(rgb.size());
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    const cv::Vec3f l = lab.at<cv::Vec3f>(static_cast<int>(i));
    (*ab)[i] = cv::Vec2f(l[1], l[2]);
  }
}

// (a*, b*) of every quantised colour (bin centres), shared by all trackers.
const std::vector<cv::Vec2f>& AbTable() {
  static const std::vector<cv::Vec2f> table = [] {
    std::vector<cv::Vec3f> rgb(kLutSize);
    const int n = 1 << kLutBits;
    for (int r = 0; r < n; ++r)
      for (int g = 0; g < n; ++g)
        for (int b = 0; b < n; ++b) {
          const float w = static_cast<float>(1 << kLutShift);
          rgb[(r << (2 * kLutBits)) | (g << kLutBits) | b] =
              cv::Vec3f((r + 0.5f) * w, (g + 0.5f) * w, (b + 0.5f) * w);
        }
    std::vector<cv::Vec2f> ab;
    NormalizedAb(rgb, &ab);
    return ab;
  }();
  return table;
}

cv::Mat WrapView(const BgrView& v) {
  return cv::Mat(v.height, v.width, CV_8UC3, const_cast<std::uint8_t*>(v.data), v.stride);
}

// Coarse scan of the block rectangle `blocks` (in units of S x S pixel blocks, inside the
// image): mean colour of each block (rounded, as INTER_AREA) -> the tracer LUT -> mask
// (blocks.height x blocks.width). Row sums of S image rows in 16-bit (SIMD), then S-pixel sums
// along the row; no allocation once `acc` and `mask` have grown. Returns true if any block hit.
template <int S>
bool ScanBlocks(const cv::Mat& img, const cv::Rect& blocks, const std::uint8_t* lut,
                std::vector<std::uint16_t>* acc_buf, cv::Mat* mask, cv::Rect* hits) {
  const int nbytes = blocks.width * S * 3;
  const int x0 = blocks.x * S * 3;
  if (static_cast<int>(acc_buf->size()) < nbytes + 16) acc_buf->resize(static_cast<std::size_t>(nbytes) + 16);
  std::uint16_t* acc = acc_buf->data();
  mask->create(blocks.height, blocks.width, CV_8U);
  constexpr std::uint32_t recip = (65536u + S * S / 2) / (S * S);
  bool any = false;
  int hx0 = blocks.width, hx1 = -1, hy0 = blocks.height, hy1 = -1;
  for (int j = 0; j < blocks.height; ++j) {
    const int y0 = (blocks.y + j) * S;
    for (int k = 0; k < S; ++k) {
      const std::uint8_t* r = img.ptr<std::uint8_t>(y0 + k) + x0;
      int i = 0;
#if CV_SIMD128
      for (; i + 16 <= nbytes; i += 16) {
        cv::v_uint16x8 lo, hi;
        cv::v_expand(cv::v_load(r + i), lo, hi);
        if (k > 0) {
          lo += cv::v_load(acc + i);
          hi += cv::v_load(acc + i + 8);
        }
        cv::v_store(acc + i, lo);
        cv::v_store(acc + i + 8, hi);
      }
#endif
      for (; i < nbytes; ++i) acc[i] = static_cast<std::uint16_t>((k > 0 ? acc[i] : 0) + r[i]);
    }
    std::uint8_t* m = mask->ptr<std::uint8_t>(j);
    std::uint8_t hit = 0;
    for (int i = 0; i < blocks.width; ++i) {
      const std::uint16_t* q = acc + 3 * S * i;
      std::uint32_t b = 0, g = 0, rr = 0;
      for (int k = 0; k < S; ++k) {
        b += q[3 * k];
        g += q[3 * k + 1];
        rr += q[3 * k + 2];
      }
      b = std::min<std::uint32_t>(255, (b * recip + 32768u) >> 16);
      g = std::min<std::uint32_t>(255, (g * recip + 32768u) >> 16);
      rr = std::min<std::uint32_t>(255, (rr * recip + 32768u) >> 16);
      m[i] = lut[((rr >> kLutShift) << (2 * kLutBits)) | ((g >> kLutShift) << kLutBits) | (b >> kLutShift)];
      hit |= m[i];
    }
    if (hit) {
      any = true;
      hy0 = std::min(hy0, j);
      hy1 = j;
      for (int i = 0; i < blocks.width; ++i)
        if (m[i]) {
          hx0 = std::min(hx0, i);
          break;
        }
      for (int i = blocks.width - 1; i >= 0; --i)
        if (m[i]) {
          hx1 = std::max(hx1, i);
          break;
        }
    }
  }
  *hits = any ? cv::Rect(hx0, hy0, hx1 - hx0 + 1, hy1 - hy0 + 1) : cv::Rect();
  return any;
}

bool ScanBlocks(int step, const cv::Mat& img, const cv::Rect& blocks, const std::uint8_t* lut,
                std::vector<std::uint16_t>* acc, cv::Mat* mask, cv::Rect* hits) {
  switch (step) {
    case 1: return ScanBlocks<1>(img, blocks, lut, acc, mask, hits);
    case 2: return ScanBlocks<2>(img, blocks, lut, acc, mask, hits);
    case 3: return ScanBlocks<3>(img, blocks, lut, acc, mask, hits);
    case 4: return ScanBlocks<4>(img, blocks, lut, acc, mask, hits);
    case 5: return ScanBlocks<5>(img, blocks, lut, acc, mask, hits);
    case 6: return ScanBlocks<6>(img, blocks, lut, acc, mask, hits);
    case 7: return ScanBlocks<7>(img, blocks, lut, acc, mask, hits);
    case 8: return ScanBlocks<8>(img, blocks, lut, acc, mask, hits);
    case 9: return ScanBlocks<9>(img, blocks, lut, acc, mask, hits);
    case 10: return ScanBlocks<10>(img, blocks, lut, acc, mask, hits);
    case 11: return ScanBlocks<11>(img, blocks, lut, acc, mask, hits);
    case 12: return ScanBlocks<12>(img, blocks, lut, acc, mask, hits);
    case 13: return ScanBlocks<13>(img, blocks, lut, acc, mask, hits);
    case 14: return ScanBlocks<14>(img, blocks, lut, acc, mask, hits);
    case 15: return ScanBlocks<15>(img, blocks, lut, acc, mask, hits);
    default: return ScanBlocks<16>(img, blocks, lut, acc, mask, hits);
  }
}

int GridStep(const TrackerOptions& o) {
  if (o.grid_step > 0) return o.grid_step;
  return std::clamp(static_cast<int>(std::floor(o.min_radius)), 1, 8);
}

}  // namespace

bool TrackerOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (tracer_rgb) {
    for (double c : *tracer_rgb)
      if (!(c >= 0 && c <= 255)) return fail("--tracer-color: expected R,G,B each in 0..255");
  }
  if (auto_color_frames < 1) return fail("auto_color_frames must be >= 1");
  if (!(auto_min_chroma > 0)) return fail("auto_min_chroma must be > 0 (Lab units)");
  if (!(color_threshold >= 0)) return fail("color_threshold must be >= 0 (Lab units; 0 = auto)");
  if (!(min_value >= 0 && min_value < 255)) return fail("min_value must be in [0, 255)");
  if (!(min_radius > 0) || !(max_radius >= min_radius))
    return fail("tracer radius: expected 0 < min_radius <= max_radius (px)");
  if (!(max_axis_ratio >= 1)) return fail("max_axis_ratio must be >= 1");
  if (grid_step < 0 || grid_step > 16) return fail("grid_step must be in [0, 16] px");
  if (full_scan_every < 1) return fail("full_scan_every must be >= 1 frame");
  LocalizeOptions lo = localize;
  if (lo.half_window == 0) lo.half_window = 2;
  if (!lo.IsValid(why)) return false;
  if (!link.IsValid(why)) return false;
  return true;
}

struct Tracker::Impl {
  TrackerOptions options;
  bool has_color = false;
  std::array<double, 3> rgb{0, 0, 0};
  std::array<double, 3> w_bgr{0, 0, 0};
  double threshold = 0;
  std::vector<std::uint8_t> lut;  // (kLutSize): 1 = tracer-coloured
  TrackCounters counters;
  int step = 1;
  cv::Mat small_mask, labels, stats, centroids, roi_blur, roi_mask, roi_labels, roi_stats,
      roi_centroids;
  std::vector<std::uint16_t> acc;
  std::vector<float> patch;
  std::vector<Eigen::Vector2d> seen;

  void SetColor(const std::array<double, 3>& c) {
    std::vector<cv::Vec2f> ab;
    NormalizedAb({cv::Vec3f(static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]))}, &ab);
    const double chroma = std::hypot(ab[0][0], ab[0][1]);
    if (chroma < 10)
      throw InputError(fmt::format(
          "--tracer-color {},{},{}: too close to grey (Lab chroma {:.1f} < 10) to tell the tracer "
          "from grey beads",
          c[0], c[1], c[2], chroma));
    rgb = c;
    threshold = options.color_threshold > 0 ? options.color_threshold : 0.5 * chroma;
    const std::vector<cv::Vec2f>& table = AbTable();
    lut.assign(kLutSize, 0);
    const float t2 = static_cast<float>(threshold * threshold);
    const int n = 1 << kLutBits;
    for (int r = 0; r < n; ++r)
      for (int g = 0; g < n; ++g)
        for (int b = 0; b < n; ++b) {
          const int i = (r << (2 * kLutBits)) | (g << kLutBits) | b;
          const double mx = (std::max({r, g, b}) + 0.5) * (1 << kLutShift);
          if (mx < options.min_value) continue;
          const float da = table[i][0] - ab[0][0], db = table[i][1] - ab[0][1];
          lut[i] = da * da + db * db <= t2 ? 1 : 0;
        }
    // Tracer channel: projection on the chroma direction, grey -> 0, tracer -> 1.
    const double m = (c[0] + c[1] + c[2]) / 3.0;
    const double u[3] = {c[2] - m, c[1] - m, c[0] - m};  // BGR
    const double u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    for (int k = 0; k < 3; ++k) w_bgr[k] = u[k] / u2;
    has_color = true;
  }

  // Scans the block rectangle `blocks` (block units) and appends its detections to `out`.
  void ScanRect(std::int64_t frame, const cv::Mat& img, const cv::Rect& blocks, std::vector<Detection>* out);
  std::vector<Detection> Detect(std::int64_t frame, const BgrView& view, const std::vector<Eigen::Vector2d>* near,
                                double radius);
};

Tracker::Tracker(const TrackerOptions& options) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  impl_->options = options;
  impl_->step = GridStep(options);
  if (options.tracer_rgb) impl_->SetColor(*options.tracer_rgb);
}
Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

void Tracker::SetTracerColor(const std::array<double, 3>& rgb) { impl_->SetColor(rgb); }
bool Tracker::has_color() const { return impl_->has_color; }
std::array<double, 3> Tracker::tracer_color() const { return impl_->rgb; }
std::array<double, 3> Tracker::channel_weights_bgr() const { return impl_->w_bgr; }
double Tracker::threshold() const { return impl_->threshold; }
const TrackCounters& Tracker::counters() const { return impl_->counters; }

std::vector<Detection> Tracker::Detect(std::int64_t frame, const BgrView& view) {
  return impl_->Detect(frame, view, nullptr, 0.0);
}

std::vector<Detection> Tracker::DetectNear(std::int64_t frame, const BgrView& view,
                                           const std::vector<Eigen::Vector2d>& points, double radius) {
  return impl_->Detect(frame, view, &points, radius);
}

std::vector<Detection> Tracker::Impl::Detect(std::int64_t frame, const BgrView& view,
                                             const std::vector<Eigen::Vector2d>* near, double radius) {
  std::vector<Detection> out;
  ++counters.frames;
  if (!has_color || view.empty()) return out;
  const cv::Mat img = WrapView(view);
  const int sw = view.width / step, sh = view.height / step;
  if (sw < 1 || sh < 1) return out;
  const cv::Rect all_blocks(0, 0, sw, sh);
  seen.clear();
  if (near == nullptr) {
    ScanRect(frame, img, all_blocks, &out);
  } else {
    for (const Eigen::Vector2d& p : *near) {
      if (!p.allFinite()) continue;
      const int bx0 = static_cast<int>(std::floor((p.x() - radius) / step));
      const int by0 = static_cast<int>(std::floor((p.y() - radius) / step));
      const int bx1 = static_cast<int>(std::floor((p.x() + radius) / step)) + 1;
      const int by1 = static_cast<int>(std::floor((p.y() + radius) / step)) + 1;
      const cv::Rect blocks = cv::Rect(bx0, by0, bx1 - bx0, by1 - by0) & all_blocks;
      if (blocks.area() > 0) ScanRect(frame, img, blocks, &out);
    }
  }
  counters.detections += static_cast<std::int64_t>(out.size());
  if (out.size() > 1) ++counters.multi_detection_frames;
  return out;
}

void Tracker::Impl::ScanRect(std::int64_t frame, const cv::Mat& img, const cv::Rect& blocks,
                             std::vector<Detection>* out_ptr) {
  std::vector<Detection>& out = *out_ptr;
  const TrackerOptions& o = options;
  // 1. Coarse scan on block means.
  cv::Rect hit;  // bounding box of the hit blocks, within `blocks`
  if (!ScanBlocks(step, img, blocks, lut.data(), &acc, &small_mask, &hit)) return;
  // Components only over the hits' bounding box (one tracer: a few blocks, not the frame).
  const int ncomp = cv::connectedComponentsWithStats(small_mask(hit), labels, stats, centroids, 8, CV_32S);
  const double min_area = 0.5 * std::numbers::pi * o.min_radius * o.min_radius;
  const double max_area = 2.0 * std::numbers::pi * o.max_radius * o.max_radius;
  const cv::Rect full(0, 0, img.cols, img.rows);
  const int grow = static_cast<int>(std::ceil(2 * o.max_radius));
  for (int c = 1; c < ncomp; ++c) {
    const int pad = 2 * step + 3;
    const int l = stats.at<int>(c, cv::CC_STAT_LEFT) + hit.x, t = stats.at<int>(c, cv::CC_STAT_TOP) + hit.y;
    const int w = stats.at<int>(c, cv::CC_STAT_WIDTH), h = stats.at<int>(c, cv::CC_STAT_HEIGHT);
    int x0 = (blocks.x + l) * step - pad, y0 = (blocks.y + t) * step - pad;
    int x1 = (blocks.x + l + w) * step + pad, y1 = (blocks.y + t + h) * step + pad;
    // A blob cut by the edge of a search square (not the image's): look beyond it.
    if (l == 0 && blocks.x > 0) x0 -= grow;
    if (t == 0 && blocks.y > 0) y0 -= grow;
    if (l + w == blocks.width && blocks.x + blocks.width < img.cols / step) x1 += grow;
    if (t + h == blocks.height && blocks.y + blocks.height < img.rows / step) y1 += grow;
    cv::Rect roi(x0, y0, x1 - x0, y1 - y0);
    roi &= full;
    if (roi.area() <= 0) continue;
    // 2. Full resolution around the candidate: colour mask of a lightly smoothed copy.
    cv::GaussianBlur(img(roi), roi_blur, cv::Size(3, 3), 0.8);
    roi_mask.create(roi.height, roi.width, CV_8U);
    for (int y = 0; y < roi.height; ++y) {
      const std::uint8_t* p = roi_blur.ptr<std::uint8_t>(y);
      std::uint8_t* m = roi_mask.ptr<std::uint8_t>(y);
      for (int x = 0; x < roi.width; ++x, p += 3) m[x] = lut[LutIndex(p)] ? 255 : 0;
    }
    const int nb = cv::connectedComponentsWithStats(roi_mask, roi_labels, roi_stats, roi_centroids, 8, CV_32S);
    for (int b = 1; b < nb; ++b) {
      const double area = roi_stats.at<int>(b, cv::CC_STAT_AREA);
      const Eigen::Vector2d cen(roi_centroids.at<double>(b, 0) + roi.x, roi_centroids.at<double>(b, 1) + roi.y);
      bool dup = false;
      for (const auto& q : seen) dup |= (q - cen).norm() < 1.5;
      if (dup) continue;
      seen.push_back(cen);
      ++counters.candidates;
      if (area < min_area || area > max_area) {
        ++counters.rejected_size;
        continue;
      }
      // Shape: second moments of the blob.
      const cv::Rect br(roi_stats.at<int>(b, cv::CC_STAT_LEFT), roi_stats.at<int>(b, cv::CC_STAT_TOP),
                        roi_stats.at<int>(b, cv::CC_STAT_WIDTH), roi_stats.at<int>(b, cv::CC_STAT_HEIGHT));
      const cv::Mat blob = (roi_labels(br) == b);
      const cv::Moments mo = cv::moments(blob, true);
      double ratio = 1.0;
      if (mo.m00 > 0) {
        const double a = mo.mu20 / mo.m00, bb = mo.mu02 / mo.m00, cc = mo.mu11 / mo.m00;
        const double tr = 0.5 * (a + bb), det = std::sqrt(std::max(0.0, 0.25 * (a - bb) * (a - bb) + cc * cc));
        const double l1 = tr + det, l2 = std::max(tr - det, 1e-9);
        ratio = std::sqrt(l1 / l2);
      }
      if (area >= 9 && ratio > o.max_axis_ratio) {  // tiny blobs have no meaningful shape
        ++counters.rejected_shape;
        continue;
      }
      // 3. Sub-pixel localisation on the tracer channel.
      const double r_eq = std::sqrt(area / std::numbers::pi);
      LocalizeOptions lo = o.localize;
      if (lo.half_window == 0) lo.half_window = std::clamp(static_cast<int>(std::ceil(r_eq + 3)), 3, 60);
      if (o.localize.half_window == 0) lo.sigma_guess = std::max(0.7, r_eq / 1.3);
      const int h = lo.half_window + 2;
      cv::Rect pr(static_cast<int>(std::lround(cen.x())) - h, static_cast<int>(std::lround(cen.y())) - h,
                  2 * h + 1, 2 * h + 1);
      pr &= full;
      patch.resize(static_cast<std::size_t>(pr.area()));
      for (int y = 0; y < pr.height; ++y) {
        const std::uint8_t* p = img.ptr<std::uint8_t>(pr.y + y) + 3 * pr.x;
        float* q = patch.data() + static_cast<std::size_t>(y) * pr.width;
        for (int x = 0; x < pr.width; ++x, p += 3)
          q[x] = static_cast<float>(w_bgr[0] * p[0] + w_bgr[1] * p[1] + w_bgr[2] * p[2]);
      }
      const FloatView fv{pr.width, pr.height, pr.width, patch.data()};
      const SpotEstimate e = LocalizeSpot(fv, cen - Eigen::Vector2d(pr.x, pr.y), lo);
      if (!e.ok) {
        ++counters.rejected_fit;
        continue;
      }
      Detection d;
      d.frame = frame;
      d.x = e.position.x() + pr.x;
      d.y = e.position.y() + pr.y;
      d.area = area;
      d.amplitude = e.amplitude;
      d.axis_ratio = ratio;
      out.push_back(d);
    }
  }
}

std::optional<std::array<double, 3>> FindTracerColor(const std::vector<BgrView>& frames,
                                                     const TrackerOptions& o) {
  const int step = GridStep(o);
  struct Sample {
    double hue, d;
    cv::Vec3f rgb;
    int frame;
  };
  // Only well-lit blocks: the chroma of dark ones is mostly noise once normalised.
  const double min_value = std::max(o.min_value, 60.0);
  int frame_no = -1;
  std::vector<Sample> outliers;
  cv::Mat small;
  for (const BgrView& v : frames) {
    ++frame_no;
    if (v.empty()) continue;
    const cv::Mat img = WrapView(v);
    const int sw = v.width / step, sh = v.height / step;
    if (sw < 1 || sh < 1) continue;
    if (step > 1) {
      cv::resize(img(cv::Rect(0, 0, sw * step, sh * step)), small, cv::Size(sw, sh), 0, 0, cv::INTER_AREA);
    } else {
      small = img;
    }
    std::vector<cv::Vec3f> rgb;
    std::vector<float> spread;  // max - min channel: the raw chroma, 0..255
    rgb.reserve(static_cast<std::size_t>(sw) * sh);
    for (int y = 0; y < sh; ++y) {
      const std::uint8_t* p = small.ptr<std::uint8_t>(y);
      for (int x = 0; x < sw; ++x, p += 3)
        if (std::max({p[0], p[1], p[2]}) >= min_value) {
          rgb.emplace_back(p[2], p[1], p[0]);
          spread.push_back(static_cast<float>(std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]})));
        }
    }
    if (rgb.size() < 16) continue;
    // Raw chroma must stand out of the frame's noise (the median spread of grey blocks is
    // ~1.7 sigma of the block noise), not only the lightness-normalised chroma: a dark block's
    // normalised chroma is mostly noise.
    std::vector<float> sp = spread;
    std::nth_element(sp.begin(), sp.begin() + sp.size() / 2, sp.end());
    const double min_spread = std::max(20.0, 6.0 * sp[sp.size() / 2]);
    std::vector<cv::Vec2f> ab;
    NormalizedAb(rgb, &ab);
    std::vector<float> a(ab.size()), b(ab.size());
    for (std::size_t i = 0; i < ab.size(); ++i) {
      a[i] = ab[i][0];
      b[i] = ab[i][1];
    }
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    std::nth_element(b.begin(), b.begin() + b.size() / 2, b.end());
    const double ma = a[a.size() / 2], mb = b[b.size() / 2];
    for (std::size_t i = 0; i < ab.size(); ++i) {
      const double da = ab[i][0] - ma, db = ab[i][1] - mb;
      const double d = std::hypot(da, db);
      if (d > o.auto_min_chroma && spread[i] > min_spread) outliers.push_back({std::atan2(db, da), d, rgb[i], frame_no});
    }
  }
  if (outliers.size() < 3) return std::nullopt;
  constexpr int kBins = 36;
  std::array<int, kBins> hist{};
  auto bin = [&](double hue) {
    return std::clamp(static_cast<int>((hue + std::numbers::pi) / (2 * std::numbers::pi) * kBins), 0, kBins - 1);
  };
  for (const Sample& s : outliers) ++hist[bin(s.hue)];
  int best = 0, best_count = -1;
  for (int i = 0; i < kBins; ++i) {
    const int c = hist[i] + hist[(i + 1) % kBins] + hist[(i + kBins - 1) % kBins];
    if (c > best_count) {
      best_count = c;
      best = i;
    }
  }
  if (best_count < 3) return std::nullopt;
  double dmax = 0;
  auto in_cluster = [&](const Sample& s) {
    const int k = bin(s.hue);
    return k == best || k == (best + 1) % kBins || k == (best + kBins - 1) % kBins;
  };
  // A bead covers several blocks of one frame; scattered single blocks are noise.
  {
    std::vector<int> per_frame(frames.size(), 0);
    int most = 0;
    for (const Sample& s : outliers)
      if (in_cluster(s)) most = std::max(most, ++per_frame[static_cast<std::size_t>(s.frame)]);
    const double bead_blocks = std::numbers::pi * o.min_radius * o.min_radius / (step * step);
    if (most < std::max(2.0, 0.5 * bead_blocks)) return std::nullopt;
  }
  for (const Sample& s : outliers)
    if (in_cluster(s)) dmax = std::max(dmax, s.d);
  cv::Vec3d sum(0, 0, 0);
  int n = 0;
  for (const Sample& s : outliers) {
    if (!in_cluster(s) || s.d < 0.6 * dmax) continue;
    const float mx = std::max({s.rgb[0], s.rgb[1], s.rgb[2]});
    sum += cv::Vec3d(s.rgb[0], s.rgb[1], s.rgb[2]) * (255.0 / mx);
    ++n;
  }
  if (n == 0) return std::nullopt;
  return std::array<double, 3>{sum[0] / n, sum[1] / n, sum[2] / n};
}

TrackResult TrackVideo(VideoSource& source, const TrackRunOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.tracker.IsValid(&why)) throw InputError(why);
  if (options.passes && !options.wall_camera)
    throw InputError("passes need a wall camera (--wall-camera WALLCAM.json) to map sightings to z");
  if (options.passes && !options.passes->IsValid(&why)) throw InputError(why);
  if (options.wall_camera && !options.wall_camera->IsValid(&why)) throw InputError("--wall-camera: " + why);

  TrackResult res;
  res.fps = source.fps();
  Tracker tracker(options.tracker);
  SightingLinker linker(options.tracker.link, res.fps);
  bool size_checked = false;
  std::int64_t last_full_scan = -1000000;
  const double near_radius = options.tracker.link.max_link_distance + options.tracker.max_radius +
                             2.0 * GridStep(options.tracker);

  auto process = [&](std::int64_t index, const BgrView& img) {
    if (options.wall_camera && !size_checked) {
      const auto& k = options.wall_camera->intrinsics();
      if (k.width != img.width || k.height != img.height)
        throw InputError(fmt::format("--wall-camera: the camera's image size {}x{} does not match the video's {}x{}",
                                     k.width, k.height, img.width, img.height));
      size_checked = true;
    }
    // While a sighting is open, search around its predicted positions, and the whole frame
    // every `full_scan_every` frames (another tracer-coloured blob must still be seen).
    const std::vector<Eigen::Vector2d> predicted = linker.Predictions(index);
    std::vector<Detection> dets;
    if (predicted.empty() || index - last_full_scan >= options.tracker.full_scan_every) {
      dets = tracker.Detect(index, img);
      last_full_scan = index;
    } else {
      dets = tracker.DetectNear(index, img, predicted, near_radius);
    }
    if (options.wall_camera) {
      for (Detection& d : dets) {
        const calibration::WallHit h = options.wall_camera->PixelToWall({d.x, d.y});
        d.wall_ok = h.ok();
        if (h.ok()) {
          d.z = h.wall.z;
          d.phi = h.wall.phi;
        } else {
          ++res.counters.off_wall;
        }
      }
    }
    linker.Add(dets, index);
    res.detections.insert(res.detections.end(), dets.begin(), dets.end());
  };

  // Buffer of frames kept while the tracer colour is being found (auto mode).
  std::vector<cv::Mat> buffer;
  std::vector<std::int64_t> buffer_index;
  auto try_find = [&]() {
    std::vector<BgrView> views;
    for (const cv::Mat& m : buffer) views.push_back({m.cols, m.rows, m.step[0], m.data});
    const auto color = FindTracerColor(views, options.tracker);
    if (!color) return false;
    tracker.SetTracerColor(*color);
    res.tracer_color_auto = true;
    for (std::size_t i = 0; i < buffer.size(); ++i) process(buffer_index[i], views[i]);
    buffer.clear();
    buffer_index.clear();
    return true;
  };

  VideoFrame f;
  std::int64_t done = 0;
  while (source.Next(&f)) {
    if (tracker.has_color()) {
      process(f.index, f.image);
    } else {
      buffer.push_back(WrapView(f.image).clone());
      buffer_index.push_back(f.index);
      if (static_cast<int>(buffer.size()) >= options.tracker.auto_color_frames && !try_find()) {
        // No odd-coloured bead in these frames: count them as processed and move on.
        buffer.clear();
        buffer_index.clear();
      }
    }
    ++done;
    if (options.progress && options.progress_every > 0 && done % options.progress_every == 0)
      options.progress(done, source.frame_count_hint());
  }
  if (!tracker.has_color() && !buffer.empty()) try_find();

  res.frames = source.frames_read();
  res.decode_failures = source.decode_failures();
  res.warnings = source.warnings();
  res.tracer_found = tracker.has_color();
  if (res.tracer_found) res.tracer_rgb = tracker.tracer_color();
  const std::int64_t off_wall = res.counters.off_wall;
  res.counters = tracker.counters();
  res.counters.off_wall = off_wall;
  res.counters.frames = res.frames;
  res.counters.decode_failures = res.decode_failures;
  res.sightings = linker.Finish();
  if (options.passes) {
    res.passes = ComputePasses(res.sightings, *options.passes);
    res.has_passes = true;
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace tumbler::imaging
