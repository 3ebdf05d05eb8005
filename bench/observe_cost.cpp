// What each observation costs: the field, surface-band and section modules
// per frame vs the number of beads N, with their error on a synthetic bed of known truth in the
// same table (Google Benchmark counters):
//   a jittered cubic lattice (spacing d = 2 mm) filling the lower half of a sphere sized for N,
//   moving in solid-body rotation (omega = 3 rad/s); light beads between two lattice
//   mid-planes z1 = -6 d, z2 = 0 (all depths), stratified along each lattice plane.
// Columns: time per frame; per_bead = time / N; err_* as named:
//   VelocityFieldAdd   err_rel = RMS |interpolated - omega x p| / (omega R) at interior points
//   MeanTrajectory     err_rel = max |r(t) - r0| / r0 along a solid-body orbit at dt = T / 200,
//                      started at (0, -R/2, 0) and stopped (cleanly) where it leaves the bed at
//                      the free surface; time per trajectory, steps = RK2 steps taken
//   (err = -1: nothing to measure, e.g. no section row far enough from the wall)
//   SurfaceBand        err_d   = |fitted centre - (z1 + z2)/2| / d
//   CutSection         err_d   = max |band edge - z1 or z2| / d over rows away from the wall
// Run: build/<dir>/bench/observe_cost [--benchmark_filter=...]
//      build/<dir>/bench/observe_cost --json FILE [--n N]: the knob file (docs/formats.md) instead:
//      each module's resolution knob (field bin, trajectory step, section raster, band z bin)
//      against CPU time per frame (per trajectory), next to one engine step of a bed of the same
//      N beads (the reference), at N = 10000 unless --n.
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <string>

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include "cpu_clock.h"
#include "dem_scene.h"
#include "knob_file.h"
#include "tumbler/sim/section_cut.h"
#include "tumbler/sim/surface_band.h"
#include "tumbler/sim/velocity_field.h"

namespace {

using namespace tumbler;
using namespace tumbler::sim;

constexpr double kD = 0.002, kOmega = 3.0;
constexpr double kZ1 = -6 * kD, kZ2 = 0.0;

struct Bed {
  double R = 0;
  std::vector<double> x, v, diam;
  std::vector<std::int32_t> species;
  FrameView view() const {
    FrameView f;
    f.position = x;
    f.velocity = v;
    f.species = species;
    f.diameter = diam;
    return f;
  }
};

const Bed& MakeBed(std::int64_t n_target) {
  static std::map<std::int64_t, Bed> cache;
  auto it = cache.find(n_target);
  if (it != cache.end()) return it->second;
  Bed& b = cache[n_target];
  b.R = kD * std::cbrt(3.0 * n_target / (2 * M_PI)) + kD;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jit(-0.05 * kD, 0.05 * kD);
  const int n = static_cast<int>(b.R / kD) + 1;
  for (int i = -n; i < n; ++i)
    for (int j = -n; j < 0; ++j)
      for (int k = -n; k < n; ++k) {
        const double x = (i + 0.5) * kD + jit(rng), y = (j + 0.5) * kD + jit(rng), z = (k + 0.5) * kD + jit(rng);
        if (std::sqrt(x * x + y * y + z * z) > b.R - 0.5 * kD) continue;
        b.x.insert(b.x.end(), {x, y, z});
        b.v.insert(b.v.end(), {-kOmega * y, kOmega * x, 0.0});
        const double zc = (k + 0.5) * kD;
        b.species.push_back(zc > kZ1 && zc < kZ2 ? 1 : 0);
        b.diam.push_back(kD);
      }
  return b;
}

VelocityFieldOptions FieldOptions(const Bed& b) {
  VelocityFieldOptions o;
  BoxAround(Tumbler::Sphere(2 * b.R), 0.0, &o.box_min, &o.box_max);
  o.bin = 1.3 * kD;
  return o;
}

// RMS error of the interpolated field against the bed's solid-body rotation at 400 random
// interior points, relative to omega R; NaN when no point could be interpolated.
double FieldError(const VelocityField& field, const Bed& b) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  double se = 0;
  int m = 0;
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector3d p(b.R * u(rng), -b.R * std::abs(u(rng)) - 2 * kD, b.R * u(rng) * 0.5);
    if (p.norm() > b.R - 3 * kD) continue;
    Eigen::Vector3d v;
    if (field.Interpolate(p, &v) != InterpolationStatus::kOk) continue;
    se += (v - kOmega * Eigen::Vector3d(-p.y(), p.x(), 0)).squaredNorm();
    ++m;
  }
  return m ? std::sqrt(se / m) / (kOmega * b.R) : NAN;
}

