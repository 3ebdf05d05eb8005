// The band on the free surface at given rotations, wrapping surface_band.h:
// for each requested rotation number n the frame nearest to t = n T is measured (the observer
// keeps the previous frame, so it can pick the nearer of the two frames around n T). Table
// "band" (MakeSurfaceBandTable): rotations = that frame's t / T.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "observe_internal.h"
#include "tumbler/sim/observer.h"
#include "tumbler/sim/surface_band.h"

namespace tumbler::sim {
namespace {

class BandObserver final : public Observer {
 public:
  BandObserver(const ObserverContext& ctx, std::vector<double> rotations) : ctx_(ctx), targets_(std::move(rotations)) {
    std::sort(targets_.begin(), targets_.end());
  }
  std::string name() const override { return "band"; }
  Sampling sampling() const override { return {ctx_.period() / 100, ctx_.period() / 10}; }

  void Observe(const ObservedFrame& f) override {
    const double T = ctx_.period();
    while (next_ < targets_.size() && f.time >= targets_[next_] * T) {
      const double target = targets_[next_] * T;
      if (prev_.valid() && target - prev_.time < f.time - target) {
        Measure(prev_.view(), prev_.time);
      } else {
        Measure(f.frame, f.time);
      }
      ++next_;
    }
    prev_.Set(f);
  }

  Observations Finish() override {
    Observations out;
    const double T = ctx_.period();
    std::vector<std::string> missed;
    for (; next_ < targets_.size(); ++next_) {
      // the run ended before n T: the last frame if it is within one sampling interval of it
      if (prev_.valid() && targets_[next_] * T - prev_.time <= sampling().interval + 1e-9) {
        Measure(prev_.view(), prev_.time);
      } else {
        missed.push_back(fmt::format("{:g}", targets_[next_]));
      }
    }
    ObservationTable t = MakeSurfaceBandTable(results_);
    if (!missed.empty()) t.attributes["not_reached"] = fmt::format("{}", fmt::join(missed, ","));
    out.tables.push_back(std::move(t));
    int ok = 0;
    for (const SurfaceBand& b : results_) ok += b.peak.ok ? 1 : 0;
    out.notes.push_back(fmt::format("band: {} of {} rotations measured{}", ok, targets_.size(),
                                    missed.empty() ? "" : fmt::format(" (not reached: {})", fmt::join(missed, ","))));
    return out;
  }

 private:
  void Measure(const FrameView& f, double time) {
    SurfaceBandOptions o;
    o.diameter = ctx_.particle_diameter;
    o.rotations = time / ctx_.period();
    results_.push_back(MeasureSurfaceBand(f, o));
  }
  ObserverContext ctx_;
  std::vector<double> targets_;
  std::size_t next_ = 0;
  observe_detail::FrameCopy prev_;
  std::vector<SurfaceBand> results_;
};

}  // namespace

std::unique_ptr<Observer> MakeBandObserver(const ObserverContext& ctx, const std::vector<double>& rotations) {
  return std::make_unique<BandObserver>(ctx, rotations);
}

}  // namespace tumbler::sim
