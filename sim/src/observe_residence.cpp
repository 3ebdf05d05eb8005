// Residence times of the tracer (paper appendix A, Table II; issue 8 item 3).
//
// The tracer's sampled history is split into fixed-bed stays (solid-body rotation or deep in
// the bed, as for the passes; no wall condition: the paper's 3 mm tracer rides at the wall anyway). Per cycle, one
// row: tau_over_T = (stay length) / T and tau_fl_over_T = (the flowing gap to the next stay) / T,
// plus z at the stay's entry and its start time. Stay boundaries sit midway between samples,
// so each time carries an error of at most one sampling interval (T/200 by default).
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
  return true;
}

namespace {

class ResidenceObserver final : public Observer {
 public:
  ResidenceObserver(const ObserverContext& ctx, const ResidenceOptions& o)
      : ctx_(ctx),
        o_(o),
        bed_(ctx, o.tolerance * std::abs(ctx.omega) * Tumbler(ctx.tumbler).max_radius(),
             o.bed_depth * Tumbler(ctx.tumbler).max_radius()) {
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
    bed_.Frame(f, of.time);
    if (!bed_.Known(id)) return;
    track_.Add(of.time, bed_.InBed(id, f.position[3 * id], f.position[3 * id + 1], f.position[3 * id + 2]),
               f.position[3 * id + 2], true);
    ++frames_;
  }

  Observations Finish() override {
    track_.Finish();
    const double T = ctx_.period();
    std::vector<double> tau, tau_fl, z, tb;
    const std::vector<Stay>& s = track_.stays();
    for (std::size_t k = 0; k + 1 < s.size(); ++k) {
      tau.push_back((s[k].t_end - s[k].t_begin) / T);
      tau_fl.push_back((s[k + 1].t_begin - s[k].t_end) / T);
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
    t.attributes["source"] = "simulation observer: tracer residence times (sim/observer.h)";
    t.attributes["tracer_id"] = fmt::format("{}", ctx_.tracer_id);
    t.attributes["period"] = fmt::format("{:.17g}", T);
    t.attributes["frames"] = fmt::format("{}", frames_);
    out.tables.push_back(std::move(t));
    double mean = 0, mean_fl = 0;
    for (std::size_t k = 0; k < tau.size(); ++k) {
      mean += tau[k] / tau.size();
      mean_fl += tau_fl[k] / tau.size();
    }
    out.notes.push_back(fmt::format("residence: {} cycles of the tracer, mean tau/T {:.3f}, tau_fl/T {:.3f}",
                                    tau.size(), mean, mean_fl));
    return out;
  }

 private:
  ObserverContext ctx_;
  ResidenceOptions o_;
  observe_detail::BedClassifier bed_;
  StayTracker track_;
  std::int64_t frames_ = 0;
};

}  // namespace

std::unique_ptr<Observer> MakeResidenceObserver(const ObserverContext& ctx, const ResidenceOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (ctx.tracer_id < 0) throw InputError("residence: the run has no tracer (give [particles] tracer_diameter)");
  return std::make_unique<ResidenceObserver>(ctx, options);
}

}  // namespace tumbler::sim
