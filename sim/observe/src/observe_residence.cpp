// Residence times of the tracers (paper appendix A, Table II).
//
// Each tracer's sampled history is split into stays (StayTracker) by the method of
// ResidenceOptions (observe_options.h):
//   wall (default, the paper's tracer method): a sample belongs to a stay when the tracer is seen
//     at the wall: its centre within wall_band x its own diameter of the wall (from the inner
//     surface of a rough wall's monolayer, as for the passes), which is what the wall camera
//     shows (render/ visible_depth, 0.75 d). A stay so includes the slow ends of the flowing
//     layer where it runs along the wall, which is why tau/T exceeds the geometric 1/2 at
//     f = 50 % (Table II: 0.586 at 30 rpm);
//   solid-body: in the bed (|v - omega x r| within the tolerance, or deep below the free
//     surface), no wall condition: stays end where the tracer leaves solid-body rotation, below
//     the surface, so tau/T comes out below 1/2.
// Per cycle of each tracer, one row (the tracers pooled, each row with its particle `id`):
// tau_over_T = (stay length) / T, tau_fl_over_T = (the gap to the next stay) / T, cycle_over_T =
// their sum (stay start to stay start: it does not depend on where a stay is cut), z at the
// stay's entry and its start time. Stay boundaries sit midway between
// samples, so each time carries an error of at most one sampling interval (T/200 by default).
#include <cmath>
#include <cstdint>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "observe_internal.h"
#include "tumbler/core/error.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim {

bool ResidenceOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(tolerance > 0)) return fail(fmt::format("residence tolerance: expected > 0 (omega R), got {}", tolerance));
  if (!(bed_depth > 0)) return fail(fmt::format("residence bed depth: expected > 0 (R), got {}", bed_depth));
  if (!(interval >= 0) || !(coarsest >= 0)) return fail("residence interval/coarsest: expected >= 0 T");
  if (!(min_stay >= 0) || !(min_gap >= 0)) return fail("residence min_stay/min_gap: expected >= 0 T");
  if (!(wall_band > 0))
    return fail(fmt::format("residence wall band: expected > 0 tracer diameters, got {}", wall_band));
  if (!(coarsest >= interval)) return fail("residence coarsest: expected >= interval (T)");
  return true;
}

namespace {

class ResidenceObserver final : public Observer {
 public:
  ResidenceObserver(const ObserverContext& ctx, const ResidenceOptions& o)
      : ctx_(ctx),
        o_(o),
        bed_(ctx, o.tolerance * std::abs(ctx.omega) * Tumbler(ctx.tumbler).max_radius(),
             o.bed_depth * Tumbler(ctx.tumbler).max_radius(), o.tolerance_radius == ToleranceRadius::kLocal) {
    const double T = ctx.period();
    StayOptions so;
    so.tolerance = o.tolerance * std::abs(ctx.omega) * Tumbler(ctx.tumbler).max_radius();
    so.min_stay = o.min_stay * T;
    so.min_gap = o.min_gap * T;
    tracks_.assign(ctx.tracer_ids.size(), StayTracker(so));
    tracer_d_.assign(ctx.tracer_ids.size(), 0.0);
  }
  std::string name() const override { return "residence"; }
  Sampling sampling() const override { return {o_.interval * ctx_.period(), o_.coarsest * ctx_.period()}; }

  void Observe(const ObservedFrame& of) override {
    const FrameView& f = of.frame;
    const std::size_t n = f.position.size() / 3;
    for (int id : ctx_.tracer_ids)
      if (id < 0 || static_cast<std::size_t>(id) >= n)
        throw InputError(fmt::format("residence: tracer id {} not in a frame of {} particles", id, n));
    if (frames_ == 0) {
      for (std::size_t k = 0; k < ctx_.tracer_ids.size(); ++k) {
        const std::size_t id = static_cast<std::size_t>(ctx_.tracer_ids[k]);
        tracer_d_[k] = f.diameter.size() == n ? f.diameter[id] : ctx_.particle_diameter;
      }
      wall_offset_ = observe_detail::RoughWallOffset(f, ctx_);
    }
    bed_.Frame(f, of.time);
    ++frames_;
    for (std::size_t k = 0; k < ctx_.tracer_ids.size(); ++k) {
      const std::size_t id = static_cast<std::size_t>(ctx_.tracer_ids[k]);
      if (!bed_.Known(id)) continue;
      const double x = f.position[3 * id], y = f.position[3 * id + 1], z = f.position[3 * id + 2];
      const bool in = o_.method == ResidenceMethod::kWall
                          ? WallDistance(ctx_.tumbler, x, y, z) - wall_offset_ <= o_.wall_band * tracer_d_[k]
                          : bed_.InBed(id, x, y, z);
      tracks_[k].Add(of.time, in, z, true);
    }
  }

