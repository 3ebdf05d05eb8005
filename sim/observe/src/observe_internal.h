#pragma once
// Shared by the observers (not public): is a particle in solid-body rotation?
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "tumbler/core/store.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/free_surface.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim::observe_detail {

// Deviation of each particle's motion from solid-body rotation about +z at omega, m/s:
// |v - omega x r| from the frame's velocities, or, when the frame has none, from the
// displacement since the previous frame: |x - Rot(omega dt) x_prev| / dt (NaN on the first
// frame). Keep one per observer; call once per observed frame.
class SolidBodyDeviation {
 public:
  explicit SolidBodyDeviation(double omega) : omega_(omega) {}
  const std::vector<double>& operator()(const FrameView& f, double time) {
    const std::size_t n = f.position.size() / 3;
    dev_.assign(n, std::nan(""));
    if (f.velocity.size() == 3 * n) {
      for (std::size_t i = 0; i < n; ++i) {
        const double x = f.position[3 * i], y = f.position[3 * i + 1];
        const double ex = f.velocity[3 * i] + omega_ * y, ey = f.velocity[3 * i + 1] - omega_ * x;
        const double ez = f.velocity[3 * i + 2];
        dev_[i] = std::sqrt(ex * ex + ey * ey + ez * ez);
      }
    } else if (prev_.size() == 3 * n && time > prev_t_) {
      const double dt = time - prev_t_, c = std::cos(omega_ * dt), s = std::sin(omega_ * dt);
      for (std::size_t i = 0; i < n; ++i) {
        const double px = prev_[3 * i], py = prev_[3 * i + 1];
        const double ex = f.position[3 * i] - (c * px - s * py), ey = f.position[3 * i + 1] - (s * px + c * py);
        const double ez = f.position[3 * i + 2] - prev_[3 * i + 2];
        dev_[i] = std::sqrt(ex * ex + ey * ey + ez * ez) / dt;
      }
    }
    if (f.velocity.size() != 3 * n) {
      prev_.assign(f.position.begin(), f.position.end());
      prev_t_ = time;
    }
    return dev_;
  }

 private:
  double omega_;
  std::vector<double> dev_, prev_;
  double prev_t_ = 0.0;
};

// Is each particle in the fixed bed? In the bed = moving as a solid body (deviation <= tol,
// m/s, optionally scaled by r(z) / R_max) OR deeper than `depth` (m) below the frame's free surface (FitFreeSurface;
// the horizontal plane at the geometry's level when the fit has fewer than 10 columns). The depth rule keeps the
// collisional noise of beads deep in the bed (a tenth of the wall beads' samples deviate by more than 0.25 omega R in a
// 4 cm sphere) from splitting their stays; the stays' ends near the surface are still set by the velocity.
class BedClassifier {
 public:
  // tol: the tolerance at R_max, m/s; local: scale it by r(z) / R_max at the bead's z (the
  // slice radius, ToleranceRadius::kLocal).
  BedClassifier(const ObserverContext& ctx, double tol, double depth, bool local = false)
      : dev_(ctx.omega), tol_(tol), depth_(depth), local_(local), tumbler_(ctx.tumbler) {
    fo_.tumbler = ctx.tumbler;
    fo_.particle_diameter = ctx.particle_diameter;
    fo_.level = ctx.level;
  }
  // Call once per observed (full) frame.
  void Frame(const FrameView& f, double time) {
    dev = &dev_(f, time);
    const FreeSurfaceFit fit = FitFreeSurface(f, fo_);
    if (fit.ok && fit.columns >= 10) {
      a_ = fit.height;
      b_ = fit.slope_x;
      c_ = fit.slope_z;
    } else {
      a_ = fo_.level - 0.5 * fo_.particle_diameter;  // centres half a bead below the surface
      b_ = c_ = 0.0;
    }
    norm_ = std::sqrt(1.0 + b_ * b_ + c_ * c_);
  }
  // NaN deviation (first frame without velocities): unknown -> false.
  bool InBed(std::size_t i, double x, double y, double z) const {
    const double d = (*dev)[i];
    if (std::isnan(d)) return false;
    if (d <= (local_ ? tol_ * tumbler_.Radius(z) / tumbler_.max_radius() : tol_)) return true;
    return (a_ + b_ * x + c_ * z - y) / norm_ > depth_;
  }
  bool Known(std::size_t i) const { return !std::isnan((*dev)[i]); }
  const std::vector<double>* dev = nullptr;

 private:
  SolidBodyDeviation dev_;
  double tol_, depth_;
  bool local_;
  Tumbler tumbler_;
  FreeSurfaceFitOptions fo_;
  double a_ = 0, b_ = 0, c_ = 0, norm_ = 1;
};

// The distance of the wall the beads touch from the geometric wall, m: for a rough wall (fixed
// beads, species kSpeciesWall, whose centres sit ON the geometric wall) the median over the
// fixed beads of (wall distance + radius), the inner surface of the monolayer; 0 for a smooth
// wall (no fixed beads) or a frame without species.
inline double RoughWallOffset(const FrameView& f, const ObserverContext& ctx) {
  const std::size_t n = f.position.size() / 3;
  if (f.species.size() != n) return 0.0;
  std::vector<double> inner;
  for (std::size_t i = 0; i < n; ++i) {
    if (f.species[i] != kSpeciesWall) continue;
    const double r = f.diameter.size() == n ? 0.5 * f.diameter[i] : 0.5 * ctx.particle_diameter;
    inner.push_back(WallDistance(ctx.tumbler, f.position[3 * i], f.position[3 * i + 1], f.position[3 * i + 2]) + r);
  }
  if (inner.empty()) return 0.0;
  std::nth_element(inner.begin(), inner.begin() + inner.size() / 2, inner.end());
  return std::max(0.0, inner[inner.size() / 2]);
}

// An owning copy of an observed frame (for observers that measure a frame later): a core
// Frame, whose view() the measurement modules take.
struct FrameCopy {
  double time = -std::numeric_limits<double>::infinity();  // s; -inf until Set
  Frame frame;
  bool valid() const { return std::isfinite(time); }
  void Set(const ObservedFrame& f) {
    time = frame.time = f.time;
    frame.step = f.step;
    frame.position.assign(f.frame.position.begin(), f.frame.position.end());
    frame.velocity.assign(f.frame.velocity.begin(), f.frame.velocity.end());
    frame.diameter.assign(f.frame.diameter.begin(), f.frame.diameter.end());
    frame.species.assign(f.frame.species.begin(), f.frame.species.end());
  }
  FrameView view() const { return frame.view(); }
};

}  // namespace tumbler::sim::observe_detail
