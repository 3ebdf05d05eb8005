#include "tumbler/imaging/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/core/error.h"

namespace tumbler::imaging {

namespace {

constexpr int kLutBits = 6;  // 64^3 entries
constexpr int kLutSize = 1 << (3 * kLutBits);
constexpr int kLutShift = 8 - kLutBits;

inline int LutIndex(const std::uint8_t* bgr) {
  return ((bgr[2] >> kLutShift) << (2 * kLutBits)) | ((bgr[1] >> kLutShift) << kLutBits) | (bgr[0] >> kLutShift);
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
          rgb[(r << (2 * kLutBits)) | (g << kLutBits) | b] = cv::Vec3f((r + 0.5f) * w, (g + 0.5f) * w, (b + 0.5f) * w);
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
    case 1:
      return ScanBlocks<1>(img, blocks, lut, acc, mask, hits);
    case 2:
      return ScanBlocks<2>(img, blocks, lut, acc, mask, hits);
    case 3:
      return ScanBlocks<3>(img, blocks, lut, acc, mask, hits);
    case 4:
      return ScanBlocks<4>(img, blocks, lut, acc, mask, hits);
    case 5:
      return ScanBlocks<5>(img, blocks, lut, acc, mask, hits);
    case 6:
      return ScanBlocks<6>(img, blocks, lut, acc, mask, hits);
    case 7:
      return ScanBlocks<7>(img, blocks, lut, acc, mask, hits);
    case 8:
      return ScanBlocks<8>(img, blocks, lut, acc, mask, hits);
    case 9:
      return ScanBlocks<9>(img, blocks, lut, acc, mask, hits);
    case 10:
      return ScanBlocks<10>(img, blocks, lut, acc, mask, hits);
    case 11:
      return ScanBlocks<11>(img, blocks, lut, acc, mask, hits);
    case 12:
      return ScanBlocks<12>(img, blocks, lut, acc, mask, hits);
    case 13:
      return ScanBlocks<13>(img, blocks, lut, acc, mask, hits);
    case 14:
      return ScanBlocks<14>(img, blocks, lut, acc, mask, hits);
    case 15:
      return ScanBlocks<15>(img, blocks, lut, acc, mask, hits);
    default:
      return ScanBlocks<16>(img, blocks, lut, acc, mask, hits);
  }
}

// The reduced-resolution scan of a whole frame: the pixel at the centre of each S x S block
// (point samples, no averaging: a few loads per block instead of 3 S^2 adds) -> the tracer LUT
// -> mask; a bead of radius >= S holds at least ~pi samples. Same outputs as ScanBlocks.
bool ScanPoints(int step, const cv::Mat& img, const cv::Rect& blocks, const std::uint8_t* lut, cv::Mat* mask,
                cv::Rect* hits) {
  mask->create(blocks.height, blocks.width, CV_8U);
  bool any = false;
  int hx0 = blocks.width, hx1 = -1, hy0 = blocks.height, hy1 = -1;
  const int off = step / 2;
  for (int j = 0; j < blocks.height; ++j) {
    const std::uint8_t* r = img.ptr<std::uint8_t>((blocks.y + j) * step + off) + 3 * (blocks.x * step + off);
    std::uint8_t* m = mask->ptr<std::uint8_t>(j);
    std::uint8_t hit = 0;
    for (int i = 0; i < blocks.width; ++i, r += 3 * step) {
      m[i] = lut[LutIndex(r)];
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

int GridStep(const TrackerOptions& o) {
  if (o.grid_step > 0) return o.grid_step;
  return std::clamp(static_cast<int>(std::floor(o.min_radius)), 1, 8);
}

// The colour noise of a frame (see the header).
double ChromaNoiseOf(const cv::Mat& img) {
  cv::Mat blur;
  cv::GaussianBlur(img, blur, cv::Size(3, 3), 0.8);
  const std::vector<cv::Vec2f>& table = AbTable();
  std::vector<float> d;
  const int step_y = std::max(1, img.rows / 60);
  for (int y = 0; y < blur.rows; y += step_y) {
    const std::uint8_t* p = blur.ptr<std::uint8_t>(y);
    for (int x = 0; x + 1 < blur.cols; x += 2, p += 6) {
      if (std::max({p[0], p[1], p[2]}) < 100 || std::max({p[3], p[4], p[5]}) < 100) continue;
      const cv::Vec2f a = table[LutIndex(p)], b = table[LutIndex(p + 3)];
      d.push_back(std::abs(a[0] - b[0]));
      d.push_back(std::abs(a[1] - b[1]));
    }
  }
  if (d.size() < 32) return 0.0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return 1.4826 * d[d.size() / 2] / std::sqrt(2.0);
}

cv::Vec2f AbOf(const Rgb& c) {
  std::vector<cv::Vec2f> ab;
  NormalizedAb({cv::Vec3f(static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]))}, &ab);
  return ab[0];
}

std::string RgbText(const Rgb& c) { return fmt::format("{:.0f},{:.0f},{:.0f}", c[0], c[1], c[2]); }

}  // namespace

double ColorDistance(const Rgb& a, const Rgb& b) {
  const cv::Vec2f x = AbOf(a), y = AbOf(b);
  return std::hypot(x[0] - y[0], x[1] - y[1]);
}

double EstimateChromaNoise(const BgrView& image) {
  if (image.empty()) return 0.0;
  return ChromaNoiseOf(WrapView(image));
}

bool TrackerOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (static_cast<int>(tracer_colors.size()) > kMaxTracers)
    return fail(fmt::format("--tracer-color: at most {} tracer colours, got {}", kMaxTracers, tracer_colors.size()));
  for (const Rgb& c : tracer_colors)
    for (double v : c)
      if (!(v >= 0 && v <= 255)) return fail("--tracer-color: expected R,G,B each in 0..255");
  if (max_tracers < 1 || max_tracers > kMaxTracers)
    return fail(fmt::format("max_tracers must be in 1..{}", kMaxTracers));
  if (auto_color_frames < 1) return fail("auto_color_frames must be >= 1");
  if (!(auto_min_chroma > 0)) return fail("auto_min_chroma must be > 0 (Lab units)");
  if (!(color_threshold >= 0)) return fail("color_threshold must be >= 0 (Lab units; 0 = auto)");
  if (!(min_color_separation >= 0)) return fail("min_color_separation must be >= 0 (Lab units)");
  if (!(min_value >= 0 && min_value < 255)) return fail("min_value must be in [0, 255)");
  if (!(min_radius > 0) || !(max_radius >= min_radius))
    return fail("tracer radius: expected 0 < min_radius <= max_radius (px)");
  if (!(max_axis_ratio >= 1)) return fail("max_axis_ratio must be >= 1");
  if (grid_step < 0 || grid_step > 16) return fail("grid_step must be in [0, 16] px");
  if (full_scan_every < 0) return fail("full_scan_every must be >= 0 frames (0 = only when needed)");
  LocalizeOptions lo = localize;
  if (lo.half_window == 0) lo.half_window = 2;
  if (!lo.IsValid(why)) return false;
  if (!link.IsValid(why)) return false;
  return true;
}