void SetCounters(benchmark::State& state, std::size_t beads, const char* err_name, double err) {
  state.counters["N"] = static_cast<double>(beads);
  state.counters["per_bead"] = benchmark::Counter(
      static_cast<double>(beads), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters[err_name] = err;
}

void BM_VelocityFieldAdd(benchmark::State& state) {
  const Bed& b = MakeBed(state.range(0));
  VelocityField field(FieldOptions(b));
  for (auto _ : state) field.Add(b.view());
  const double err = FieldError(field, b);
  SetCounters(state, b.species.size(), "err_rel", std::isfinite(err) ? err : -1);
}

void BM_MeanTrajectory(benchmark::State& state) {
  const Bed& b = MakeBed(state.range(0));
  VelocityField field(FieldOptions(b));
  field.Add(b.view());
  TrajectoryOptions o;
  o.max_time = 2 * M_PI / kOmega;
  o.dt = o.max_time / 200;
  const Eigen::Vector3d start(0.0, -0.5 * b.R, 0.0);
  Trajectory t;
  for (auto _ : state) t = MeanTrajectory(field, start, o);
  state.counters["steps"] = t.steps;
  double err = 0;
  for (const Eigen::Vector3d& p : t.x)
    err = std::max(err, std::abs(std::hypot(p.x(), p.y()) - 0.5 * b.R) / (0.5 * b.R));
  state.counters["err_rel"] = t.x.empty() ? -1 : err;
  state.counters["per_step"] = benchmark::Counter(
      std::max(1, t.steps), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["N"] = static_cast<double>(b.species.size());
}

void BM_SurfaceBand(benchmark::State& state) {
  const Bed& b = MakeBed(state.range(0));
  SurfaceBandOptions o;
  SurfaceBand r;
  for (auto _ : state) r = MeasureSurfaceBand(b.view(), o);
  SetCounters(state, b.species.size(), "err_d", r.peak.ok ? std::abs(r.peak.center - 0.5 * (kZ1 + kZ2)) / kD : -1);
}

void BM_CutSection(benchmark::State& state) {
  const Bed& b = MakeBed(state.range(0));
  SectionCutOptions o;
  o.plane_x = 0.25 * kD;
  o.tumbler.shape = TumblerShape::kSphere;
  o.tumbler.diameter = 2 * b.R;
  SectionCut c;
  for (auto _ : state) c = CutSection(b.view(), o);
  double err = -1;
  for (const SectionRow& r : c.rows) {
    if (!r.band) continue;
    const double half = std::sqrt(std::max(0.0, std::pow(b.R - 0.5 * kD, 2) - r.y * r.y));
    if (half < std::abs(kZ1) + 4 * kD) continue;
    err = std::max({err, std::abs(r.left - kZ1) / kD, std::abs(r.right - kZ2) / kD});
  }
  SetCounters(state, b.species.size(), "err_d", err);
  state.counters["disks"] = static_cast<double>(c.disks.size());
}

BENCHMARK(BM_VelocityFieldAdd)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MeanTrajectory)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SurfaceBand)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CutSection)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// CPU seconds per call of f: repeated until 0.2 s of CPU time (at least 2 calls).
double CpuPerCall(const std::function<void()>& f) {
  f();
  int n = 0;
  const double t0 = tumbler::bench::CpuSeconds();
  double t = t0;
  while (n < 2 || t - t0 < 0.2) {
    f();
    ++n;
    t = tumbler::bench::CpuSeconds();
  }
  return (t - t0) / n;
}

