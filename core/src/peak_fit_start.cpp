// Automatic start of the peak fitter and the normalisation of the data (no Ceres here).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "peak_fit_internal.h"

namespace tumbler::core::peak_fit_detail {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  double lo = *std::max_element(v.begin(), v.begin() + m);
  return 0.5 * (lo + hi);
}

bool HasConstantTerm(Baseline b) { return b == Baseline::kConstant || b == Baseline::kLinear; }

// Baseline estimate (internal units) from the two ends of the profile.
std::vector<double> BaselineFromEnds(Baseline baseline, std::span<const double> xn, std::span<const double> yn) {
  const int n = static_cast<int>(xn.size());
  const int m = std::max(2, n / 10);
  std::vector<double> xl, yl, xr, yr;
  for (int i = 0; i < std::min(m, n); ++i) {
    xl.push_back(xn[i]);
    yl.push_back(yn[i]);
  }
  for (int i = std::max(0, n - m); i < n; ++i) {
    xr.push_back(xn[i]);
    yr.push_back(yn[i]);
  }
  switch (baseline) {
    case Baseline::kNone:
      return {};
    case Baseline::kConstant: {
      std::vector<double> both = yl;
      both.insert(both.end(), yr.begin(), yr.end());
      return {Median(both)};
    }
    case Baseline::kLinear: {
      const double x1 = Median(xl), y1 = Median(yl), x2 = Median(xr), y2 = Median(yr);
      const double slope = (x2 > x1) ? (y2 - y1) / (x2 - x1) : 0.0;
      return {y1 - slope * x1, slope};
    }
    case Baseline::kExponential: {
      // Weighted line fit of log y (weights y^2) on the positive end points.
      double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
      auto add = [&](const std::vector<double>& xs, const std::vector<double>& ys) {
        for (size_t i = 0; i < xs.size(); ++i) {
          if (!(ys[i] > 0)) continue;
          const double w = ys[i] * ys[i], ly = std::log(ys[i]);
          sw += w;
          sx += w * xs[i];
          sy += w * ly;
          sxx += w * xs[i] * xs[i];
          sxy += w * xs[i] * ly;
        }
      };
      add(xl, yl);
      add(xr, yr);
      const double det = sw * sxx - sx * sx;
      if (sw > 0 && det > 1e-12 * sw * sw) {
        const double slope = (sw * sxy - sx * sy) / det;
        const double icpt = (sy - slope * sx) / sw;
        return {std::exp(icpt), -slope};
      }
      std::vector<double> both = yl;
      both.insert(both.end(), yr.begin(), yr.end());
      const double med = Median(both);
      return {med > 0 ? med : 1e-3, 0.0};
    }
  }
  return {};
}

double BaselineAt(Baseline baseline, std::span<const double> b, double x) {
  switch (baseline) {
    case Baseline::kNone:
      return 0.0;
    case Baseline::kConstant:
      return b[0];
    case Baseline::kLinear:
      return b[0] + b[1] * x;
    case Baseline::kExponential:
      return b[0] * std::exp(-b[1] * x);
  }
  return 0.0;
}

}  // namespace

Normalisation MakeNormalisation(Baseline baseline, std::span<const double> x, std::span<const double> y) {
  Normalisation nz;
  const auto [xmin_it, xmax_it] = std::minmax_element(x.begin(), x.end());
  const auto [ymin_it, ymax_it] = std::minmax_element(y.begin(), y.end());
  const double xmin = *xmin_it, xmax = *xmax_it, ymin = *ymin_it, ymax = *ymax_it;
  nz.xc = 0.5 * (xmin + xmax);
  nz.xs = 0.5 * (xmax - xmin);
  if (!(nz.xs > 1e-300)) nz.xs = std::max(1.0, std::abs(nz.xc));
  if (HasConstantTerm(baseline)) {
    nz.yc = 0.5 * (ymin + ymax);
    nz.ys = 0.5 * (ymax - ymin);
    if (!(nz.ys > 1e-14 * std::max(std::abs(ymin), std::abs(ymax))) || !(nz.ys > 1e-300))
      nz.ys = std::max(1.0, std::abs(nz.yc));
  } else {
    nz.yc = 0.0;
    nz.ys = std::max(std::abs(ymin), std::abs(ymax));
    if (!(nz.ys > 1e-300)) nz.ys = 1.0;
  }
  return nz;
}