struct Tracker::Impl {
  struct Color {
    Rgb rgb{0, 0, 0};
    std::array<double, 3> w_bgr{0, 0, 0};
    double threshold = 0;
  };
  TrackerOptions options;
  std::vector<Color> colors;
  std::vector<std::uint8_t> lut;  // (kLutSize): tracer id + 1, 0 = no tracer
  TrackCounters counters;
  int step = 1;
  cv::Mat small_mask, labels, stats, centroids, roi_blur, roi_label, roi_mask, roi_labels, roi_stats, roi_centroids,
      support;
  std::vector<std::uint16_t> acc;
  std::vector<float> patch;
  cv::Mat other_mask, other_labels, other_stats, other_centroids;  // FillTracerPatch: other tracers
  struct Seen {
    Eigen::Vector2d c;
    int id;
  };
  std::vector<Seen> seen;

  void SetColors(const std::vector<Rgb>& cs, double noise) {
    if (static_cast<int>(cs.size()) > kMaxTracers)
      throw InputError(fmt::format("--tracer-color: at most {} tracer colours, got {}", kMaxTracers, cs.size()));
    std::vector<cv::Vec2f> ab(cs.size());
    for (std::size_t i = 0; i < cs.size(); ++i) {
      ab[i] = AbOf(cs[i]);
      const double chroma = std::hypot(ab[i][0], ab[i][1]);
      if (chroma < 10)
        throw InputError(fmt::format(
            "--tracer-color {}: too close to grey (Lab chroma {:.1f} < 10) to tell the tracer from grey beads",
            RgbText(cs[i]), chroma));
    }
    const double need = std::max(options.min_color_separation, 8.0 * noise);
    std::vector<double> nearest(cs.size(), 1e30);
    for (std::size_t i = 0; i < cs.size(); ++i)
      for (std::size_t j = i + 1; j < cs.size(); ++j) {
        const double dist = std::hypot(ab[i][0] - ab[j][0], ab[i][1] - ab[j][1]);
        nearest[i] = std::min(nearest[i], dist);
        nearest[j] = std::min(nearest[j], dist);
        if (cs[i] == cs[j])
          throw InputError(fmt::format("--tracer-color {} is given twice (tracers {} and {})", RgbText(cs[i]), i, j));
        if (dist < need)
          throw InputError(fmt::format(
              "--tracer-color {} and {}: {:.1f} Lab units apart after normalising lightness, too close to tell "
              "apart (need >= {:.1f}: max({:g}, 8 x this video's colour noise {:.2f}))",
              RgbText(cs[i]), RgbText(cs[j]), dist, need, options.min_color_separation, noise));
      }
    colors.assign(cs.size(), Color{});
    for (std::size_t i = 0; i < cs.size(); ++i) {
      Color& c = colors[i];
      c.rgb = cs[i];
      const double chroma = std::hypot(ab[i][0], ab[i][1]);
      c.threshold = options.color_threshold > 0 ? options.color_threshold : std::min(0.5 * chroma, 0.45 * nearest[i]);
      // Tracer channel: projection on the chroma direction, grey -> 0, tracer -> 1.
      const double m = (cs[i][0] + cs[i][1] + cs[i][2]) / 3.0;
      const double u[3] = {cs[i][2] - m, cs[i][1] - m, cs[i][0] - m};  // BGR
      const double u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
      for (int k = 0; k < 3; ++k) c.w_bgr[k] = u[k] / u2;
    }
    const std::vector<cv::Vec2f>& table = AbTable();
    lut.assign(kLutSize, 0);
    const int n = 1 << kLutBits;
    for (int r = 0; r < n; ++r)
      for (int g = 0; g < n; ++g)
        for (int b = 0; b < n; ++b) {
          const int i = (r << (2 * kLutBits)) | (g << kLutBits) | b;
          const double mx = (std::max({r, g, b}) + 0.5) * (1 << kLutShift);
          if (mx < options.min_value) continue;
          for (std::size_t k = 0; k < colors.size(); ++k) {
            const float da = table[i][0] - ab[k][0], db = table[i][1] - ab[k][1];
            if (da * da + db * db <= colors[k].threshold * colors[k].threshold) {
              lut[i] = static_cast<std::uint8_t>(k + 1);
              break;
            }
          }
        }
  }

  // Scans the block rectangle `blocks` (block units) and appends its detections to `out`.
  void ScanRect(std::int64_t frame, const cv::Mat& img, const cv::Rect& blocks, bool points,
                std::vector<Detection>* out);
  // Full-resolution examination of the window `roi` for the tracer `id`.
  void Examine(std::int64_t frame, const cv::Mat& img, const cv::Rect& roi, int id, std::vector<Detection>* out);
  void DropFragments(std::vector<Detection>* out);
  // The steps of Examine for blob b of roi_labels (bounding box br, patch rectangle pr in the image):
  double AxisRatio(const cv::Rect& br, int b) const;                     // major/minor axis of its second moments
  void FillTracerPatch(const cv::Mat& img, const cv::Rect& pr, int id);  // patch = tracer channel
  void ZeroOutsideBlob(const cv::Rect& pr, const cv::Rect& roi, int b);  // patch = 0 off the bead
  std::vector<Detection> Detect(std::int64_t frame, const BgrView& view, const std::vector<Eigen::Vector2d>* near,
                                double radius);
};

