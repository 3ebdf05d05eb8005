// Mean velocity field (paper appendix B: cubic bins of 1.3 d, every 100 steps)
// and mean trajectories through it (Sec. IV A), wrapping velocity_field.h.
//
// Stored: the field (kFieldVelocityPath, kFieldCountsPath, table kFieldGridTable) and, in
// tables "trajectory_<k>", mean trajectories from the fixed bed below the axis (x = 0, a depth
// delta from the wall at y = -r(z) + delta) at z/W = -2/7 (Fig. 6's start), 0.25 and 0.5, with
// delta = 0.1 R and 0.25 R (the paper's near-surface / deep pair, 0.2 and 1.8 cm of a 7 cm
// radius, scaled), each for up to 10 rotations with dt = T/400, stopping cleanly at the
// sampled region's edge (velocity_field.h).
#include <cmath>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/sim/observer.h"
#include "tumbler/sim/velocity_field.h"

namespace tumbler::sim {
namespace {

class FieldObserver final : public Observer {
 public:
  FieldObserver(const ObserverContext& ctx, const FieldObserveSpec& spec)
      : ctx_(ctx), spec_(spec), field_(Options(ctx, spec)) {}
  std::string name() const override { return "field"; }
  Sampling sampling() const override { return {ctx_.dt > 0 ? spec_.every * ctx_.dt : 0.0, 0.0}; }
  void Observe(const ObservedFrame& f) override { field_.Add(f.frame); }

  Observations Finish() override {
    Observations out;
    out.arrays.emplace_back(kFieldVelocityPath, field_.Mean());
    out.arrays.emplace_back(kFieldCountsPath, field_.Counts());
    out.tables.push_back(field_.GridTable());
    const Tumbler tumbler(ctx_.tumbler);
    const double R = tumbler.max_radius(), W = tumbler.half_width(), T = ctx_.period();
    TrajectoryOptions to;
    to.dt = T / 400;
    to.max_time = 10 * T;
    to.tumbler = ctx_.tumbler;
    int k = 0;
    std::vector<std::string> stops;
    for (double zw : {-2.0 / 7.0, 0.25, 0.5}) {
      for (double delta : {0.1 * R, 0.25 * R}) {
        const double z = zw * W, r = tumbler.Radius(z);
        const Eigen::Vector3d start(0.0, -(r - delta), z);
        const Trajectory tr = MeanTrajectory(field_, start, to);
        ObservationTable t = tr.ToTable();
        t.name = fmt::format("trajectory_{}", k++);
        t.attributes["start"] = fmt::format("{:.6g},{:.6g},{:.6g}", start.x(), start.y(), start.z());
        stops.push_back(fmt::format("{}: {} points, {}", t.name, tr.t.size(), ToString(tr.stop)));
        out.tables.push_back(std::move(t));
      }
    }
    out.notes.push_back(fmt::format("field: {} frames, {} x {} x {} bins of {:.3g} m, {} samples; {}", field_.frames(),
                                    field_.nx(), field_.ny(), field_.nz(), field_.bin(), field_.samples(),
                                    fmt::join(stops, "; ")));
    return out;
  }

 private:
  static VelocityFieldOptions Options(const ObserverContext& ctx, const FieldObserveSpec& spec) {
    VelocityFieldOptions o;
    o.bin = spec.bin * ctx.particle_diameter;
    BoxAround(Tumbler(ctx.tumbler), 0.0, &o.box_min, &o.box_max);
    return o;
  }
  ObserverContext ctx_;
  FieldObserveSpec spec_;
  VelocityField field_;
};

}  // namespace

std::unique_ptr<Observer> MakeFieldObserver(const ObserverContext& ctx, const FieldObserveSpec& spec) {
  if (!(spec.bin > 0) || spec.every < 1)
    throw InputError(
        fmt::format("field: expected bin > 0 diameters and every >= 1 steps, got {} and {}", spec.bin, spec.every));
  return std::make_unique<FieldObserver>(ctx, spec);
}

}  // namespace tumbler::sim
