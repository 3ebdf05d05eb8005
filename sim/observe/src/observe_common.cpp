// The observer framework (observer.h): context, request, factory, the stay tracker shared by
// passes and residence, the wall distance, and ObserveStore (stored frames -> observers).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim {

double ObserverContext::period() const {
  return omega != 0.0 ? 2.0 * std::numbers::pi / std::abs(omega) : std::numeric_limits<double>::infinity();
}

ObserverContext ObserverContext::FromKeys(const TumblerKeys& keys, double dt, std::vector<int> tracer_ids) {
  if (!(keys.fill > 0 && keys.fill < 1))
    throw InputError(fmt::format("/meta tumbler.fill: expected the fill fraction in (0, 1), got {}", keys.fill));
  if (!(keys.rpm != 0.0) || !std::isfinite(keys.rpm))
    throw InputError(fmt::format("/meta tumbler.rpm: expected a nonzero rotation rate (rev/min), got {}", keys.rpm));
  if (!(keys.particle_diameter > 0))
    throw InputError(
        fmt::format("/meta particles.diameter: expected the bead diameter > 0 m, got {}", keys.particle_diameter));
  ObserverContext c;
  c.tumbler = keys.tumbler;
  c.fill = keys.fill;
  c.omega = keys.rpm * 2.0 * std::numbers::pi / 60.0;
  c.particle_diameter = keys.particle_diameter;
  c.level = FreeSurfaceLevel(Tumbler(keys.tumbler), keys.fill);
  c.tracer_ids = std::move(tracer_ids);
  c.dt = dt;
  return c;
}

bool ObserverContext::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  std::string w;
  if (!tumbler.IsValid(&w)) return fail("tumbler: " + w);
  if (!(fill > 0 && fill < 1)) return fail(fmt::format("fill: expected in (0, 1), got {}", fill));
  if (!(omega != 0.0) || !std::isfinite(omega)) return fail("omega: expected a nonzero rotation rate, rad/s");
  if (!(particle_diameter > 0)) return fail("particle diameter: expected > 0 m");
  if (!std::isfinite(level)) return fail("level: expected a finite height, m");
  if (!(dt >= 0)) return fail("dt: expected >= 0 s");
  return true;
}

ObserverRequest ObserverRequest::FromScene(const ObserveSpec& spec, const ObserverContext& ctx) {
  ObserverRequest r;
  r.spec = spec;
  r.residence = spec.residence && !ctx.tracer_ids.empty();
  r.free_surface = spec.repose;
  return r;
}

std::vector<std::string> ObserverRequest::Names() const {
  std::vector<std::string> n;
  if (spec.passes) n.push_back("passes");
  if (residence) n.push_back("residence");
  if (free_surface) n.push_back("free_surface");
  if (spec.field) n.push_back("field");
  if (!spec.band_rotations.empty()) n.push_back("band");
  if (!spec.sections.empty()) n.push_back("sections");
  return n;
}

std::vector<std::unique_ptr<Observer>> MakeObservers(const ObserverRequest& request, const ObserverContext& ctx,
                                                     std::vector<std::string>* unavailable) {
  std::vector<std::unique_ptr<Observer>> out;
  if (!request.any()) return out;
  std::string why;
  if (!ctx.IsValid(&why)) throw InputError("observers: " + why);
  if (request.spec.passes) out.push_back(MakePassesObserver(ctx, request.spec.passes_options));
  if (request.residence) {
    out.push_back(MakeResidenceObserver(ctx, request.spec.residence_options));
  }
  if (request.free_surface) out.push_back(MakeFreeSurfaceObserver(ctx));
  if (request.spec.field) out.push_back(MakeFieldObserver(ctx, *request.spec.field));
  if (!request.spec.band_rotations.empty()) out.push_back(MakeBandObserver(ctx, request.spec.band_rotations));
  if (!request.spec.sections.empty()) out.push_back(MakeSectionsObserver(ctx, request.spec.sections));
  if (unavailable) unavailable->clear();
  return out;
}

// ---- option names (observe_options.h) -------------------------------------------------------

const char* ToString(ToleranceRadius r) { return r == ToleranceRadius::kMax ? "max" : "local"; }
const char* ToString(StayZ z) { return z == StayZ::kEntry ? "entry" : z == StayZ::kMean ? "mean" : "exit"; }
const char* ToString(WallRule w) { return w == WallRule::kBoth ? "both" : "after"; }
const char* ToString(ResidenceMethod m) { return m == ResidenceMethod::kWall ? "wall" : "solid-body"; }

// ---- StayTracker --------------------------------------------------------------------------

void StayTracker::Add(double t, bool in_bed, double z, bool at_wall) {
  if (in_bed) {
    if (!open_) {
      if (have_prev_ && !prev_in_bed_) {  // a stay whose start we saw (the sample before it flowed)
        open_ = true;
        cur_ = Stay{};
        cur_.t_begin = 0.5 * (prev_t_ + t);
        cur_.z_entry = z;
        cur_.at_wall = at_wall;
        cur_.wall_entry = at_wall;
        after_last_bed_t_ = -1.0;
        z_sum_ = 0.0;
      }
    } else if (after_last_bed_t_ >= 0.0) {
      // Back in the bed after a flowing gap: bridge it if short, else close and reopen.
      const double gap = 0.5 * (prev_t_ + t) - 0.5 * (last_bed_t_ + after_last_bed_t_);
      if (gap < o_.min_gap) {
        after_last_bed_t_ = -1.0;
        cur_.at_wall = cur_.at_wall && at_wall;
      } else {
        Close();
        open_ = true;
        cur_ = Stay{};
        cur_.t_begin = 0.5 * (prev_t_ + t);
        cur_.z_entry = z;
        cur_.at_wall = at_wall;
        cur_.wall_entry = at_wall;
        z_sum_ = 0.0;
      }
    } else {
      cur_.at_wall = cur_.at_wall && at_wall;
    }
    if (open_) {
      last_bed_t_ = t;
      ++cur_.samples;
      if (at_wall) ++cur_.wall_samples;
      z_sum_ += z;
      cur_.z_exit = z;
    }
  } else if (open_ && after_last_bed_t_ < 0.0) {
    after_last_bed_t_ = t;
  }
  prev_t_ = t;
  prev_in_bed_ = in_bed;
  have_prev_ = true;
}