Tracker::Tracker(const TrackerOptions& options) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  impl_->options = options;
  impl_->step = GridStep(options);
  if (!options.tracer_colors.empty()) impl_->SetColors(options.tracer_colors, 0.0);
}
Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

void Tracker::SetTracerColors(const std::vector<Rgb>& colors, double noise) { impl_->SetColors(colors, noise); }
bool Tracker::has_color() const { return !impl_->colors.empty(); }
int Tracker::tracers() const { return static_cast<int>(impl_->colors.size()); }
Rgb Tracker::tracer_color(int id) const { return impl_->colors.at(static_cast<std::size_t>(id)).rgb; }
std::array<double, 3> Tracker::channel_weights_bgr(int id) const {
  return impl_->colors.at(static_cast<std::size_t>(id)).w_bgr;
}
double Tracker::threshold(int id) const { return impl_->colors.at(static_cast<std::size_t>(id)).threshold; }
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
  if (colors.empty() || view.empty()) return out;
  const cv::Mat img = WrapView(view);
  const int sw = view.width / step, sh = view.height / step;
  if (sw < 1 || sh < 1) return out;
  const cv::Rect all_blocks(0, 0, sw, sh);
  seen.clear();
  if (near == nullptr) {
    ScanRect(frame, img, all_blocks, options.point_scan, &out);
  } else {
    for (const Eigen::Vector2d& p : *near) {
      if (!p.allFinite()) continue;
      const int bx0 = static_cast<int>(std::floor((p.x() - radius) / step));
      const int by0 = static_cast<int>(std::floor((p.y() - radius) / step));
      const int bx1 = static_cast<int>(std::floor((p.x() + radius) / step)) + 1;
      const int by1 = static_cast<int>(std::floor((p.y() + radius) / step)) + 1;
      const cv::Rect blocks = cv::Rect(bx0, by0, bx1 - bx0, by1 - by0) & all_blocks;
      if (blocks.area() > 0) ScanRect(frame, img, blocks, false, &out);
    }
  }
  std::sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.id < b.id; });
  DropFragments(&out);
  counters.detections += static_cast<std::int64_t>(out.size());
  for (std::size_t i = 1; i < out.size(); ++i)
    if (out[i].id == out[i - 1].id) {
      ++counters.multi_detection_frames;
      break;
    }
  return out;
}

// One bead is one detection: of two detections of a tracer's colour closer than the larger
// one's radius, the smaller is a fragment of the same bead (a lossy codec's chroma can split a
// bead's colour blob in two) and is dropped. `out` sorted by id.
void Tracker::Impl::DropFragments(std::vector<Detection>* out) {
  std::vector<bool> drop(out->size(), false);
  for (std::size_t i = 0; i < out->size(); ++i)
    for (std::size_t j = i + 1; j < out->size() && (*out)[j].id == (*out)[i].id; ++j) {
      const Detection &a = (*out)[i], &b = (*out)[j];
      const double r = std::sqrt(std::max(a.area, b.area) / std::numbers::pi);
      if (std::hypot(a.x - b.x, a.y - b.y) < r) drop[a.area >= b.area ? j : i] = true;
    }
  std::size_t k = 0;
  for (std::size_t i = 0; i < out->size(); ++i)
    if (!drop[i]) (*out)[k++] = (*out)[i];
  counters.fragments += static_cast<std::int64_t>(out->size() - k);
  out->resize(k);
}

void Tracker::Impl::ScanRect(std::int64_t frame, const cv::Mat& img, const cv::Rect& blocks, bool points,
                             std::vector<Detection>* out) {
  const TrackerOptions& o = options;
  // 1. Coarse scan: block centres (a whole frame) or block means (the windows of open sightings).
  cv::Rect hit;  // bounding box of the hit blocks, within `blocks`
  if (points ? !ScanPoints(step, img, blocks, lut.data(), &small_mask, &hit)
             : !ScanBlocks(step, img, blocks, lut.data(), &acc, &small_mask, &hit))
    return;
  // Components only over the hits' bounding box (a few tracers: a few blocks, not the frame).
  const cv::Mat hits = small_mask(hit);
  const int ncomp = cv::connectedComponentsWithStats(hits, labels, stats, centroids, 8, CV_32S);
  const cv::Rect full(0, 0, img.cols, img.rows);
  const int grow = static_cast<int>(std::ceil(2 * o.max_radius));
  for (int c = 1; c < ncomp; ++c) {
    const int pad = 2 * step + 3;
    const int l = stats.at<int>(c, cv::CC_STAT_LEFT) + hit.x, t = stats.at<int>(c, cv::CC_STAT_TOP) + hit.y;
    const int w = stats.at<int>(c, cv::CC_STAT_WIDTH), h = stats.at<int>(c, cv::CC_STAT_HEIGHT);
    // The tracer colours in this component.
    unsigned present = 0;
    for (int y = t - hit.y; y < t - hit.y + h; ++y) {
      const std::uint8_t* m = hits.ptr<std::uint8_t>(y);
      const int* lab = labels.ptr<int>(y);
      for (int x = l - hit.x; x < l - hit.x + w; ++x)
        if (lab[x] == c && m[x] > 0) present |= 1u << (m[x] - 1);
    }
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
    // 2. Full resolution around the candidate: colour labels of a lightly smoothed copy.
    cv::GaussianBlur(img(roi), roi_blur, cv::Size(3, 3), 0.8);
    roi_label.create(roi.height, roi.width, CV_8U);
    for (int y = 0; y < roi.height; ++y) {
      const std::uint8_t* p = roi_blur.ptr<std::uint8_t>(y);
      std::uint8_t* m = roi_label.ptr<std::uint8_t>(y);
      for (int x = 0; x < roi.width; ++x, p += 3) m[x] = lut[LutIndex(p)];
    }
    for (int id = 0; id < static_cast<int>(colors.size()); ++id)
      if (present & (1u << id)) Examine(frame, img, roi, id, out);
  }
}