std::vector<double> ToInternal(Baseline baseline, int num_peaks, const Normalisation& nz, std::span<const double> p) {
  std::vector<double> t(p.begin(), p.end());
  int o = 0;
  switch (baseline) {
    case Baseline::kNone:
      break;
    case Baseline::kConstant:
      t[0] = (p[0] - nz.yc) / nz.ys;
      o = 1;
      break;
    case Baseline::kLinear:
      t[1] = p[1] * nz.xs / nz.ys;
      t[0] = (p[0] + p[1] * nz.xc - nz.yc) / nz.ys;
      o = 2;
      break;
    case Baseline::kExponential:
      t[1] = p[1] * nz.xs;
      t[0] = p[0] * std::exp(-p[1] * nz.xc) / nz.ys;
      o = 2;
      break;
  }
  for (int k = 0; k < num_peaks; ++k) {
    const int i = o + 3 * k;
    t[i] = p[i] / nz.ys;
    t[i + 1] = (p[i + 1] - nz.xc) / nz.xs;
    t[i + 2] = std::log(p[i + 2] / nz.xs);
  }
  return t;
}

std::vector<double> ToOriginal(Baseline baseline, int num_peaks, const Normalisation& nz, std::span<const double> t,
                               std::vector<double>* jac) {
  const int np = static_cast<int>(t.size());
  std::vector<double> p(t.begin(), t.end());
  if (jac) jac->assign(static_cast<size_t>(np) * np, 0.0);
  auto J = [&](int r, int c) -> double& { return (*jac)[static_cast<size_t>(r) * np + c]; };
  int o = 0;
  switch (baseline) {
    case Baseline::kNone:
      break;
    case Baseline::kConstant:
      p[0] = nz.yc + nz.ys * t[0];
      if (jac) J(0, 0) = nz.ys;
      o = 1;
      break;
    case Baseline::kLinear:
      p[1] = nz.ys * t[1] / nz.xs;
      p[0] = nz.yc + nz.ys * t[0] - p[1] * nz.xc;
      if (jac) {
        J(1, 1) = nz.ys / nz.xs;
        J(0, 0) = nz.ys;
        J(0, 1) = -nz.xc * nz.ys / nz.xs;
      }
      o = 2;
      break;
    case Baseline::kExponential: {
      p[1] = t[1] / nz.xs;
      const double e = std::exp(t[1] * nz.xc / nz.xs);
      p[0] = nz.ys * t[0] * e;
      if (jac) {
        J(1, 1) = 1.0 / nz.xs;
        J(0, 0) = nz.ys * e;
        J(0, 1) = p[0] * nz.xc / nz.xs;
      }
      o = 2;
      break;
    }
  }
  for (int k = 0; k < num_peaks; ++k) {
    const int i = o + 3 * k;
    p[i] = nz.ys * t[i];
    p[i + 1] = nz.xc + nz.xs * t[i + 1];
    p[i + 2] = nz.xs * std::exp(t[i + 2]);
    if (jac) {
      J(i, i) = nz.ys;
      J(i + 1, i + 1) = nz.xs;
      J(i + 2, i + 2) = p[i + 2];
    }
  }
  return p;
}

double NoiseSigma(std::span<const double> y) {
  if (y.size() < 3) return 0.0;
  std::vector<double> d;
  d.reserve(y.size() - 2);
  for (size_t i = 1; i + 1 < y.size(); ++i) d.push_back(std::abs(y[i + 1] - 2 * y[i] + y[i - 1]));
  return 1.4826 * Median(std::move(d)) / std::sqrt(6.0);
}

std::vector<double> MovingAverage(std::span<const double> v, int h) {
  const int n = static_cast<int>(v.size());
  std::vector<double> out(n);
  std::vector<double> cum(n + 1, 0.0);
  for (int i = 0; i < n; ++i) cum[i + 1] = cum[i] + v[i];
  for (int i = 0; i < n; ++i) {
    const int w = std::min({h, i, n - 1 - i});  // symmetric window, shrinking at the ends
    out[i] = (cum[i + w + 1] - cum[i - w]) / (2 * w + 1);
  }
  return out;
}

