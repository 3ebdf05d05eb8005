#include "tumbler/imaging/localize.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/LU>
#include <ceres/tiny_solver.h>

namespace tumbler::imaging {

const char* ToString(LocalizeMethod m) {
  switch (m) {
    case LocalizeMethod::kCentroid:
      return "centroid";
    case LocalizeMethod::kGaussian:
      return "gaussian";
    case LocalizeMethod::kRadialSymmetry:
      return "radial-symmetry";
    case LocalizeMethod::kDisk:
      return "disk";
  }
  return "unknown";
}

bool ParseLocalizeMethod(const std::string& t, LocalizeMethod* m) {
  if (t == "centroid")
    *m = LocalizeMethod::kCentroid;
  else if (t == "gaussian")
    *m = LocalizeMethod::kGaussian;
  else if (t == "radial-symmetry" || t == "radial")
    *m = LocalizeMethod::kRadialSymmetry;
  else if (t == "disk")
    *m = LocalizeMethod::kDisk;
  else
    return false;
  return true;
}

bool LocalizeOptions::IsValid(std::string* why) const {
  if (half_window < 2 || half_window > 100) {
    if (why) *why = "half_window must be in [2, 100] px";
    return false;
  }
  if (!(sigma_guess > 0)) {
    if (why) *why = "sigma_guess must be > 0 px";
    return false;
  }
  if (max_iterations < 1) {
    if (why) *why = "max_iterations must be >= 1";
    return false;
  }
  return true;
}

namespace {

struct Window {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // inclusive bounds
  int nx() const { return x1 - x0 + 1; }
  int ny() const { return y1 - y0 + 1; }
};

Window MakeWindow(const FloatView& im, const Eigen::Vector2d& c, int h) {
  const int cx = static_cast<int>(std::lround(std::clamp(c.x(), 0.0, im.width - 1.0)));
  const int cy = static_cast<int>(std::lround(std::clamp(c.y(), 0.0, im.height - 1.0)));
  Window w;
  w.x0 = std::max(0, cx - h);
  w.y0 = std::max(0, cy - h);
  w.x1 = std::min(im.width - 1, cx + h);
  w.y1 = std::min(im.height - 1, cy + h);
  return w;
}

double BorderMedian(const FloatView& im, const Window& w) {
  std::vector<float> v;
  v.reserve(2 * (w.nx() + w.ny()));
  for (int x = w.x0; x <= w.x1; ++x) {
    v.push_back(im.at(x, w.y0));
    v.push_back(im.at(x, w.y1));
  }
  for (int y = w.y0 + 1; y < w.y1; ++y) {
    v.push_back(im.at(w.x0, y));
    v.push_back(im.at(w.x1, y));
  }
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

SpotEstimate CentroidOnce(const FloatView& im, const Window& w) {
  SpotEstimate e;
  const double bg = BorderMedian(im, w);
  double s = 0, sx = 0, sy = 0, peak = 0;
  for (int y = w.y0; y <= w.y1; ++y)
    for (int x = w.x0; x <= w.x1; ++x) {
      const double v = im.at(x, y) - bg;
      peak = std::max(peak, v);
      if (v <= 0) continue;
      s += v;
      sx += v * x;
      sy += v * y;
    }
  e.pixels = w.nx() * w.ny();
  e.background = bg;
  e.amplitude = peak;
  if (!(s > 0)) return e;
  e.position = {sx / s, sy / s};
  e.ok = true;
  return e;
}

SpotEstimate DiskOnce(const FloatView& im, const Window& w) {
  SpotEstimate e;
  const int nx = w.nx(), ny = w.ny();
  e.pixels = nx * ny;
  std::vector<float> border;
  border.reserve(2 * (nx + ny));
  for (int x = w.x0; x <= w.x1; ++x) {
    border.push_back(im.at(x, w.y0));
    border.push_back(im.at(x, w.y1));
  }
  for (int y = w.y0 + 1; y < w.y1; ++y) {
    border.push_back(im.at(w.x0, y));
    border.push_back(im.at(w.x1, y));
  }
  const std::size_t mid = border.size() / 2;
  std::nth_element(border.begin(), border.begin() + mid, border.end());
  const double bg = border[mid];
  for (float& v : border) v = std::abs(v - static_cast<float>(bg));
  std::nth_element(border.begin(), border.begin() + mid, border.end());
  const double sigma_b = 1.4826 * border[mid];
  std::vector<float> v(static_cast<std::size_t>(nx) * ny);
  double vmax = 0;
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const float a = static_cast<float>(im.at(w.x0 + x, w.y0 + y) - bg);
      v[static_cast<std::size_t>(y) * nx + x] = a;
      vmax = std::max(vmax, static_cast<double>(a));
    }
  e.background = bg;
  e.amplitude = vmax;
  if (!(vmax > 0) || nx < 3 || ny < 3) return e;
  std::vector<float> upper;
  upper.reserve(v.size());
  for (float a : v)
    if (a > 0.5 * vmax) upper.push_back(a);
  const std::size_t k = upper.size() * 15 / 100;
  std::nth_element(upper.begin(), upper.begin() + k, upper.end());
  const double level = upper[k];  // ~ the bead's limb: the darkest of its fully covered pixels
  const double t = std::min(2.0 * sigma_b, 0.1 * level);
  // Pixels below the level that the window border cannot reach through other such pixels
  // (4-connected) are holes inside the bead (a highlight, noise): they weigh 1.
  std::vector<std::uint8_t> reach(v.size(), 0);
  std::vector<int> stack;
  auto push = [&](int x, int y) {
    const std::size_t i = static_cast<std::size_t>(y) * nx + x;
    if (reach[i] || v[i] >= level) return;
    reach[i] = 1;
    stack.push_back(static_cast<int>(i));
  };
  for (int x = 0; x < nx; ++x) {
    push(x, 0);
    push(x, ny - 1);
  }
  for (int y = 1; y < ny - 1; ++y) {
    push(0, y);
    push(nx - 1, y);
  }
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const int x = i % nx, y = i / nx;
    if (x > 0) push(x - 1, y);
    if (x + 1 < nx) push(x + 1, y);
    if (y > 0) push(x, y - 1);
    if (y + 1 < ny) push(x, y + 1);
  }
  const double inv = 1.0 / (level - t);
  double s = 0, sx = 0, sy = 0;
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * nx + x;
      const double wt = reach[i] ? std::clamp((v[i] - t) * inv, 0.0, 1.0) : 1.0;
      s += wt;
      sx += wt * (w.x0 + x);
      sy += wt * (w.y0 + y);
    }
  if (!(s > 0)) return e;
  e.position = {sx / s, sy / s};
  e.amplitude = level;
  e.ok = true;
  return e;
}