int WriteKnobs(std::int64_t n_target, const std::string& path) {
  const Bed& b = MakeBed(n_target);
  const std::size_t n = b.species.size();
  tumbler::bench::KnobFile file("observe_cost",
                                fmt::format("synthetic bed of {} beads (d = 2 mm, lower half of a sphere of R = {:.1f} "
                                            "cm) in solid-body rotation, light beads -6 d < z < 0; 1 thread, CPU time",
                                            n, b.R * 100));
  // The reference: one step of a settled bed of about N beads (the sphere, to the cm, that holds
  // N at f = 30 %).
  const double D = std::round(100 * ::bench::kD * std::cbrt(n / (0.30 * 0.6))) / 100;
  const double step = ::bench::EngineStepCpuSeconds(D);
  std::printf("engine step, settled bed in D = %.0f mm (%d beads), 1 thread: %.3g s\n", D * 1e3,
              ::bench::BedCount(D, 0.30), step);
  file.AddContext(
      fmt::format("the reference: one engine step of a settled bed of {} beads in a sphere "
                  "D = {:g} cm at f = 30 % (dt = t_c/10, 30 rpm, 1 thread)",
                  ::bench::BedCount(D, 0.30), D * 100));
  const tumbler::bench::KnobTime per_frame{"CPU time per frame", "s"};
  {
    auto& k = file.Add("field_bin", "velocity field: bin edge", "d", per_frame);
    k.AddMetric("err_rel", "RMS |interpolated - omega x p| / (omega R)", "1");
    for (double bin : {1.0, 1.3, 2.0, 3.0}) {
      VelocityFieldOptions o = FieldOptions(b);
      o.bin = bin * kD;
      VelocityField field(o);
      const double t = CpuPerCall([&] { field.Add(b.view()); });
      auto& r = k.Row(fmt::format("{:g} d", bin), t).Set("err_rel", FieldError(field, b));
      if (bin == 1.3) r.Default().Note("the paper's bin (scenes' [observe] field.bin)");
      std::printf("field bin %.1f d: %.3g s/frame\n", bin, t);
    }
    k.Row("one engine step", step).Reference();
  }
  {
    auto& k = file.Add("trajectory_dt", "mean trajectory: RK2 step (T = rotation period)", "T",
                       {"CPU time per trajectory (one rotation)", "s"});
    k.AddMetric("err_rel", "max |r(t) - r0| / r0 along a solid-body orbit", "1");
    VelocityField field(FieldOptions(b));
    field.Add(b.view());
    for (int per : {50, 100, 200, 400}) {
      TrajectoryOptions o;
      o.max_time = 2 * M_PI / kOmega;
      o.dt = o.max_time / per;
      const Eigen::Vector3d start(0.0, -0.5 * b.R, 0.0);
      Trajectory t;
      const double sec = CpuPerCall([&] { t = MeanTrajectory(field, start, o); });
      double err = 0;
      for (const Eigen::Vector3d& p : t.x)
        err = std::max(err, std::abs(std::hypot(p.x(), p.y()) - 0.5 * b.R) / (0.5 * b.R));
      auto& r = k.Row(fmt::format("T/{}", per), sec).Set("err_rel", t.x.empty() ? NAN : err).Extra("steps", t.steps);
      if (per == 200) r.Default().Note("this benchmark's usual step");
    }
  }
  {
    auto& k = file.Add("section_pixel", "section cut: raster cell", "d", per_frame);
    k.AddMetric("err_d", "max |band edge - z1 or z2| over rows away from the wall", "d");
    for (double cell : {0.4, 0.2, 0.1}) {
      SectionCutOptions o;
      o.plane_x = 0.25 * kD;
      o.tumbler.shape = TumblerShape::kSphere;
      o.tumbler.diameter = 2 * b.R;
      o.pixel = cell * kD;
      SectionCut c;
      const double t = CpuPerCall([&] { c = CutSection(b.view(), o); });
      double err = NAN;
      for (const SectionRow& r : c.rows) {
        if (!r.band) continue;
        const double half = std::sqrt(std::max(0.0, std::pow(b.R - 0.5 * kD, 2) - r.y * r.y));
        if (half < std::abs(kZ1) + 4 * kD) continue;
        const double e = std::max(std::abs(r.left - kZ1) / kD, std::abs(r.right - kZ2) / kD);
        err = std::isfinite(err) ? std::max(err, e) : e;
      }
      auto& r = k.Row(fmt::format("d/{:g}", 1.0 / cell), t).Set("err_d", err);
      if (cell == 0.2) r.Default().Note("pixel = 0: d/5");
    }
    k.Row("one engine step", step).Reference();
  }
  {
    auto& k = file.Add("band_z_bin", "surface band: profile bin along z", "d", per_frame);
    k.AddMetric("err_d", "|fitted centre - (z1 + z2)/2|", "d");
    for (double zb : {0.5, 1.0, 2.0, 4.0}) {
      SurfaceBandOptions o;
      o.z_bin = zb * kD;
      SurfaceBand r;
      const double t = CpuPerCall([&] { r = MeasureSurfaceBand(b.view(), o); });
      auto& row = k.Row(fmt::format("{:g} d", zb), t)
                      .Set("err_d", r.peak.ok ? std::abs(r.peak.center - 0.5 * (kZ1 + kZ2)) / kD : NAN);
      if (zb == 1.0) row.Default().Note("z_bin = 0: d");
    }
    k.Row("one engine step", step).Reference();
  }
  return file.Write(path) ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string json_path;
  std::int64_t n = 10000;
  std::vector<char*> rest{argv[0]};
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--json") && a + 1 < argc)
      json_path = argv[++a];
    else if (!std::strcmp(argv[a], "--n") && a + 1 < argc)
      n = std::max<std::int64_t>(100, std::atoll(argv[++a]));
    else
      rest.push_back(argv[a]);
  }
  if (!json_path.empty()) return WriteKnobs(n, json_path);
  int rc = static_cast<int>(rest.size());
  benchmark::Initialize(&rc, rest.data());
  if (benchmark::ReportUnrecognizedArguments(rc, rest.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