std::vector<double> StartFromData(Baseline baseline, int num_peaks, int smoothing_half_width,
                                  std::span<const double> xn, std::span<const double> yn) {
  const int n = static_cast<int>(xn.size());
  const int h = smoothing_half_width > 0 ? smoothing_half_width : std::max(1, n / 100);
  std::vector<double> ys = MovingAverage(MovingAverage(yn, h), h);
  std::vector<double> theta = BaselineFromEnds(baseline, xn, ys);
  std::vector<double> r(n);
  for (int i = 0; i < n; ++i) r[i] = ys[i] - BaselineAt(baseline, theta, xn[i]);

  // Peaks of either sign: follow the larger excursion.
  const auto [mn, mx] = std::minmax_element(r.begin(), r.end());
  const double sign = (std::abs(*mn) > std::abs(*mx)) ? -1.0 : 1.0;
  const double range = n > 1 ? xn[n - 1] - xn[0] : 1.0;
  std::vector<double> gaps;
  for (int i = 1; i < n; ++i) gaps.push_back(xn[i] - xn[i - 1]);
  double dx = gaps.empty() ? 1.0 : Median(gaps);
  if (!(dx > 0)) dx = range > 0 ? range / std::max(1, n - 1) : 1.0;
  // Variance of the twice-applied box filter (in x units), to undo its broadening.
  const double box_var = 2.0 * ((2.0 * h + 1) * (2.0 * h + 1) - 1.0) / 12.0 * dx * dx;

  for (int k = 0; k < num_peaks; ++k) {
    int imax = 0;
    for (int i = 1; i < n; ++i)
      if (sign * r[i] > sign * r[imax]) imax = i;
    double a = r[imax];
    double mu = xn[imax];
    // Log-parabola through the top three points (all on the peak's side of zero).
    if (imax > 0 && imax + 1 < n && sign * r[imax - 1] > 0 && sign * r[imax + 1] > 0 && sign * a > 0) {
      const double l0 = std::log(sign * r[imax - 1]), l1 = std::log(sign * a), l2 = std::log(sign * r[imax + 1]);
      const double x0 = xn[imax - 1], x1 = xn[imax], x2 = xn[imax + 1];
      // Vertex of the parabola through (x0,l0), (x1,l1), (x2,l2).
      const double d01 = (l1 - l0) / (x1 - x0), d12 = (l2 - l1) / (x2 - x1);
      const double c2 = (d12 - d01) / (x2 - x0);
      if (c2 < 0) {
        const double v = 0.5 * (x0 + x1) - d01 / (2 * c2);
        if (std::abs(v - x1) <= (x2 - x0)) mu = v;
      }
    }
    // Half-maximum width on each side (linear interpolation); one side if the other is cut off.
    const double half = 0.5 * a;
    double left = std::numeric_limits<double>::quiet_NaN(), right = left;
    for (int i = imax; i > 0; --i) {
      if (sign * r[i - 1] <= sign * half) {
        const double f = (r[i] - half) / (r[i] - r[i - 1]);
        left = xn[i] - f * (xn[i] - xn[i - 1]);
        break;
      }
    }
    for (int i = imax; i + 1 < n; ++i) {
      if (sign * r[i + 1] <= sign * half) {
        const double f = (r[i] - half) / (r[i] - r[i + 1]);
        right = xn[i] + f * (xn[i + 1] - xn[i]);
        break;
      }
    }
    double hwhm;
    if (std::isfinite(left) && std::isfinite(right))
      hwhm = 0.5 * (right - left);
    else if (std::isfinite(left))
      hwhm = xn[imax] - left;
    else if (std::isfinite(right))
      hwhm = right - xn[imax];
    else
      hwhm = 0.25 * range / num_peaks;
    double sig_s2 = hwhm * hwhm / (2.0 * std::log(2.0));
    double sig2 = std::max(sig_s2 - box_var, 0.25 * dx * dx);
    double sigma = std::sqrt(sig2);
    if (!(sigma > 0)) sigma = range > 0 ? 0.1 * range : 1.0;
    // Smoothing lowers the top by sigma / sigma_smoothed.
    const double amp = (a == 0.0 ? sign * 1e-3 : a) * std::sqrt(std::max(sig_s2, sig2) / sig2);
    theta.push_back(amp);
    theta.push_back(mu);
    theta.push_back(std::log(sigma));
    // Strip this peak (as seen in the smoothed data) before looking for the next.
    const double ss = std::sqrt(std::max(sig_s2, sig2));
    for (int i = 0; i < n; ++i) {
      const double u = (xn[i] - mu) / ss;
      r[i] -= a * std::exp(-0.5 * u * u);
    }
  }
  return theta;
}

}  // namespace tumbler::core::peak_fit_detail