SpotEstimate Disk(const FloatView& im, const Eigen::Vector2d& start, int h) {
  SpotEstimate e = DiskOnce(im, MakeWindow(im, start, h));
  for (int k = 0; k < 2 && e.ok; ++k) {
    const SpotEstimate f = DiskOnce(im, MakeWindow(im, e.position, h));
    if (!f.ok) break;
    e = f;
  }
  return e;
}

SpotEstimate Centroid(const FloatView& im, const Eigen::Vector2d& start, int h) {
  SpotEstimate e = CentroidOnce(im, MakeWindow(im, start, h));
  for (int k = 0; k < 2 && e.ok; ++k) {
    const SpotEstimate f = CentroidOnce(im, MakeWindow(im, e.position, h));
    if (!f.ok) break;
    e = f;
  }
  return e;
}

// The window's residuals b + A exp(-r^2 / 2 s^2) - I(x, y) with the analytic Jacobian, for
// Ceres' TinySolver (Levenberg-Marquardt on dense normal equations, no per-solve problem set-up:
// a 5-parameter fit of a few hundred pixels costs tens of microseconds, not hundreds).
struct GaussianResiduals {
  typedef double Scalar;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = 5 };
  FloatView im;
  Window w;
  int NumResiduals() const { return w.nx() * w.ny(); }
  bool operator()(const double* p, double* res, double* jac) const {
    const double x0 = p[0], y0 = p[1], A = p[2], s = p[3], b = p[4];
    if (!(s > 0.05)) return false;
    const double inv2s2 = 1.0 / (2 * s * s), inv_s2 = 1.0 / (s * s);
    const int n = NumResiduals();
    int k = 0;
    for (int y = w.y0; y <= w.y1; ++y) {
      const double dy = y - y0;
      for (int x = w.x0; x <= w.x1; ++x, ++k) {
        const double dx = x - x0;
        const double r2 = dx * dx + dy * dy;
        const double g = std::exp(-r2 * inv2s2);
        res[k] = b + A * g - im.at(x, y);
        if (jac) {  // column-major: parameter i of residual k at jac[i * n + k]
          const double Ag = A * g;
          jac[k] = Ag * dx * inv_s2;
          jac[n + k] = Ag * dy * inv_s2;
          jac[2 * n + k] = g;
          jac[3 * n + k] = Ag * r2 * inv_s2 / s;
          jac[4 * n + k] = 1.0;
        }
      }
    }
    return true;
  }
};