double Tracker::Impl::AxisRatio(const cv::Rect& br, int b) const {
  const cv::Mat blob = (roi_labels(br) == b);
  const cv::Moments mo = cv::moments(blob, true);
  if (!(mo.m00 > 0)) return 1.0;
  const double a = mo.mu20 / mo.m00, bb = mo.mu02 / mo.m00, cc = mo.mu11 / mo.m00;
  const double tr = 0.5 * (a + bb), det = std::sqrt(std::max(0.0, 0.25 * (a - bb) * (a - bb) + cc * cc));
  const double l1 = tr + det, l2 = std::max(tr - det, 1e-9);
  return std::sqrt(l1 / l2);
}

void Tracker::Impl::FillTracerPatch(const cv::Mat& img, const cv::Rect& pr, int id) {
  const Color& col = colors[static_cast<std::size_t>(id)];
  patch.resize(static_cast<std::size_t>(pr.area()));
  const auto& w = col.w_bgr;
  for (int y = 0; y < pr.height; ++y) {
    const std::uint8_t* p = img.ptr<std::uint8_t>(pr.y + y) + 3 * pr.x;
    float* q = patch.data() + static_cast<std::size_t>(y) * pr.width;
    for (int x = 0; x < pr.width; ++x, p += 3) q[x] = static_cast<float>(w[0] * p[0] + w[1] * p[1] + w[2] * p[2]);
  }
  if (colors.size() > 1) {
    // Pixels within 2 px of another tracer carry that tracer's channel, not grey: 0. Another
    // tracer is a blob of its colour of at least a bead's smallest area; lone pixels of another
    // tracer's colour are the codec's (H.264's chroma ringing puts them on and inside a bead's
    // rim), and zeroing around them cuts holes into the bead being measured.
    other_mask.create(pr.height, pr.width, CV_8U);
    bool any = false;
    for (int y = 0; y < pr.height; ++y) {
      const std::uint8_t* p = img.ptr<std::uint8_t>(pr.y + y) + 3 * pr.x;
      std::uint8_t* q = other_mask.ptr<std::uint8_t>(y);
      for (int x = 0; x < pr.width; ++x, p += 3) {
        const std::uint8_t k = lut[LutIndex(p)];
        q[x] = k != 0 && k != id + 1 ? 255 : 0;
        any |= q[x] != 0;
      }
    }
    if (any) {
      const double min_area = 0.5 * std::numbers::pi * options.min_radius * options.min_radius;
      const int n = cv::connectedComponentsWithStats(other_mask, other_labels, other_stats, other_centroids, 8, CV_32S);
      bool kept = false;
      for (int y = 0; y < pr.height; ++y) {
        const int* l = other_labels.ptr<int>(y);
        std::uint8_t* q = other_mask.ptr<std::uint8_t>(y);
        for (int x = 0; x < pr.width; ++x) {
          const bool big = l[x] > 0 && l[x] < n && other_stats.at<int>(l[x], cv::CC_STAT_AREA) >= min_area;
          q[x] = big ? 255 : 0;
          kept |= big;
        }
      }
      if (kept) {
        cv::dilate(other_mask, other_mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
        for (int y = 0; y < pr.height; ++y) {
          const std::uint8_t* m = other_mask.ptr<std::uint8_t>(y);
          float* q = patch.data() + static_cast<std::size_t>(y) * pr.width;
          for (int x = 0; x < pr.width; ++x)
            if (m[x]) q[x] = 0.f;
        }
      }
    }
  }
}

void Tracker::Impl::ZeroOutsideBlob(const cv::Rect& pr, const cv::Rect& roi, int b) {
  // The bead's support: its colour blob grown by 2 px (its anti-aliased or blurred rim);
  // outside it the channel is 0, so neighbouring beads' faint tint weighs nothing.
  cv::dilate(roi_labels == b, support, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  for (int y = 0; y < pr.height; ++y) {
    const int ry = pr.y + y - roi.y;
    float* q = patch.data() + static_cast<std::size_t>(y) * pr.width;
    for (int x = 0; x < pr.width; ++x) {
      const int rx = pr.x + x - roi.x;
      if (ry < 0 || ry >= roi.height || rx < 0 || rx >= roi.width || !support.at<std::uint8_t>(ry, rx)) q[x] = 0.f;
    }
  }
}

void Tracker::Impl::Examine(std::int64_t frame, const cv::Mat& img, const cv::Rect& roi, int id,
                            std::vector<Detection>* out) {
  const TrackerOptions& o = options;
  const double min_area = 0.5 * std::numbers::pi * o.min_radius * o.min_radius;
  const double max_area = 2.0 * std::numbers::pi * o.max_radius * o.max_radius;
  const cv::Rect full(0, 0, img.cols, img.rows);
  cv::compare(roi_label, cv::Scalar(id + 1), roi_mask, cv::CMP_EQ);
  const int nb = cv::connectedComponentsWithStats(roi_mask, roi_labels, roi_stats, roi_centroids, 8, CV_32S);
  for (int b = 1; b < nb; ++b) {
    const double area = roi_stats.at<int>(b, cv::CC_STAT_AREA);
    const Eigen::Vector2d cen(roi_centroids.at<double>(b, 0) + roi.x, roi_centroids.at<double>(b, 1) + roi.y);
    bool dup = false;
    for (const Seen& q : seen) dup |= q.id == id && (q.c - cen).norm() < 1.5;
    if (dup) continue;
    seen.push_back({cen, id});
    ++counters.candidates;
    if (area < min_area || area > max_area) {
      ++counters.rejected_size;
      continue;
    }
    // Shape: second moments of the blob.
    const cv::Rect br(roi_stats.at<int>(b, cv::CC_STAT_LEFT), roi_stats.at<int>(b, cv::CC_STAT_TOP),
                      roi_stats.at<int>(b, cv::CC_STAT_WIDTH), roi_stats.at<int>(b, cv::CC_STAT_HEIGHT));
    const double ratio = AxisRatio(br, b);
    if (area >= 9 && ratio > o.max_axis_ratio) {  // tiny blobs have no meaningful shape
      ++counters.rejected_shape;
      continue;
    }
    // 3. Sub-pixel localisation on the tracer channel, in a window that holds the whole blob.
    const double r_eq = std::sqrt(area / std::numbers::pi);
    LocalizeOptions lo = o.localize;
    if (lo.half_window == 0)
      lo.half_window = std::clamp(static_cast<int>(std::ceil(0.5 * std::max(br.width, br.height) + 3)), 3, 60);
    if (o.localize.half_window == 0) lo.sigma_guess = std::max(0.7, r_eq / 1.3);
    const int h = lo.half_window + 2;
    cv::Rect pr(static_cast<int>(std::lround(cen.x())) - h, static_cast<int>(std::lround(cen.y())) - h, 2 * h + 1,
                2 * h + 1);
    pr &= full;
    FillTracerPatch(img, pr, id);
    if (lo.method == LocalizeMethod::kDisk) ZeroOutsideBlob(pr, roi, b);
    const FloatView fv{pr.width, pr.height, pr.width, patch.data()};
    const SpotEstimate e = LocalizeSpot(fv, cen - Eigen::Vector2d(pr.x, pr.y), lo);
    if (!e.ok) {
      ++counters.rejected_fit;
      continue;
    }
    Detection d;
    d.frame = frame;
    d.id = id;
    d.x = e.position.x() + pr.x;
    d.y = e.position.y() + pr.y;
    d.area = area;
    d.amplitude = e.amplitude;
    d.axis_ratio = ratio;
    out->push_back(d);
  }
}

struct ColorFinder::Impl {
  TrackerOptions o;
  int step = 1;
  struct Sample {
    double hue, d;
    cv::Vec3f rgb;
    int frame;
    int x, y;  // block
  };
  std::vector<Sample> outliers;
  int frames = 0;
  int blocks_x = 0, blocks_y = 0;  // the block grid of the frames seen
  cv::Mat small;
};

namespace {

// Separate bead-sized blobs that a colour's blocks form in one frame: blocks within two block
// steps of each other are one blob (a highlight or motion blur may split a bead's blocks).
int BlobsInFrame(const std::vector<cv::Point>& blocks, int width, int height, double min_blocks) {
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8U);
  for (const cv::Point& p : blocks) mask.at<std::uint8_t>(p) = 255;
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  cv::Mat labels;
  const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
  std::vector<int> own(static_cast<std::size_t>(n), 0);  // each blob's own blocks (not the dilation's)
  for (const cv::Point& p : blocks) ++own[static_cast<std::size_t>(labels.at<int>(p))];
  int blobs = 0;
  for (int b = 1; b < n; ++b) blobs += own[static_cast<std::size_t>(b)] >= min_blocks;
  return blobs;
}

}  // namespace

ColorFinder::ColorFinder(const TrackerOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->o = options;
  impl_->step = GridStep(options);
}
ColorFinder::~ColorFinder() = default;
int ColorFinder::frames() const { return impl_->frames; }

void ColorFinder::Add(const BgrView& v) {
  Impl& m = *impl_;
  const int frame_no = m.frames++;
  if (v.empty()) return;
  const int step = m.step;
  // Only well-lit blocks: the chroma of dark ones is mostly noise once normalised.
  const double min_value = std::max(m.o.min_value, 60.0);
  const cv::Mat img = WrapView(v);
  const int sw = v.width / step, sh = v.height / step;
  if (sw < 1 || sh < 1) return;
  cv::Mat small;
  if (step > 1) {
    cv::resize(img(cv::Rect(0, 0, sw * step, sh * step)), m.small, cv::Size(sw, sh), 0, 0, cv::INTER_AREA);
    small = m.small;
  } else {
    small = img;
  }
  // The frame's grey statistics come from every block with colour (max channel >= min_value:
  // the bed, dark beads included, far outnumbers the tracers); candidates only from well-lit ones.
  std::vector<cv::Vec3f> rgb, all_rgb;
  std::vector<float> spread, all_spread;  // max - min channel: the raw chroma, 0..255
  std::vector<cv::Point> where;           // of rgb's blocks
  m.blocks_x = std::max(m.blocks_x, sw);
  m.blocks_y = std::max(m.blocks_y, sh);
  rgb.reserve(static_cast<std::size_t>(sw) * sh);
  for (int y = 0; y < sh; ++y) {
    const std::uint8_t* p = small.ptr<std::uint8_t>(y);
    for (int x = 0; x < sw; ++x, p += 3) {
      const std::uint8_t mx = std::max({p[0], p[1], p[2]});
      if (mx < m.o.min_value) continue;
      const float sp = static_cast<float>(mx - std::min({p[0], p[1], p[2]}));
      all_rgb.emplace_back(p[2], p[1], p[0]);
      all_spread.push_back(sp);
      if (mx >= min_value) {
        rgb.emplace_back(p[2], p[1], p[0]);
        spread.push_back(sp);
        where.emplace_back(x, y);
      }
    }
  }
  if (all_rgb.size() < 16 || rgb.empty()) return;
  // Raw chroma must stand out of the frame's noise (the median spread of grey blocks is
  // ~1.7 sigma of the block noise), not only the lightness-normalised chroma: a dark block's
  // normalised chroma is mostly noise.
  std::nth_element(all_spread.begin(), all_spread.begin() + all_spread.size() / 2, all_spread.end());
  const double min_spread = std::max(20.0, 6.0 * all_spread[all_spread.size() / 2]);
  std::vector<cv::Vec2f> ab, all_ab;
  NormalizedAb(rgb, &ab);
  NormalizedAb(all_rgb, &all_ab);
  std::vector<float> a(all_ab.size()), b(all_ab.size());
  for (std::size_t i = 0; i < all_ab.size(); ++i) {
    a[i] = all_ab[i][0];
    b[i] = all_ab[i][1];
  }
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  std::nth_element(b.begin(), b.begin() + b.size() / 2, b.end());
  const double ma = a[a.size() / 2], mb = b[b.size() / 2];
  for (std::size_t i = 0; i < ab.size(); ++i) {
    const double da = ab[i][0] - ma, db = ab[i][1] - mb;
    const double d = std::hypot(da, db);
    if (d > m.o.auto_min_chroma && spread[i] > min_spread)
      m.outliers.push_back({std::atan2(ab[i][1], ab[i][0]), d, rgb[i], frame_no, where[i].x, where[i].y});
  }
}

std::vector<Rgb> ColorFinder::Colors(std::vector<std::string>* rejected) const {
  const Impl& m = *impl_;
  const TrackerOptions& o = m.o;
  std::vector<Rgb> out;
  if (m.outliers.size() < 3) return out;
  constexpr int kBins = 72;  // 5 degrees of hue
  std::array<int, kBins> hist{};
  auto bin = [&](double hue) {
    return std::clamp(static_cast<int>((hue + std::numbers::pi) / (2 * std::numbers::pi) * kBins), 0, kBins - 1);
  };
  for (const auto& s : m.outliers) ++hist[bin(s.hue)];
  const double bead_blocks = std::numbers::pi * o.min_radius * o.min_radius / (m.step * m.step);
  std::array<bool, kBins> used{};
  struct Found {
    Rgb rgb;
    int count;
  };
  std::vector<Found> found;
  for (int round = 0; round < 4 * kMaxTracers && static_cast<int>(found.size()) < o.max_tracers; ++round) {
    // The most populated free hue window of 3 bins (15 degrees).
    int best = -1, best_count = 0;
    for (int i = 0; i < kBins; ++i) {
      if (used[i]) continue;
      int c = 0;
      for (int k = -1; k <= 1; ++k) {
        const int j = (i + k + kBins) % kBins;
        if (!used[j]) c += hist[j];
      }
      if (c > best_count) {
        best_count = c;
        best = i;
      }
    }
    if (best < 0 || best_count < 3) break;
    // The cluster: the window grown over the neighbouring bins while they are populated and the
    // (3-bin smoothed) count does not rise again: a valley between two hues ends it, so tracers of
    // neighbouring hues that lossy chroma smears into one another stay apart.
    auto smooth = [&](int i) { return hist[(i - 1 + kBins) % kBins] + hist[i] + hist[(i + 1) % kBins]; };
    int lo = best, hi = best;
    for (int k = 0; k < kBins / 4; ++k) {
      const int j = (lo - 1 + kBins) % kBins;
      if (used[j] || hist[j] == 0 || smooth(j) > smooth(lo)) break;
      lo = j;
    }
    for (int k = 0; k < kBins / 4; ++k) {
      const int j = (hi + 1) % kBins;
      if (used[j] || hist[j] == 0 || smooth(j) > smooth(hi)) break;
      hi = j;
    }
    auto in_cluster = [&](const Impl::Sample& s) {
      const int b = bin(s.hue);
      return lo <= hi ? (b >= lo && b <= hi) : (b >= lo || b <= hi);
    };
    for (int j = lo;; j = (j + 1) % kBins) {
      used[j] = true;
      if (j == hi) break;
    }
    // A bead covers several blocks of one frame; scattered single blocks are noise.
    std::vector<int> per_frame(static_cast<std::size_t>(m.frames) + 1, 0);
    int most = 0, count = 0;
    double dmax = 0;
    for (const auto& s : m.outliers)
      if (in_cluster(s)) {
        most = std::max(most, ++per_frame[static_cast<std::size_t>(s.frame)]);
        dmax = std::max(dmax, s.d);
        ++count;
      }
    if (most < std::max(2.0, 0.5 * bead_blocks)) continue;
    cv::Vec3d sum(0, 0, 0);
    int n = 0;
    for (const auto& s : m.outliers) {
      if (!in_cluster(s) || s.d < 0.6 * dmax) continue;
      const float mx = std::max({s.rgb[0], s.rgb[1], s.rgb[2]});
      sum += cv::Vec3d(s.rgb[0], s.rgb[1], s.rgb[2]) * (255.0 / mx);
      ++n;
    }
    if (n == 0) continue;
    const Rgb c{sum[0] / n, sum[1] / n, sum[2] / n};
    // A tracer is one bead of its colour: a colour that forms many separate bead-sized blobs in
    // a typical frame is a dyed band or layer of beads (a section photo's band), not a tracer.
    const double min_blob = std::max(2.0, 0.5 * bead_blocks);
    std::vector<std::vector<cv::Point>> blocks_of(static_cast<std::size_t>(m.frames) + 1);
    for (const auto& s : m.outliers)
      if (in_cluster(s)) blocks_of[static_cast<std::size_t>(s.frame)].emplace_back(s.x, s.y);
    std::vector<int> blobs;
    for (const auto& b : blocks_of)
      if (static_cast<double>(b.size()) >= min_blob) blobs.push_back(BlobsInFrame(b, m.blocks_x, m.blocks_y, min_blob));
    std::nth_element(blobs.begin(), blobs.begin() + blobs.size() / 2, blobs.end());
    const int typical = blobs.empty() ? 0 : blobs[blobs.size() / 2];
    if (typical > kMaxBlobsPerTracerColor) {
      if (rejected)
        rejected->push_back(
            fmt::format("colour {:.0f},{:.0f},{:.0f} is not taken for a tracer: it forms {} separate "
                        "bead-sized blobs in a typical frame (a band or layer of beads of that "
                        "colour); give --tracer-color to track it anyway",
                        c[0], c[1], c[2], typical));
      continue;
    }
    bool close = false;
    for (const Found& f : found) close |= ColorDistance(f.rgb, c) < std::max(o.min_color_separation, 1.0);
    if (!close) found.push_back({c, count});
  }
  std::stable_sort(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.count > b.count; });
  for (const Found& f : found) out.push_back(f.rgb);
  return out;
}

