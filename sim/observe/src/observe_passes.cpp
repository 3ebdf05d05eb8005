// Passes at the wall (paper Sec. IV B).
//
// Every bead's sampled history is split into fixed-bed stays (solid-body rotation: the bead
// moves with |v - omega x r| <= tolerance * |omega| R, R = R_max or the local slice radius r(z)
// per tolerance_radius, or lies deeper than bed_depth * R_max below the frame's fitted free
// surface; StayTracker, observe_internal.h BedClassifier; stays shorter than min_stay are not
// stays). A stay is "at the wall" when the bead's centre stays within wall_band * d of the wall
// through all of it (the paper's surface particles: "centers remain within 1.5 mm (0.75 d) of
// the tumbler wall"). The wall is the surface the beads touch: for a rough wall (fixed beads,
// species kSpeciesWall, whose centres sit ON the geometric wall) the inner surface of that
// monolayer, i.e. the distance from the geometric wall minus the median (wall distance +
// radius) of the fixed beads (attribute wall_offset; 0 for a smooth wall). Measured from the
// geometric wall, no bead resting on the monolayer (centre >= ~0.7-0.8 d from it) would count,
// and a rough-wall run had no passes at all.
// Between two consecutive stays the bead passed once through the flowing layer; when the stay
// after the pass is at the wall (and, with wall = "both", the default, the stay before it too),
// one row: z = the first stay's z (at its entry by default; its mean or exit z per `z`),
// dz = the second stay's z (same rule) - z, n_passes = 1, t_first/t_second = the two stays'
// starts, id = the particle id, and cycles = (t_second - t_first) / tau with
// tau = T (tau/T(z1) + tau/T(z2)) / 2, the geometric stay (not the cycle tau + tau_fl: ~1.3 at
// 30 rpm), dz_stay = the first stay's exit z - its entry z (how far the bead slid along the axis
// while in the fixed bed; with the entry rule dz = dz_stay + the pass's own displacement from
// that exit to the next entry). Every choice is an option (observe_options.h) and an attribute
// of the table.
// Beside it, table `wall_residence`: per closed stay ENTERED at the wall (first bed sample in the
// band), tau_over_T (its length / T), tau_fl_over_T (the flowing gap to the next stay / T; NaN
// when none followed), z, t_begin, id, wall_fraction (its samples in the band): the residence times
// of every surface particle by the solid-body rule. (Selecting stays "within the band
// throughout", as for the passes, would prefer short stays.)
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "observe_internal.h"
#include "tumbler/core/error.h"
#include "tumbler/core/species.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim {

bool PassesOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(wall_band > 0)) return fail(fmt::format("passes wall band: expected > 0 d, got {}", wall_band));
  if (!(tolerance > 0)) return fail(fmt::format("passes tolerance: expected > 0 (omega R), got {}", tolerance));
  if (!(bed_depth > 0)) return fail(fmt::format("passes bed depth: expected > 0 (R), got {}", bed_depth));
  if (!(interval >= 0) || !(coarsest >= 0)) return fail("passes interval/coarsest: expected >= 0 T");
  if (!(min_stay >= 0) || !(min_gap >= 0)) return fail("passes min_stay/min_gap: expected >= 0 T");
  if (!(coarsest >= interval)) return fail("passes coarsest: expected >= interval (T)");
  return true;
}

namespace {

class PassesObserver final : public Observer {
 public:
  PassesObserver(const ObserverContext& ctx, const PassesOptions& o)
      : ctx_(ctx),
        o_(o),
        tumbler_(ctx.tumbler),
        bed_(ctx, o.tolerance * std::abs(ctx.omega) * tumbler_.max_radius(), o.bed_depth * tumbler_.max_radius(),
             o.tolerance_radius == ToleranceRadius::kLocal) {
    const double T = ctx.period();
    stay_.tolerance = o.tolerance * std::abs(ctx.omega) * tumbler_.max_radius();
    stay_.min_stay = o.min_stay * T;
    stay_.min_gap = o.min_gap * T;
  }
  std::string name() const override { return "passes"; }
  Sampling sampling() const override { return {o_.interval * ctx_.period(), o_.coarsest * ctx_.period()}; }

  void Observe(const ObservedFrame& of) override {
    const FrameView& f = of.frame;
    const std::size_t n = f.position.size() / 3;
    if (tracks_.empty()) {
      tracks_.assign(n, StayTracker(stay_));
      skip_.assign(n, 0);
      if (f.species.size() == n)
        for (std::size_t i = 0; i < n; ++i) skip_[i] = IsWallSpecies(f.species[i]) ? 1 : 0;
      wall_offset_ = observe_detail::RoughWallOffset(f, ctx_);
    }
    if (n != tracks_.size())
      throw InputError(
          fmt::format("passes: frame at t = {} s holds {} particles, the first held {}", of.time, n, tracks_.size()));
    bed_.Frame(f, of.time);
    const double band = o_.wall_band * ctx_.particle_diameter;
    for (std::size_t i = 0; i < n; ++i) {
      if (skip_[i] || !bed_.Known(i)) continue;
      const double x = f.position[3 * i], y = f.position[3 * i + 1], z = f.position[3 * i + 2];
      tracks_[i].Add(of.time, bed_.InBed(i, x, y, z), z, WallDistance(ctx_.tumbler, x, y, z) - wall_offset_ <= band);
    }
    ++frames_;
  }

