#include "tumbler/sim/state_guard.h"

#include <cmath>

#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler::sim {

void StateGuard::Check(const State& s, const std::string& where, const std::string& outcome) {
  const double dt = dt_;
  double max_speed = 0.0;
  int fastest = -1;
  for (int i = 0; i < s.n_moving; ++i) {
    const double* x = &s.x[3 * static_cast<std::size_t>(i)];
    const double* v = &s.v[3 * static_cast<std::size_t>(i)];
    const double* w = &s.omega[3 * static_cast<std::size_t>(i)];
    const double speed = std::hypot(v[0], v[1], v[2]);  // no overflow below DBL_MAX
    const bool finite = std::isfinite(x[0] + x[1] + x[2]) && std::isfinite(speed) && std::isfinite(w[0] + w[1] + w[2]);
    const double d = 2.0 * s.radius[i];
    if (finite && speed * dt <= d) {
      if (speed > max_speed) {
        max_speed = speed;
        fastest = s.id[i];
      }
      continue;
    }
    // The first failing particle (slot order; reported by id).
    const int id = s.id[i];
    std::string what;
    if (!std::isfinite(x[0] + x[1] + x[2]))
      what = fmt::format("position is [{:g}, {:g}, {:g}] m", x[0], x[1], x[2]);
    else if (!std::isfinite(speed))
      what = fmt::format("velocity is [{:g}, {:g}, {:g}] m/s", v[0], v[1], v[2]);
    else if (!finite)
      what = fmt::format("angular velocity is [{:g}, {:g}, {:g}] rad/s", w[0], w[1], w[2]);
    else
      what = fmt::format(
          "speed {:.3g} m/s moves it {:.3g} diameters in one step of {:.3g} s (at most 1 can be "
          "integrated)",
          speed, speed * dt / d, dt);
    const double g = std::hypot(gravity_.x(), gravity_.y(), gravity_.z());
    std::string cause;
    if (!std::isfinite(g) || g * dt * dt > 0.5 * d)
      cause = fmt::format("gravity |g| = {:.3g} m/s^2 alone moves a bead more than its radius per step", g);
    else if (last_step_ >= 0 && last_max_speed_ * dt > 0.5 * d)
      cause = fmt::format("velocity: particle {} had {:.3g} m/s at step {} (too fast for dt = {:.3g} s)", last_fastest_,
                          last_max_speed_, last_step_, dt);
    else if (finite)
      cause = "velocity: a huge velocity, or dt far too large";
    else if (s.warnings.max_overlap_fraction > 0.5)
      cause =
          fmt::format("overlap: particles interpenetrated by up to {:.3g} diameters", s.warnings.max_overlap_fraction);
    else
      cause = "force: a contact force overflowed (check the scene's material numbers and dt)";
    const std::string since =
        last_step_ >= 0 && last_step_ < s.step ? fmt::format(" (all finite at step {})", last_step_) : "";
    throw InputError(fmt::format("{}: step {}{}: particle {}: {}; cause: {}; the run stopped{}", where, s.step, since,
                                 id, what, cause, outcome));
  }
  last_step_ = s.step;
  last_max_speed_ = max_speed;
  last_fastest_ = fastest;
}

}  // namespace tumbler::sim