std::vector<Rgb> FindTracerColors(const std::vector<BgrView>& frames, const TrackerOptions& options) {
  ColorFinder finder(options);
  for (const BgrView& v : frames) finder.Add(v);
  return finder.Colors();
}

std::vector<Rgb> FindTracerColors(VideoSource& source, const TrackerOptions& options,
                                  std::vector<std::string>* rejected, int* examined) {
  ColorFinder finder(options);
  const int want = options.auto_color_frames;
  const std::int64_t count = source.frame_count_hint();
  VideoFrame f;
  if (count > want) {
    // Runs of consecutive frames spread evenly over the video: a tracer that shows only late in
    // it is found too, and a run costs one seek (a tracer shows over many consecutive frames).
    const int runs = std::min(kColorSampleRuns, want);
    const int per_run = want / runs;
    for (int r = 0; r < runs; ++r) {
      const std::int64_t start = (count - per_run) * r / std::max(runs - 1, 1);
      if (!source.Seek(start)) break;
      for (int k = 0; k < per_run && source.Next(&f); ++k) finder.Add(f.image);
    }
  }
  // The first frames: a short video, one that cannot seek, or one whose length is unknown.
  if (finder.frames() == 0)
    while (finder.frames() < want && source.Next(&f)) finder.Add(f.image);
  if (examined) *examined = finder.frames();
  return finder.Colors(rejected);
}

