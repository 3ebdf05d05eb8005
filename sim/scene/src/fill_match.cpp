// Where the settled free surface stands, and the refill that puts it where the fill fraction
// says (fill.h: MeasureBedLevel, SettleToFill).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "tumbler/core/geometry.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/scene_loader.h"
#include "tumbler/sim/step.h"

namespace tumbler::sim {
namespace {

// Volume of a sphere (centre height c, radius r) above the plane y = a.
double VolumeAbove(double c, double r, double a) {
  if (c - r >= a) return 4.0 / 3.0 * std::numbers::pi * r * r * r;
  if (c + r <= a) return 0.0;
  const double h = c + r - a;  // cap height
  return std::numbers::pi * h * h * (3.0 * r - h) / 3.0;
}

struct Column {
  double half = 0.0;   // a, m
  double floor = 0.0;  // lowest y the slab may reach (1.5 d above the wall at the column corner)
};

Column CentralColumn(const TumblerGeometry& shape, double d, double divisor) {
  const Tumbler t(shape);
  const double r0 = t.Radius(0.0);
  Column c;
  c.half = r0 / divisor;
  const double r_corner = t.Radius(c.half);
  c.floor = -std::sqrt(std::max(0.0, r_corner * r_corner - c.half * c.half)) + 1.5 * d;
  return c;
}

// One estimate around `guess` (see fill.h): the mean over the eight reference planes.
BedLevel LevelAround(const State& state, int n_moving, const Column& col, double d, double guess) {
  constexpr int kPlanes = 8;
  BedLevel out;
  out.level = std::nan("");
  std::vector<double> y, r;
  for (int s = 0; s < n_moving; ++s) {
    const double px = state.x[3 * s], py = state.x[3 * s + 1], pz = state.x[3 * s + 2];
    if (!std::isfinite(py) || std::abs(px) >= col.half || std::abs(pz) >= col.half) continue;
    y.push_back(py);
    r.push_back(state.radius[s]);
  }
  out.beads = static_cast<int>(y.size());
  const double area = 4.0 * col.half * col.half;
  double level_sum = 0.0, packing_sum = 0.0;
  for (int k = 0; k < kPlanes; ++k) {
    const double y_ref = guess - 1.5 * d - k * d / kPlanes;
    const double y_lo = std::max(col.floor, y_ref - 3.0 * d);
    if (!(y_ref - y_lo >= d)) return out;  // too shallow for a bulk slab
    double above = 0.0, slab = 0.0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      const double a_ref = VolumeAbove(y[i], r[i], y_ref);
      above += a_ref;
      slab += VolumeAbove(y[i], r[i], y_lo) - a_ref;
    }
    const double packing = slab / (area * (y_ref - y_lo));
    if (!(packing > 0.05)) return out;
    level_sum += y_ref + above / (packing * area);
    packing_sum += packing;
  }
  out.level = level_sum / kPlanes;
  out.packing = packing_sum / kPlanes;
  return out;
}

}  // namespace

BedLevel MeasureBedLevel(const State& state, int n_moving, const TumblerGeometry& shape, double d, double guess) {
  // a = r/3; in a bed too shallow for the slab under that column (a low fill in a small
  // tumbler), narrower columns, whose corners stand over deeper wall, while a >= 1.5 d.
  const double r0 = Tumbler(shape).Radius(0.0);
  BedLevel out;
  for (const double divisor : {3.0, 4.5, 6.0, 9.0}) {
    if (divisor > 3.0 && r0 / divisor < 1.5 * d) break;
    const Column col = CentralColumn(shape, d, divisor);
    const BedLevel first = LevelAround(state, n_moving, col, d, guess);
    out = std::isfinite(first.level) ? LevelAround(state, n_moving, col, d, first.level) : first;
    if (!std::isfinite(out.level)) out = first;
    out.column_half = col.half;
    if (std::isfinite(out.level)) break;
  }
  out.tops = MeasureLevel(state, n_moving, shape, d);
  return out;
}

FilledBed SettleToFill(const Scene& scene, int threads,
                       const std::function<void(const State&, double, double, int)>& progress) {
  if (!scene.tumbler) std::abort();  // callers check: explicit scenes do not settle
  const TumblerGeometry& shape = scene.tumbler->geometry;
  const Tumbler tumbler(shape);
  const double d = scene.bed.diameter;
  FilledBed out;
  FillMatch& fm = out.fill;
  fm.requested_fill = scene.tumbler->fill;
  fm.predicted_level = FreeSurfaceLevel(Tumbler(shape), fm.requested_fill);
  fm.initial_beads = BedParticleCount(scene);
  fm.corrected = scene.fill.match_level;
  const int max_settles = scene.fill.match_level ? scene.fill.max_settles : 1;
  std::size_t beads = fm.initial_beads, prev_beads = 0;
  double prev_volume = 0.0;
  const double target_volume = tumbler.FilledVolume(fm.predicted_level);
  const double r0 = tumbler.Radius(0.0);
  for (int k = 0; k < max_settles; ++k) {
    out.built = BuildScene(scene, threads, beads);
    out.state = MakeState(out.built.model, out.built.x0, out.built.v0, out.built.w0);
    std::function<void(double, double)> each;
    if (progress) each = [&, k](double t, double t_max) { progress(out.state, t, t_max, k + 1); };
    out.settle = Settle(scene, out.built, out.state, each);
    fm.settles = k + 1;
    fm.beads = beads;
    const BedLevel bl = MeasureBedLevel(out.state, out.state.n_moving, shape, d, fm.predicted_level);
    fm.level = bl.level;
    fm.tops = bl.tops;
    fm.packing = bl.packing;
    if (!std::isfinite(bl.level)) break;  // too shallow to measure: keep the count
    const double measured_volume = tumbler.FilledVolume(std::clamp(bl.level, -r0, r0));
    fm.achieved_fill = measured_volume / tumbler.Volume();
    fm.within_tolerance = std::abs(fm.achieved_fill - fm.requested_fill) <= scene.fill.fill_tolerance;
    if (fm.within_tolerance || k + 1 == max_settles) break;
    if (!(measured_volume > 0.0)) break;
    // First refill: the count scaled by the volume ratio (a bed of one packing); then the secant
    // through the last two fills (the looser packing along the wall makes N(V) not proportional).
    double next = double(beads) * target_volume / measured_volume;
    if (k > 0 && measured_volume != prev_volume)
      next = double(beads) +
             (target_volume - measured_volume) * (double(beads) - double(prev_beads)) / (measured_volume - prev_volume);
    prev_beads = beads;
    prev_volume = measured_volume;
    const auto rounded = static_cast<std::size_t>(std::llround(std::max(1.0, next)));
    if (rounded == beads) break;
    beads = rounded;
  }
  if (!std::isfinite(fm.level)) fm.achieved_fill = std::nan("");
  out.settle.level = fm.level;
  out.settle.predicted_level = fm.predicted_level;
  return out;
}

}  // namespace tumbler::sim
