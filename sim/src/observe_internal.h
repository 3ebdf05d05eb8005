#pragma once
// Shared by the observers (not public): is a particle in solid-body rotation?
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "tumbler/core/store.h"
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

// An owning copy of an observed frame (for observers that measure a frame later).
struct FrameCopy {
  double time = -std::numeric_limits<double>::infinity();
  std::int64_t step = 0;
  std::vector<double> x, v, d;
  std::vector<std::int32_t> species;
  bool valid() const { return std::isfinite(time); }
  void Set(const ObservedFrame& f) {
    time = f.time;
    step = f.step;
    x.assign(f.frame.position.begin(), f.frame.position.end());
    v.assign(f.frame.velocity.begin(), f.frame.velocity.end());
    d.assign(f.frame.diameter.begin(), f.frame.diameter.end());
    species.assign(f.frame.species.begin(), f.frame.species.end());
  }
  FrameView view() const {
    FrameView fv;
    fv.step = step;
    fv.time = time;
    fv.position = x;
    fv.velocity = v;
    fv.diameter = d;
    fv.species = species;
    return fv;
  }
};

}  // namespace tumbler::sim::observe_detail