namespace {

// The tracer colours: as given, or found in frames spread over the video (then it starts again).
std::vector<Rgb> TracerColors(VideoSource& source, const TrackRunOptions& options, TrackResult& res) {
  std::vector<Rgb> colors = options.tracker.tracer_colors;
  if (!colors.empty()) return colors;
  std::vector<std::string> rejected;
  int examined = 0;
  colors = FindTracerColors(source, options.tracker, &rejected, &examined);
  for (std::string& r : rejected) res.warnings.push_back(std::move(r));
  res.tracer_color_auto = !colors.empty();
  if (colors.empty())
    res.warnings.push_back(fmt::format(
        "no odd-coloured bead (tracer) found in {} frames spread over the video: nothing tracked", examined));
  source.Rewind();
  return colors;
}

// Every frame: detections (around the predicted positions while every tracer has an open
// sighting, else the whole frame), mapped to the wall, linked into each tracer's sightings.
class FrameLoop {
 public:
  FrameLoop(const TrackRunOptions& options, const std::vector<Rgb>& colors, TrackResult& res)
      : options_(options),
        colors_(colors),
        res_(res),
        tracker_(options.tracker),
        nt_(static_cast<int>(colors.size())),
        linkers_(static_cast<std::size_t>(nt_), SightingLinker(options.tracker.link, res.fps)),
        near_radius_(options.tracker.link.max_link_distance + options.tracker.max_radius +
                     2.0 * GridStep(options.tracker)),
        by_id_(static_cast<std::size_t>(nt_)) {}

