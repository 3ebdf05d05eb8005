#pragma once
// Private helpers of render/src: a float BGR canvas, front-to-back compositing, post effects.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "tumbler/render/render.h"

namespace tumbler::render::internal {

// A float BGR image (0..255 scale), row-major, 3 floats per pixel.
struct Canvas {
  int width = 0, height = 0;
  std::vector<float> data;
  Canvas(int w, int h) : width(w), height(h), data(static_cast<std::size_t>(w) * h * 3, 0.f) {}
  float* at(int x, int y) { return data.data() + (static_cast<std::size_t>(y) * width + x) * 3; }
  void Set(int x, int y, const Bgr& c) {
    float* p = at(x, y);
    p[0] = static_cast<float>(c[0]);
    p[1] = static_cast<float>(c[1]);
    p[2] = static_cast<float>(c[2]);
  }
};

// Coverage of a pixel by an edge at signed distance sd (px, < 0 inside): a one-pixel ramp.
inline double Coverage(double sd_px) { return std::clamp(0.5 - sd_px, 0.0, 1.0); }

inline Bgr Mix(const Bgr& a, const Bgr& b, double t) {
  return {a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t};
}
inline Bgr Scale(const Bgr& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }

// One covering object at a pixel.
struct Layer {
  double depth = 0;  // smaller = in front
  double alpha = 0;  // coverage, (0, 1]
  Bgr color{0, 0, 0};
  int label = 0;               // species (or label) of the object
  std::int64_t id = -1;        // particle index
  bool centre_inside = false;  // the pixel centre lies inside the object
};

// A small fixed-capacity list of layers (the few objects covering one pixel).
struct Layers {
  static constexpr int kMax = 12;
  std::array<Layer, kMax> l;
  int n = 0;
  void Add(const Layer& x) {
    if (n < kMax) {
      l[n++] = x;
      return;
    }
    // Full: replace the deepest if this one is in front.
    int worst = 0;
    for (int i = 1; i < n; ++i)
      if (l[i].depth > l[worst].depth) worst = i;
    if (x.depth < l[worst].depth) l[worst] = x;
  }
  // Visible weight (coverage left by the layers in front x own coverage) of particle `id`.
  double VisibleWeight(std::int64_t id) const {
    double t = 1.0, w = 0.0;
    for (int i = 0; i < n; ++i) {
      if (l[i].id == id) w += t * l[i].alpha;
      t *= 1.0 - l[i].alpha;
    }
    return w;
  }
  void Sort() {
    std::sort(l.begin(), l.begin() + n, [](const Layer& a, const Layer& b) { return a.depth < b.depth; });
  }
  // Front-to-back over `base`; the label of the front-most layer containing the pixel centre
  // (or `base_label`).
  Bgr Composite(const Bgr& base, int base_label, int* label) const {
    Bgr out{0, 0, 0};
    double t = 1.0;
    int lab = base_label;
    bool lab_set = false;
    for (int i = 0; i < n; ++i) {
      const Layer& x = l[i];
      for (int c = 0; c < 3; ++c) out[c] += t * x.alpha * x.color[c];
      t *= 1.0 - x.alpha;
      if (!lab_set && x.centre_inside) {
        lab = x.label;
        lab_set = true;
      }
    }
    for (int c = 0; c < 3; ++c) out[c] += t * base[c];
    if (label) *label = lab;
    return out;
  }
};

// Objects binned by image tiles (CSR): tile -> indices of the objects whose bounding box meets it.
struct TileBins {
  int tile = 16, tiles_x = 0, tiles_y = 0;
  std::vector<int> start, items;
  // boxes: (x0, y0, x1, y1) in px per object (inclusive pixel ranges, may exceed the image).
  void Build(int width, int height, const std::vector<std::array<double, 4>>& boxes);
  // Objects of the tile holding pixel (x, y).
  const int* begin(int x, int y) const { return items.data() + start[Index(x, y)]; }
  const int* end(int x, int y) const { return items.data() + start[Index(x, y) + 1]; }
  int Index(int x, int y) const { return (y / tile) * tiles_x + (x / tile); }
};

// Vignetting, blur, noise (each only when asked), then rounding to 8-bit BGR.
calibration::Raster Finish(Canvas& canvas, const Effects& effects, std::int64_t frame_index);

// Shading factor of a sphere seen at normalised radius q = rho / r in [0, 1].
inline double SphereShade(double q) { return 0.55 + 0.45 * std::sqrt(std::max(0.0, 1.0 - q * q)); }

// The options the top and section views share: image size (16..20000 px per side), shell
// inner radius (> 0 m) and thickness (>= 0 m). Empty when valid, else what is wrong.
std::string CheckImageAndShell(int width, int height, double inner_radius, double thickness);

}  // namespace tumbler::render::internal