  Observations Finish() override {
    const double T = ctx_.period();
    std::vector<double> tau, tau_fl, cyc, z, tb;
    std::vector<std::int64_t> ids;
    for (std::size_t k = 0; k < tracks_.size(); ++k) {
      tracks_[k].Finish();
      const std::vector<Stay>& s = tracks_[k].stays();
      for (std::size_t j = 0; j + 1 < s.size(); ++j) {
        tau.push_back((s[j].t_end - s[j].t_begin) / T);
        tau_fl.push_back((s[j + 1].t_begin - s[j].t_end) / T);
        cyc.push_back((s[j + 1].t_begin - s[j].t_begin) / T);
        z.push_back(s[j].z_entry);
        tb.push_back(s[j].t_begin);
        ids.push_back(ctx_.tracer_ids[k]);
      }
    }
    Observations out;
    ObservationTable t;
    t.name = tables::kResidence;
    t.AddReal("tau_over_T", "1", tau);
    t.AddReal("tau_fl_over_T", "1", tau_fl);
    t.AddReal("z", "m", z);
    t.AddReal("t_begin", "s", tb);
    t.AddReal("cycle_over_T", "1", cyc);
    t.AddInteger("id", "1", ids);
    t.attributes["source"] = "simulation observer: tracer residence times (sim/observer.h)";
    t.attributes["method"] = ToString(o_.method);
    t.attributes["tracer_ids"] = fmt::format("{}", fmt::join(ctx_.tracer_ids, ","));
    t.attributes["tracer_diameter"] = fmt::format("{:.17g}", tracer_d_.empty() ? 0.0 : tracer_d_.front());
    t.attributes["wall_band"] = fmt::format("{:.17g}", o_.wall_band * (tracer_d_.empty() ? 0.0 : tracer_d_.front()));
    t.attributes["wall_offset"] = fmt::format("{:.17g}", wall_offset_);
    t.attributes["solid_body_tolerance"] =
        fmt::format("{:.17g}", o_.tolerance * std::abs(ctx_.omega) * Tumbler(ctx_.tumbler).max_radius());
    t.attributes["solid_body_tolerance_radius"] = ToString(o_.tolerance_radius);
    t.attributes["period"] = fmt::format("{:.17g}", T);
    t.attributes["frames"] = fmt::format("{}", frames_);
    out.tables.push_back(std::move(t));
    double mean = 0, mean_fl = 0;
    for (std::size_t k = 0; k < tau.size(); ++k) {
      mean += tau[k] / tau.size();
      mean_fl += tau_fl[k] / tau.size();
    }
    out.notes.push_back(
        fmt::format("residence ({}): {} cycles of {} tracer(s), mean tau/T {:.3f}, tau_fl/T {:.3f}, "
                    "cycle {:.3f} T",
                    ToString(o_.method), tau.size(), tracks_.size(), mean, mean_fl, mean + mean_fl));
    return out;
  }

 private:
  ObserverContext ctx_;
  ResidenceOptions o_;
  observe_detail::BedClassifier bed_;
  std::vector<StayTracker> tracks_;  // one per tracer, in ctx_.tracer_ids order
  std::int64_t frames_ = 0;
  double wall_offset_ = 0.0;      // m (rough wall: the monolayer's inner surface)
  std::vector<double> tracer_d_;  // m, per tracer
};

}  // namespace

std::unique_ptr<Observer> MakeResidenceObserver(const ObserverContext& ctx, const ResidenceOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (ctx.tracer_ids.empty()) throw InputError("residence: the run has no tracer (give [particles] tracer_diameter)");
  return std::make_unique<ResidenceObserver>(ctx, options);
}

}  // namespace tumbler::sim