  void Run(VideoSource& source) {
    VideoFrame f;
    std::int64_t done = 0;
    while (source.Next(&f)) {
      Frame(f);
      ++done;
      if (options_.progress && options_.progress_every > 0 && done % options_.progress_every == 0)
        options_.progress(done, source.frame_count_hint());
    }
  }
  const Tracker& tracker() const { return tracker_; }
  std::vector<std::vector<Sighting>> FinishSightings() {
    std::vector<std::vector<Sighting>> per_tracer(static_cast<std::size_t>(nt_));
    for (int k = 0; k < nt_; ++k)
      per_tracer[static_cast<std::size_t>(k)] = linkers_[static_cast<std::size_t>(k)].Finish();
    return per_tracer;
  }

 private:
  void Frame(const VideoFrame& f) {
    const BgrView& img = f.image;
    if (first_) FirstFrame(img);
    if (nt_ == 0) return;
    std::vector<Detection> dets = Detect(f.index, img);
    if (options_.wall_camera) MapToWall(dets);
    for (auto& v : by_id_) v.clear();
    for (const Detection& d : dets) by_id_[static_cast<std::size_t>(d.id)].push_back(d);
    for (int k = 0; k < nt_; ++k)
      linkers_[static_cast<std::size_t>(k)].Add(by_id_[static_cast<std::size_t>(k)], f.index);
    res_.detections.insert(res_.detections.end(), dets.begin(), dets.end());
  }

  // The camera must match the video; the chroma noise (for the colour tolerances) from it.
  void FirstFrame(const BgrView& img) {
    first_ = false;
    if (options_.wall_camera) {
      const auto& k = options_.wall_camera->intrinsics();
      if (k.width != img.width || k.height != img.height)
        throw InputError(fmt::format("--wall-camera: the camera's image size {}x{} does not match the video's {}x{}",
                                     k.width, k.height, img.width, img.height));
    }
    res_.chroma_noise = EstimateChromaNoise(img);
    if (nt_ > 0) tracker_.SetTracerColors(colors_, res_.chroma_noise);
  }

  // While every tracer has an open sighting, search around the predicted positions only; the
  // whole frame (block means first) when one is not in view, or every full_scan_every frames.
  std::vector<Detection> Detect(std::int64_t index, const BgrView& img) {
    predicted_.clear();
    bool all_open = true;
    for (const SightingLinker& l : linkers_) {
      const std::vector<Eigen::Vector2d> p = l.Predictions(index);
      all_open &= !p.empty();
      predicted_.insert(predicted_.end(), p.begin(), p.end());
    }
    const int every = options_.tracker.full_scan_every;
    if (!all_open || (every > 0 && index - last_full_scan_ >= every)) {
      last_full_scan_ = index;
      return tracker_.Detect(index, img);
    }
    return tracker_.DetectNear(index, img, predicted_, near_radius_);
  }

  void MapToWall(std::vector<Detection>& dets) {
    const calibration::WallCamera& cam = *options_.wall_camera;
    for (Detection& d : dets) {
      calibration::WallHit h = cam.WallFromPixel({d.x, d.y});
      if (h.ok() && options_.bead_diameter > 0) {
        // The bead's face on the wall images off its wall point: take the offset where the
        // centroid maps, then where the corrected point maps (the offset varies slowly).
        const Eigen::Vector2d seen(d.x, d.y);
        for (int pass = 0; pass < 2; ++pass) {
          const std::optional<Eigen::Vector2d> off =
              calibration::WallDiskImageOffset(cam, h.wall.z, h.wall.phi, 0.5 * options_.bead_diameter);
          if (!off) break;
          const calibration::WallHit moved = cam.WallFromPixel(seen - *off);
          if (!moved.ok()) break;
          h = moved;
          d.x = seen.x() - off->x();
          d.y = seen.y() - off->y();
        }
      }
      d.wall_ok = h.ok();
      if (h.ok()) {
        d.z = h.wall.z;
        d.phi = h.wall.phi;
      } else {
        ++res_.counters.off_wall;
      }
    }
  }