  Observations Finish() override {
    Observations out;
    std::vector<double> z, dz, dz_stay, t1, t2, cyc;
    std::vector<std::int64_t> np, id;
    const double T = ctx_.period();
    std::int64_t stays = 0, wall_stays = 0;
    std::vector<double> wr_tau, wr_fl, wr_z, wr_t, wr_frac;
    std::vector<std::int64_t> wr_id;
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      tracks_[i].Finish();
      const std::vector<Stay>& s = tracks_[i].stays();
      stays += static_cast<std::int64_t>(s.size());
      for (std::size_t k = 0; k < s.size(); ++k) {
        if (s[k].at_wall) ++wall_stays;
        // residence of the surface particles at the wall (what the paper's tracer measures):
        // every closed stay that ENTERED at the wall (a choice independent of the stay's length;
        // "within the band throughout" prefers short stays), with the fraction of its samples in
        // the band; tau_fl = NaN when no stay follows
        if (s[k].wall_entry) {
          wr_tau.push_back((s[k].t_end - s[k].t_begin) / T);
          wr_fl.push_back(k + 1 < s.size() ? (s[k + 1].t_begin - s[k].t_end) / T : std::nan(""));
          wr_z.push_back(s[k].z_entry);
          wr_t.push_back(s[k].t_begin);
          wr_id.push_back(static_cast<std::int64_t>(i));
          wr_frac.push_back(s[k].samples > 0 ? static_cast<double>(s[k].wall_samples) / s[k].samples : 0.0);
        }
        if (k + 1 >= s.size() || !s[k + 1].at_wall) continue;
        if (o_.wall == WallRule::kBoth && !s[k].at_wall) continue;
        const double za = StayZOf(s[k]), zb = StayZOf(s[k + 1]);
        z.push_back(za);
        dz.push_back(zb - za);
        dz_stay.push_back(s[k].z_exit - s[k].z_entry);
        np.push_back(1);
        t1.push_back(s[k].t_begin);
        t2.push_back(s[k + 1].t_begin);
        id.push_back(static_cast<std::int64_t>(i));
        const double tau =
            0.5 * T * (TauOverT(tumbler_.Radius(za), ctx_.level) + TauOverT(tumbler_.Radius(zb), ctx_.level));
        cyc.push_back(tau > 0 ? (s[k + 1].t_begin - s[k].t_begin) / tau : std::nan(""));
      }
    }
    ObservationTable t;
    t.name = tables::kPasses;
    t.AddReal("z", "m", z);
    t.AddReal("dz", "m", dz);
    t.AddInteger("n_passes", "1", np);
    t.AddReal("t_first", "s", t1);
    t.AddReal("t_second", "s", t2);
    t.AddInteger("id", "1", id);
    t.AddReal("cycles", "1", cyc).nan_meaning =
        "no predicted fixed-bed time at these z (tau(z) = 0: the free surface does not cut the tumbler there)";
    t.AddReal("dz_stay", "m", dz_stay);  // after the schema `tumbler track` shares
    t.attributes["source"] = "simulation observer: passes at the wall (sim/observer.h)";
    t.attributes["wall_band"] = fmt::format("{:.17g}", o_.wall_band * ctx_.particle_diameter);
    t.attributes["wall_offset"] = fmt::format("{:.17g}", wall_offset_);
    t.attributes["solid_body_tolerance"] = fmt::format("{:.17g}", stay_.tolerance);
    t.attributes["solid_body_tolerance_radius"] = ToString(o_.tolerance_radius);
    t.attributes["bed_depth"] = fmt::format("{:.17g}", o_.bed_depth * tumbler_.max_radius());
    t.attributes["min_stay"] = fmt::format("{:.17g}", stay_.min_stay);
    t.attributes["min_gap"] = fmt::format("{:.17g}", stay_.min_gap);
    t.attributes["z_rule"] = ToString(o_.z);
    t.attributes["wall_rule"] = ToString(o_.wall);
    t.attributes["frames"] = fmt::format("{}", frames_);
    out.tables.push_back(std::move(t));
    ObservationTable wr;
    wr.name = "wall_residence";
    wr.AddReal("tau_over_T", "1", wr_tau);
    wr.AddReal("tau_fl_over_T", "1", wr_fl).nan_meaning =
        "no later fixed-bed stay of this bead before the run ended: its flowing gap after this stay is unknown";
    wr.AddReal("z", "m", wr_z);
    wr.AddReal("t_begin", "s", wr_t);
    wr.AddInteger("id", "1", wr_id);
    wr.AddReal("wall_fraction", "1", wr_frac);
    wr.attributes["source"] =
        "simulation observer: passes; per fixed-bed stay entered at the wall and followed by another stay: its "
        "length and the flowing gap after it, over T; wall_fraction = its samples within the wall band";
    out.tables.push_back(std::move(wr));
    out.notes.push_back(fmt::format("passes: {} frames, {} fixed-bed stays of {} beads, {} at the wall, {} passes",
                                    frames_, stays, tracks_.size(), wall_stays, z.size()));
    return out;
  }

 private:
  double StayZOf(const Stay& s) const {
    return o_.z == StayZ::kEntry ? s.z_entry : o_.z == StayZ::kMean ? s.z_mean : s.z_exit;
  }
  ObserverContext ctx_;
  PassesOptions o_;
  StayOptions stay_;
  Tumbler tumbler_;
  observe_detail::BedClassifier bed_;
  std::vector<StayTracker> tracks_;
  std::vector<char> skip_;
  std::int64_t frames_ = 0;
  double wall_offset_ = 0.0;  // m: the wall beads' inner surface from the geometric wall (rough wall)
};

}  // namespace

std::unique_ptr<Observer> MakePassesObserver(const ObserverContext& ctx, const PassesOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  return std::make_unique<PassesObserver>(ctx, options);
}

}  // namespace tumbler::sim
