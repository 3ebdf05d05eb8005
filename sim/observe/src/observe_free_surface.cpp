// The free surface vs time: dynamic angle of repose beta of each sampled frame
// (FitFreeSurface, free_surface.h). Table `free_surface`: time [s], angle [rad] (> 0 in the
// sense of the rotation: the bed rises on the side the bottom moves to), height [m] (the plane
// of the surface beads' centres at x = z = 0, plus d/2: the surface level), columns [1]
// (surface beads fitted), surface_vx [m s-1] (their mean streamwise velocity, signed like the
// angle: < 0 = downhill), rms [m] (scatter about the plane), ok (bool: the fit succeeded;
// angle, height and rms are NaN where it did not).
#include <cmath>

#include <fmt/format.h>

#include "tumbler/sim/free_surface.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim {
namespace {

class FreeSurfaceObserver final : public Observer {
 public:
  FreeSurfaceObserver(const ObserverContext& ctx, double interval_T) : ctx_(ctx), interval_T_(interval_T) {
    fo_.tumbler = ctx.tumbler;
    fo_.particle_diameter = ctx.particle_diameter;
    fo_.level = ctx.level;
  }
  std::string name() const override { return "free_surface"; }
  Sampling sampling() const override { return {interval_T_ * ctx_.period(), 0.0}; }

  void Observe(const ObservedFrame& of) override {
    const FreeSurfaceFit fit = FitFreeSurface(of.frame, fo_);
    const double sign = ctx_.omega < 0 ? -1.0 : 1.0;
    time_.push_back(of.time);
    angle_.push_back(fit.ok ? sign * fit.angle : std::nan(""));
    height_.push_back(fit.ok ? fit.height + 0.5 * ctx_.particle_diameter : std::nan(""));
    columns_.push_back(fit.columns);
    vx_.push_back(sign * fit.mean_vx);
    rms_.push_back(fit.ok ? fit.rms : std::nan(""));
    ok_.push_back(fit.ok ? 1 : 0);
  }

  Observations Finish() override {
    Observations out;
    ObservationTable t;
    t.name = "free_surface";
    t.AddReal("time", "s", time_);
    const char* no_fit = "no plane fit on this frame (ok = False: fewer than 3 surface columns, or a singular fit)";
    t.AddReal("angle", "rad", angle_).nan_meaning = no_fit;
    t.AddReal("height", "m", height_).nan_meaning = no_fit;
    t.AddInteger("columns", "1", columns_);
    t.AddReal("surface_vx", "m s-1", vx_).nan_meaning =
        "no surface column on this frame (columns = 0), or no velocities stored";
    t.AddReal("rms", "m", rms_).nan_meaning = no_fit;
    t.AddBool("ok", ok_);
    t.attributes["source"] = "simulation observer: free surface plane fit (sim/free_surface.h)";
    t.attributes["predicted_level"] = fmt::format("{:.17g}", ctx_.level);
    out.tables.push_back(std::move(t));
    double s = 0;
    int n = 0;
    for (double a : angle_)
      if (std::isfinite(a)) s += a, ++n;
    out.notes.push_back(fmt::format("free_surface: {} frames, mean dynamic angle of repose {:.1f} deg", time_.size(),
                                    n ? s / n * 180.0 / 3.141592653589793 : std::nan("")));
    return out;
  }

 private:
  ObserverContext ctx_;
  double interval_T_;
  FreeSurfaceFitOptions fo_;
  std::vector<double> time_, angle_, height_, vx_, rms_;
  std::vector<std::int64_t> columns_, ok_;
};

}  // namespace

std::unique_ptr<Observer> MakeFreeSurfaceObserver(const ObserverContext& ctx, double interval_T) {
  return std::make_unique<FreeSurfaceObserver>(ctx, interval_T);
}

}  // namespace tumbler::sim