  const TrackRunOptions& options_;
  const std::vector<Rgb>& colors_;
  TrackResult& res_;
  Tracker tracker_;
  const int nt_;
  std::vector<SightingLinker> linkers_;
  const double near_radius_;
  std::vector<std::vector<Detection>> by_id_;
  std::vector<Eigen::Vector2d> predicted_;
  bool first_ = true;
  std::int64_t last_full_scan_ = -1000000;
};

// One tumbler, one cycle: with kEstimate every tracer's intervals vote in one fit, and each
// tracer's passes are counted with it (imaging/passes.h FitCycleToSightings). *origin says
// where the cycle came from.
std::optional<ComputePassesOptions> PassOptionsWithCycle(const TrackRunOptions& options,
                                                         const std::vector<std::vector<Sighting>>& per_tracer,
                                                         std::string* origin) {
  std::optional<ComputePassesOptions> pass_options = options.passes;
  if (!pass_options || pass_options->cycle != CycleSource::kEstimate) return pass_options;
  const int nt = static_cast<int>(per_tracer.size());
  std::vector<const std::vector<Sighting>*> all;
  for (const auto& sk : per_tracer) all.push_back(&sk);
  const core::CycleFit fit = FitCycleToSightings(all, *pass_options);
  if (fit.ok) {
    pass_options->cycle = CycleSource::kGiven;
    pass_options->cycle_offset = fit.offset;
    *origin = fmt::format("fitted to {} sighting intervals of {} tracer{}{}", fit.pairs, nt, nt == 1 ? "" : "s",
                          fit.doubled ? " (" + fit.note + ")" : "");
  } else {
    pass_options->cycle = CycleSource::kGeometry;
    *origin = "no estimate (" + fit.note + "): the geometric stay alone";
  }
  return pass_options;
}

// Each tracer's summary, sightings and (with pass options) passes, pooled into the result.
void PoolTracers(const TrackRunOptions& options, const std::vector<Rgb>& colors,
                 const std::vector<std::vector<Sighting>>& per_tracer,
                 const std::optional<ComputePassesOptions>& pass_options, const std::string& fitted_origin,
                 TrackResult& res) {
  const int nt = static_cast<int>(colors.size());
  res.tracers.resize(static_cast<std::size_t>(nt));
  int fraction_pairs = 0;
  double fraction_matched = 0.0;
  for (int k = 0; k < nt; ++k) {
    TracerSummary& s = res.tracers[static_cast<std::size_t>(k)];
    s.id = k;
    s.rgb = colors[static_cast<std::size_t>(k)];
    const std::vector<Sighting>& sk = per_tracer[static_cast<std::size_t>(k)];
    s.sightings = static_cast<std::int64_t>(sk.size());
    if (pass_options) {
      ComputePassesOptions po = *pass_options;
      po.tracer_id = k;
      const PassesSummary p = ComputePasses(sk, po);
      res.passes.passes.insert(res.passes.passes.end(), p.passes.begin(), p.passes.end());
      res.passes.level = p.level;
      res.passes.period = p.period;
      res.passes.pairs += p.pairs;
      res.passes.same_pass += p.same_pass;
      res.passes.beyond_max += p.beyond_max;
      res.passes.cycle_source = p.cycle_source;
      res.passes.cycle_origin = p.cycle_origin;
      res.passes.cycle_offset = p.cycle_offset;
      res.passes.cycle_equator = p.cycle_equator;
      if (p.fraction_pairs > 0) {
        fraction_pairs += p.fraction_pairs;
        fraction_matched += p.integer_fraction * p.fraction_pairs;
      }
      s.passes = static_cast<std::int64_t>(p.passes.size());
    }
    res.sightings.insert(res.sightings.end(), sk.begin(), sk.end());
  }
  if (pass_options) {
    if (options.passes->cycle == CycleSource::kEstimate) {
      res.passes.cycle_source =
          pass_options->cycle == CycleSource::kGiven ? CycleSource::kEstimate : CycleSource::kGeometry;
      res.passes.cycle_origin = fitted_origin;
    }
    res.passes.fraction_pairs = fraction_pairs;
    res.passes.integer_fraction =
        fraction_pairs > 0 ? fraction_matched / fraction_pairs : std::numeric_limits<double>::quiet_NaN();
  }
}

}  // namespace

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
  const std::vector<Rgb> colors = TracerColors(source, options, res);
  const int nt = static_cast<int>(colors.size());
  FrameLoop loop(options, colors, res);
  loop.Run(source);

  res.frames = source.frames_read();
  res.decode_failures = source.decode_failures();
  for (const std::string& w : source.warnings()) res.warnings.push_back(w);
  res.tracer_found = nt > 0;
  const std::int64_t off_wall = res.counters.off_wall;
  res.counters = loop.tracker().counters();
  res.counters.off_wall = off_wall;
  res.counters.frames = res.frames;
  res.counters.decode_failures = res.decode_failures;
  const std::vector<std::vector<Sighting>> per_tracer = loop.FinishSightings();
  std::string fitted_origin;
  const std::optional<ComputePassesOptions> pass_options = PassOptionsWithCycle(options, per_tracer, &fitted_origin);
  PoolTracers(options, colors, per_tracer, pass_options, fitted_origin, res);
  for (const Detection& d : res.detections) ++res.tracers[static_cast<std::size_t>(d.id)].detections;
  for (const TracerSummary& s : res.tracers)
    if (s.detections == 0)
      res.warnings.push_back(
          fmt::format("tracer {} (colour {}) never seen in {} frames", s.id, RgbText(s.rgb), res.frames));
  SortSightings(&res.sightings);
  std::stable_sort(res.passes.passes.begin(), res.passes.passes.end(),
                   [](const Pass& a, const Pass& b) { return a.t_first < b.t_first; });
  if (options.passes) res.has_passes = true;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace tumbler::imaging