void StayTracker::Close() {
  if (!open_ || after_last_bed_t_ < 0.0) return;
  cur_.t_end = 0.5 * (last_bed_t_ + after_last_bed_t_);
  cur_.z_mean = cur_.samples > 0 ? z_sum_ / cur_.samples : cur_.z_entry;
  if (cur_.t_end - cur_.t_begin >= o_.min_stay) stays_.push_back(cur_);
  open_ = false;
  after_last_bed_t_ = -1.0;
}

void StayTracker::Finish() {
  // A stay that ended (flowing samples after it, longer than min_gap) completes; one still
  // open at the end is dropped.
  if (open_ && after_last_bed_t_ >= 0.0) {
    const double gap = prev_t_ - 0.5 * (last_bed_t_ + after_last_bed_t_);
    if (gap >= o_.min_gap) Close();
  }
  open_ = false;
}

// ---- wall distance -------------------------------------------------------------------------

double WallDistance(const TumblerGeometry& t, double x, double y, double z) {
  const double rho = std::hypot(x, y);
  switch (t.shape) {
    case TumblerShape::kSphere:
      return 0.5 * t.diameter - std::sqrt(rho * rho + z * z);
    case TumblerShape::kCylinder:
      return std::min(0.5 * t.diameter - rho, 0.5 * t.width - std::abs(z));
    case TumblerShape::kDoubleCone: {
      const double W = 0.5 * t.width;
      const double slope = (t.equator_diameter - t.pole_diameter) / t.width;  // dr/d|z|
      const double r = 0.5 * t.equator_diameter - slope * std::abs(z);
      const double lateral = (r - rho) / std::sqrt(1.0 + slope * slope);
      return std::min(lateral, W - std::abs(z));
    }
  }
  return 0.0;
}

// ---- ObserveStore ----------------------------------------------------------------------------

ObserveRunSummary ObserveStore(const StoreReader& reader, std::vector<std::unique_ptr<Observer>>& observers,
                               const ObserveRunOptions& options) {
  using Clock = std::chrono::steady_clock;
  ObserveRunSummary s;
  const std::size_t k = observers.size();
  s.frames_used.assign(k, 0);
  std::vector<double> last(k, -std::numeric_limits<double>::infinity());
  std::vector<double> max_gap(k, 0.0);
  const std::vector<double> times = reader.times();
  const std::vector<std::int64_t> steps = reader.steps();
  std::size_t bad_frames = 0, first_bad = 0, first_bad_count = 0;  // frames with non-finite positions
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (times[i] < options.skip_before) continue;
    std::vector<std::size_t> due;
    const bool final_frame = i + 1 == times.size();
    for (std::size_t j = 0; j < k; ++j) {
      if (final_frame || times[i] >= last[j] + observers[j]->sampling().interval - 1e-9) due.push_back(j);
    }
    if (due.empty()) continue;
    const Frame f = reader.ReadFrame(i);
    if (const std::size_t bad = NonFiniteParticles(f); bad > 0) {
      if (bad_frames++ == 0) first_bad = i, first_bad_count = bad;
    }
    const auto t0 = Clock::now();
    ObservedFrame of;
    of.time = times[i];
    of.step = steps[i];
    of.frame = f.view();
    for (std::size_t j : due) {
      if (std::isfinite(last[j])) max_gap[j] = std::max(max_gap[j], times[i] - last[j]);
      observers[j]->Observe(of);
      last[j] = times[i];
      ++s.frames_used[j];
    }
    s.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  if (bad_frames > 0)
    s.warnings.push_back(
        fmt::format("{}: {} observed frame(s) hold particles with a non-finite position (first: "
                    "frame {} at t = {:.4g} s, {} particles); the observers left them out",
                    reader.path().string(), bad_frames, first_bad, times[first_bad], first_bad_count));
  const auto t0 = Clock::now();
  for (std::size_t j = 0; j < k; ++j) {
    const Sampling sm = observers[j]->sampling();
    s.names.push_back(observers[j]->name());
    if (sm.coarsest > 0 && max_gap[j] > sm.coarsest * (1 + 1e-6))
      s.warnings.push_back(
          fmt::format("{}: snapshots up to {:.4g} s apart, coarser than the {:.4g} s it needs "
                      "(it wants {:.4g} s; rerun with a finer [output] snapshot_interval)",
                      observers[j]->name(), max_gap[j], sm.coarsest, sm.interval));
    if (s.frames_used[j] == 0) s.warnings.push_back(fmt::format("{}: no frame to observe", observers[j]->name()));
    s.outputs.push_back(observers[j]->Finish());
  }
  s.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  return s;
}

}  // namespace tumbler::sim