SpotEstimate Gaussian(const FloatView& im, const Eigen::Vector2d& start, const LocalizeOptions& o) {
  SpotEstimate c = Centroid(im, start, o.half_window);
  if (!c.ok) return c;
  const Window w = MakeWindow(im, c.position, o.half_window);
  GaussianResiduals f{im, w};
  Eigen::Matrix<double, 5, 1> p;
  p << c.position.x(), c.position.y(), std::max(c.amplitude, 1e-6), o.sigma_guess, c.background;
  ceres::TinySolver<GaussianResiduals> solver;
  solver.options.max_num_iterations = o.max_iterations;
  solver.options.gradient_tolerance = 1e-12;
  solver.options.parameter_tolerance = 1e-8;  // relative to |p| ~ the window position: ~1e-6 px
  // Stop when the cost changes by less than 1e-9 of the window's initial scatter (an absolute
  // tolerance in TinySolver): far below the noise-limited precision, while a spot that is not
  // quite Gaussian (a shaded disk) converges only linearly and would spend its iterations there.
  double scatter = 0;
  for (int y = w.y0; y <= w.y1; ++y)
    for (int x = w.x0; x <= w.x1; ++x) scatter += 0.5 * (im.at(x, y) - c.background) * (im.at(x, y) - c.background);
  solver.options.function_tolerance = 1e-9 * std::max(scatter, 1e-12);
  const auto& sum = solver.Solve(f, &p);
  SpotEstimate e;
  e.pixels = w.nx() * w.ny();
  e.iterations = sum.iterations;
  e.position = {p[0], p[1]};
  e.amplitude = p[2];
  e.sigma = p[3];
  e.background = p[4];
  const bool inside = p[0] >= w.x0 - 1 && p[0] <= w.x1 + 1 && p[1] >= w.y0 - 1 && p[1] <= w.y1 + 1;
  e.ok = p.allFinite() && sum.final_cost >= 0 && inside && p[2] > 0 && p[3] > 0.1 && p[3] < 2.0 * o.half_window;
  if (!e.ok) {  // fall back to the centroid rather than returning a diverged fit
    c.ok = true;
    c.iterations = e.iterations;
    return c;
  }
  return e;
}

