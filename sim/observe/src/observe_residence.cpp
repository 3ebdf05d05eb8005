// Residence times of the tracer (paper appendix A, Table II).
//
// The tracer's sampled history is split into stays (StayTracker) by the method of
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
// Per cycle, one row: tau_over_T = (stay length) / T, tau_fl_over_T = (the gap to the next stay)
// / T, cycle_over_T = their sum (stay start to stay start: it does not depend on where a stay
// is cut), z at the stay's entry and its start time. Stay boundaries sit midway between
// samples, so each time carries an error of at most one sampling interval (T/200 by default).
#include <cmath>

#include <fmt/format.h>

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
    track_ = StayTracker(so);
  }
  std::string name() const override { return "residence"; }
  Sampling sampling() const override { return {o_.interval * ctx_.period(), o_.coarsest * ctx_.period()}; }

  void Observe(const ObservedFrame& of) override {
    const FrameView& f = of.frame;
    const std::size_t n = f.position.size() / 3;
    const std::size_t id = static_cast<std::size_t>(ctx_.tracer_id);
    if (ctx_.tracer_id < 0 || id >= n)
      throw InputError(fmt::format("residence: tracer id {} not in a frame of {} particles", ctx_.tracer_id, n));
    if (frames_ == 0) {
      wall_offset_ = observe_detail::RoughWallOffset(f, ctx_);
      tracer_d_ = f.diameter.size() == n ? f.diameter[id] : ctx_.particle_diameter;
    }
    bed_.Frame(f, of.time);
    ++frames_;
    if (!bed_.Known(id)) return;
    const double x = f.position[3 * id], y = f.position[3 * id + 1], z = f.position[3 * id + 2];
    const bool in = o_.method == ResidenceMethod::kWall
                        ? WallDistance(ctx_.tumbler, x, y, z) - wall_offset_ <= o_.wall_band * tracer_d_
                        : bed_.InBed(id, x, y, z);
    track_.Add(of.time, in, z, true);
  }

  Observations Finish() override {
    track_.Finish();
    const double T = ctx_.period();
    std::vector<double> tau, tau_fl, cyc, z, tb;
    const std::vector<Stay>& s = track_.stays();
    for (std::size_t k = 0; k + 1 < s.size(); ++k) {
      tau.push_back((s[k].t_end - s[k].t_begin) / T);
      tau_fl.push_back((s[k + 1].t_begin - s[k].t_end) / T);
      cyc.push_back((s[k + 1].t_begin - s[k].t_begin) / T);
      z.push_back(s[k].z_entry);
      tb.push_back(s[k].t_begin);
    }
    Observations out;
    ObservationTable t;
    t.name = tables::kResidence;
    t.AddReal("tau_over_T", "1", tau);
    t.AddReal("tau_fl_over_T", "1", tau_fl);
    t.AddReal("z", "m", z);
    t.AddReal("t_begin", "s", tb);
    t.AddReal("cycle_over_T", "1", cyc);
    t.attributes["source"] = "simulation observer: tracer residence times (sim/observer.h)";
    t.attributes["method"] = ToString(o_.method);
    t.attributes["tracer_id"] = fmt::format("{}", ctx_.tracer_id);
    t.attributes["tracer_diameter"] = fmt::format("{:.17g}", tracer_d_);
    t.attributes["wall_band"] = fmt::format("{:.17g}", o_.wall_band * tracer_d_);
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
        fmt::format("residence ({}): {} cycles of the tracer, mean tau/T {:.3f}, tau_fl/T {:.3f}, "
                    "cycle {:.3f} T",
                    ToString(o_.method), tau.size(), mean, mean_fl, mean + mean_fl));
    return out;
  }

 private:
  ObserverContext ctx_;
  ResidenceOptions o_;
  observe_detail::BedClassifier bed_;
  StayTracker track_;
  std::int64_t frames_ = 0;
  double wall_offset_ = 0.0;  // m (rough wall: the monolayer's inner surface)
  double tracer_d_ = 0.0;     // m
};

}  // namespace

std::unique_ptr<Observer> MakeResidenceObserver(const ObserverContext& ctx, const ResidenceOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (ctx.tracer_id < 0) throw InputError("residence: the run has no tracer (give [particles] tracer_diameter)");
  return std::make_unique<ResidenceObserver>(ctx, options);
}

}  // namespace tumbler::sim