SpotEstimate RadialSymmetryOnce(const FloatView& im, const Window& w) {
  SpotEstimate e;
  const int nx = w.nx(), ny = w.ny();
  e.pixels = nx * ny;
  if (nx < 3 || ny < 3) return e;
  const int mx = nx - 1, my = ny - 1;  // corner grid
  std::vector<double> du(mx * my), dv(mx * my);
  for (int j = 0; j < my; ++j)
    for (int i = 0; i < mx; ++i) {
      const int x = w.x0 + i, y = w.y0 + j;
      du[j * mx + i] = im.at(x + 1, y) - im.at(x, y + 1);
      dv[j * mx + i] = im.at(x, y) - im.at(x + 1, y + 1);
    }
  // 3x3 box smoothing ('same', zero padded, as conv2 in the reference code).
  auto smooth = [&](const std::vector<double>& a) {
    std::vector<double> out(a.size(), 0.0);
    for (int j = 0; j < my; ++j)
      for (int i = 0; i < mx; ++i) {
        double s = 0;
        for (int b = -1; b <= 1; ++b)
          for (int c = -1; c <= 1; ++c) {
            const int jj = j + b, ii = i + c;
            if (jj >= 0 && jj < my && ii >= 0 && ii < mx) s += a[jj * mx + ii];
          }
        out[j * mx + i] = s / 9.0;
      }
    return out;
  };
  const std::vector<double> fu = smooth(du), fv = smooth(dv);
  std::vector<double> gx(mx * my), gy(mx * my), g2(mx * my);
  double sg = 0, scx = 0, scy = 0;
  for (int j = 0; j < my; ++j)
    for (int i = 0; i < mx; ++i) {
      const int k = j * mx + i;
      gx[k] = fu[k] - fv[k];
      gy[k] = -fu[k] - fv[k];
      g2[k] = gx[k] * gx[k] + gy[k] * gy[k];
      const double px = w.x0 + i + 0.5, py = w.y0 + j + 0.5;
      sg += g2[k];
      scx += g2[k] * px;
      scy += g2[k] * py;
    }
  if (!(sg > 0)) return e;
  const double cx = scx / sg, cy = scy / sg;
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  for (int j = 0; j < my; ++j)
    for (int i = 0; i < mx; ++i) {
      const int k = j * mx + i;
      if (!(g2[k] > 0)) continue;
      const double px = w.x0 + i + 0.5, py = w.y0 + j + 0.5;
      const double dist = std::sqrt((px - cx) * (px - cx) + (py - cy) * (py - cy));
      const double wk = g2[k] / std::max(dist, 1e-3);
      const double gn = std::sqrt(g2[k]);
      const Eigen::Vector2d n(gy[k] / gn, -gx[k] / gn);  // normal of the gradient line
      const Eigen::Matrix2d nnT = wk * n * n.transpose();
      A += nnT;
      rhs += nnT * Eigen::Vector2d(px, py);
    }
  if (std::abs(A.determinant()) < 1e-12 * A.squaredNorm()) return e;
  e.position = A.partialPivLu().solve(rhs);
  if (!e.position.allFinite()) return e;
  e.background = BorderMedian(im, w);
  float peak = -1e30f;
  for (int y = w.y0; y <= w.y1; ++y)
    for (int x = w.x0; x <= w.x1; ++x) peak = std::max(peak, im.at(x, y));
  e.amplitude = peak - e.background;
  e.ok = e.position.x() >= w.x0 - 1 && e.position.x() <= w.x1 + 1 && e.position.y() >= w.y0 - 1 &&
         e.position.y() <= w.y1 + 1;
  return e;
}

SpotEstimate RadialSymmetry(const FloatView& im, const Eigen::Vector2d& start, int h) {
  // Centre the window on the centroid first, then once on the radial-symmetry estimate.
  SpotEstimate c = Centroid(im, start, h);
  SpotEstimate e = RadialSymmetryOnce(im, MakeWindow(im, c.ok ? c.position : start, h));
  if (e.ok) {
    const SpotEstimate f = RadialSymmetryOnce(im, MakeWindow(im, e.position, h));
    if (f.ok) e = f;
  }
  if (!e.ok && c.ok) return c;
  return e;
}

}  // namespace

SpotEstimate LocalizeSpot(const FloatView& image, const Eigen::Vector2d& start, const LocalizeOptions& options) {
  if (image.data == nullptr || image.width < 3 || image.height < 3) return {};
  switch (options.method) {
    case LocalizeMethod::kCentroid:
      return Centroid(image, start, options.half_window);
    case LocalizeMethod::kGaussian:
      return Gaussian(image, start, options);
    case LocalizeMethod::kRadialSymmetry:
      return RadialSymmetry(image, start, options.half_window);
    case LocalizeMethod::kDisk:
      return Disk(image, start, options.half_window);
  }
  return {};
}

}  // namespace tumbler::imaging
