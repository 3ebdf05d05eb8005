// What the DEM time step costs and gives: dt = t_c/10, /20, /50, /100 (t_c = 1e-4 s) against
//  - the head-on restitution error (RMS over 16 contact phases, and the worst phase),
//  - the energy drift of elastic frictionless beads in a box of planes over 0.05 s,
//  - two tumbler statistics of a sphere (D = 4 cm; 3 cm with --quick), f = 30 %, 30 rpm,
//    Table I material, run from a settled bed for `rotations` rotations through the project's
//    observers (sim/observer.h): the dynamic angle of repose (free_surface, frames from 0.25 T
//    on, mean +- 1.96 SE over frames) and the drift per pass (passes at the wall: the mean of
//    sign(z) dz/d over the passes with 0.2 < |z|/w < 0.8, where the paper's drift is ~0.5-1.2,
//    +- 1.96 SE);
// against the time each costs: the CPU seconds one thread spends per simulated second of that
// tumbler (measured over 0.02 s of rotation; CPU time, so a shared machine changes it little).
// Prints a table; --json FILE writes the knob file (docs/formats.md).
//   dem_timestep [--quick] [--threads N] [--json FILE]
// --quick: the main job's size (3 cm sphere, 1.1 rotations, tumbler statistics at t_c/10 and
// t_c/20 only; restitution, energy and time at every dt).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <string>

#include <fmt/format.h>

#include "dem_scene.h"
#include "knob_file.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/observations.h"
#include "tumbler/sim/observer.h"

namespace {

using namespace tumbler::sim;
using bench::kD;
using bench::kRho;
using bench::kTc;

double HeadOnE(double e, double dt, double phase) {
  Model m;
  m.particle_particle = bench::Coefficients(0.5 * bench::BeadMass(), kTc, e, 0.0);
  m.particle_wall = m.particle_particle;
  m.dt = dt;
  m.skin = 0.2 * kD;
  m.gravity.setZero();
  AddSphere(m, kD, kRho);
  AddSphere(m, kD, kRho);
  const double v0 = 0.5, gap = 0.25 * kD + phase * 2 * v0 * dt;
  State s = MakeState(m, {-(0.5 * kD + 0.5 * gap), 0, 0, 0.5 * kD + 0.5 * gap, 0, 0}, {v0, 0, 0, -v0, 0, 0});
  bool touched = false;
  for (int k = 0; k < 10000000; ++k) {
    Step(m, s);
    const double sep = (ById(s, s.x, 1) - ById(s, s.x, 0)).x();
    if (sep < kD)
      touched = true;
    else if (touched)
      break;
  }
  return (ById(s, s.v, 1) - ById(s, s.v, 0)).x() / (2 * v0);
}

double BoxEnergyDrift(double dt) {
  Model m;
  m.particle_particle = bench::Coefficients(0.5 * bench::BeadMass(), kTc, 1.0, 0.0);
  m.particle_wall = bench::Coefficients(bench::BeadMass(), kTc, 1.0, 0.0);
  m.dt = dt;
  m.skin = 0.2 * kD;
  m.gravity.setZero();
  const double L = 0.012;
  const double nrm[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int k = 0; k < 6; ++k) {
    Wall w;
    w.geometry = WallGeometry::kPlane;
    w.normal = Eigen::Vector3d(nrm[k][0], nrm[k][1], nrm[k][2]);
    w.point = (k % 2) ? Eigen::Vector3d(L, L, L) : Eigen::Vector3d(0, 0, 0);
    w.rotates = false;
    m.walls.push_back(w);
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.6 * kD, L - 0.6 * kD);
  std::normal_distribution<double> g(0.0, 0.3);
  std::vector<double> x, v;
  while (x.size() < 3 * 40) {
    const double p[3] = {u(rng), u(rng), u(rng)};
    bool ok = true;
    for (std::size_t k = 0; k < x.size() && ok; k += 3)
      ok = std::hypot(p[0] - x[k], p[1] - x[k + 1], p[2] - x[k + 2]) > 1.05 * kD;
    if (ok) x.insert(x.end(), p, p + 3);
  }
  for (int i = 0; i < 40; ++i) {
    AddSphere(m, kD, kRho);
    for (int c = 0; c < 3; ++c) v.push_back(g(rng));
  }
  State s = MakeState(m, x, v);
  auto energy = [&] {
    double e = KineticEnergy(m, s);
    for (int i = 0; i < s.n; ++i) {
      for (int j = i + 1; j < s.n; ++j) {
        const double r =
            std::hypot(s.x[3 * i] - s.x[3 * j], s.x[3 * i + 1] - s.x[3 * j + 1], s.x[3 * i + 2] - s.x[3 * j + 2]);
        const double d = kD - r;
        if (d > 0) e += 0.5 * m.particle_particle.k_n * d * d;
      }
      for (int c = 0; c < 3; ++c)
        for (double wall : {s.x[3 * i + c], L - s.x[3 * i + c]}) {
          const double d = 0.5 * kD - wall;
          if (d > 0) e += 0.5 * m.particle_wall.k_n * d * d;
        }
    }
    return e;
  };
  const double e0 = energy();
  StepN(m, s, static_cast<std::int64_t>(std::lround(0.05 / dt)));
  return std::fabs(energy() - e0) / e0;
}

struct TumblerStats {
  double repose_deg = NAN, repose_ci = NAN;  // deg
  double drift = NAN, drift_ci = NAN;        // mean sign(z) dz/d, 0.2 < |z|/w < 0.8
  int frames = 0, passes = 0, passes_used = 0;
  double cpu = NAN;  // s, the whole run (all threads)
};

double Mean(const std::vector<double>& v, double* ci95) {
  double s = 0, s2 = 0;
  for (double x : v) s += x;
  const double m = v.empty() ? NAN : s / v.size();
  for (double x : v) s2 += (x - m) * (x - m);
  *ci95 = v.size() > 1 ? 1.96 * std::sqrt(s2 / (v.size() - 1) / v.size()) : NAN;
  return m;
}

const tumbler::Column* Find(const tumbler::ObservationTable& t, const char* name) { return t.Find(name); }

// The sphere D with its settled bed, rotating at 30 rpm for `rotations`, observed by the
// passes and free-surface observers at their own sampling intervals.
TumblerStats RunTumbler(double D, int n, const std::vector<double>& bed, double dt, double rotations, int threads) {
  const double omega = 30.0 * 2 * std::numbers::pi / 60.0, T = 2 * std::numbers::pi / omega;
  Model m = bench::SphereModel(D, n, dt);
  m.gravity = Eigen::Vector3d(0, -9.81, 0);
  m.omega = omega;
  m.execution.threads = threads;
  ValidateModel(m);
  State s = MakeState(m, bed);

  tumbler::FreeSurfaceOptions fo;
  fo.fill = 0.30;
  ObserverContext ctx;
  ctx.tumbler = tumbler::Tumbler::Sphere(D).geometry();
  ctx.fill = 0.30;
  ctx.omega = omega;
  ctx.particle_diameter = kD;
  ctx.level = tumbler::SolveFreeSurface(tumbler::Tumbler::Sphere(D), fo).level;
  ctx.dt = dt;
  std::vector<std::unique_ptr<Observer>> obs;
  obs.push_back(MakePassesObserver(ctx));
  obs.push_back(MakeFreeSurfaceObserver(ctx));
  std::vector<double> next(obs.size(), 0.0);
  const std::vector<std::int32_t> species(n, 0);
  const std::vector<double> diam(n, kD);
  const double c0 = bench::Now().cpu;
  const double every = 0.005 * T;  // the finest interval any of the two asks for, or finer
  const std::int64_t chunk = std::max<std::int64_t>(1, std::llround(every / dt));
  const std::int64_t total = std::llround(rotations * T / dt);
  for (std::int64_t k = 0; k <= total; k += chunk) {
    if (k > 0) StepN(m, s, chunk);
    const double t = k * dt;
    const std::vector<double> x = GatherById(s, s.x), v = GatherById(s, s.v);
    ObservedFrame f;
    f.time = t;
    f.step = k;
    f.frame.position = x;
    f.frame.velocity = v;
    f.frame.species = species;
    f.frame.diameter = diam;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (t + 1e-12 < next[i]) continue;
      obs[i]->Observe(f);
      next[i] = t + obs[i]->sampling().interval;
    }
  }
  TumblerStats out;
  out.cpu = bench::Now().cpu - c0;
  const double w = tumbler::SolveFreeSurface(tumbler::Tumbler::Sphere(D), fo).half_width;
  for (auto& o : obs) {
    for (const tumbler::ObservationTable& t : o->Finish().tables) {
      if (t.name == "passes") {
        const auto* z = Find(t, "z");
        const auto* dz = Find(t, "dz");
        if (!z || !dz) continue;
        std::vector<double> y;
        for (std::size_t i = 0; i < z->real.size(); ++i) {
          const double a = std::fabs(z->real[i]) / w;
          if (a > 0.2 && a < 0.8) y.push_back((z->real[i] > 0 ? 1 : -1) * dz->real[i] / kD);
        }
        out.passes = static_cast<int>(z->real.size());
        out.passes_used = static_cast<int>(y.size());
        out.drift = Mean(y, &out.drift_ci);
      } else if (t.name == "free_surface") {
        const auto* time = Find(t, "time");
        const auto* angle = Find(t, "angle");
        std::vector<double> a;
        for (std::size_t i = 0; i < time->real.size(); ++i) {
          if (time->real[i] >= 0.25 * T && std::isfinite(angle->real[i]))
            a.push_back(angle->real[i] * 180.0 / std::numbers::pi);
        }
        out.frames = static_cast<int>(a.size());
        out.repose_deg = Mean(a, &out.repose_ci);
      }
    }
  }
  return out;
}

// CPU seconds per simulated second of the tumbler at dt, one thread, over 0.02 s of rotation.
double CpuPerSimulatedSecond(double D, int n, const std::vector<double>& bed, double dt) {
  Model m = bench::SphereModel(D, n, dt);
  m.gravity = Eigen::Vector3d(0, -9.81, 0);
  m.omega = 30.0 * 2 * std::numbers::pi / 60.0;
  m.execution.threads = 1;
  ValidateModel(m);
  State s = MakeState(m, bed);
  const std::int64_t steps = std::llround(0.02 / dt);
  const double c0 = bench::Now().cpu;
  StepN(m, s, steps);
  return (bench::Now().cpu - c0) / (steps * dt);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int threads = 1;
  std::string json_path;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[a], "--threads") && a + 1 < argc)
      threads = std::max(1, std::atoi(argv[++a]));
    else if (!std::strcmp(argv[a], "--json") && a + 1 < argc)
      json_path = argv[++a];
    else {
      std::fprintf(stderr, "usage: dem_timestep [--quick] [--threads N] [--json FILE]\n");
      return 2;
    }
  }
  const double D = quick ? 0.03 : 0.04;
  const double rotations = quick ? 1.1 : 2.0;
  const std::vector<int> steps_per_tc = {10, 20, 50, 100};
  const std::vector<int> tumbler_at = quick ? std::vector<int>{10, 20} : steps_per_tc;
  const int n = bench::BedCount(D, 0.30);
  const std::vector<double> bed = bench::SettledBed(D, n);

  tumbler::bench::KnobFile file("dem_timestep",
                                fmt::format("impacts: 2 beads d = 2 mm, 16 contact phases; box: 40 elastic beads, "
                                            "0.05 s; tumbler: sphere D = {:g} cm, f = 30 %, {} beads, 30 rpm, {:g} "
                                            "rotations from a settled bed on {} thread(s)",
                                            D * 100, n, rotations, threads));
  auto& knob = file.Add("dt", "DEM time step dt = t_c/k (t_c = 1e-4 s)", "s",
                        {"CPU time per simulated second of the tumbler, 1 thread", "s/s"});
  knob.AddMetric("e_err", "restitution error, RMS over 16 contact phases", "%")
      .AddMetric("energy_drift", "energy drift of elastic beads in a box over 0.05 s", "1")
      .AddMetric("repose", "dynamic angle of repose", "deg", "value")
      .AddMetric("drift", "drift per pass: mean sign(z) dz/d, 0.2 < |z|/w < 0.8", "d", "value");
  std::printf(
      "| dt | e realised (mean of 16 phases) | e error RMS / worst phase | elastic box energy drift "
      "(0.05 s) | repose angle D=%gcm (deg, 95 %% CI) | drift per pass (d, 95 %% CI; passes) | "
      "tumbler CPU s per simulated s (1 thread) |\n",
      D * 100);
  std::printf("|---|---|---|---|---|---|---|\n");
  std::vector<TumblerStats> runs;
  for (int k : steps_per_tc) {
    const double dt = kTc / k;
    double sum = 0, sum2 = 0, worst = 0;
    for (int p = 0; p < 16; ++p) {
      const double e = HeadOnE(0.87, dt, (p + 0.5) / 16);
      sum += e;
      sum2 += std::pow((e - 0.87) / 0.87, 2);
      worst = std::max(worst, std::fabs(e - 0.87) / 0.87);
    }
    const double mean = sum / 16, rms = std::sqrt(sum2 / 16);
    const double drift = BoxEnergyDrift(dt);
    const double cost = CpuPerSimulatedSecond(D, n, bed, dt);
    TumblerStats t;
    const bool run = std::find(tumbler_at.begin(), tumbler_at.end(), k) != tumbler_at.end();
    if (run) {
      t = RunTumbler(D, n, bed, dt, rotations, threads);
      runs.push_back(t);
    }
    std::printf(
        "| t_c/%d = %.1e s | %.5f | %.3f %% / %.3f %% | %.2e | %.2f +- %.2f | %+.2f +- %.2f (%d of %d) | %.3g |\n", k,
        dt, mean, 100 * rms, 100 * worst, drift, t.repose_deg, t.repose_ci, t.drift, t.drift_ci, t.passes_used,
        t.passes, cost);
    std::fflush(stdout);
    auto& row = knob.Row(fmt::format("t_c/{}", k), cost)
                    .Set("e_err", 100 * rms)
                    .Set("energy_drift", drift)
                    .Set("repose", t.repose_deg, t.repose_ci)
                    .Set("drift", t.drift, t.drift_ci)
                    .Extra("dt_s", dt)
                    .Extra("e_mean", mean)
                    .Extra("e_worst_phase_pct", 100 * worst);
    if (run) row.Extra("repose_frames", t.frames).Extra("passes_used", t.passes_used).Extra("tumbler_cpu_s", t.cpu);
    if (k == 10) row.Default().Note("the sample scenes' dt (data_samples/*.toml)");
    if (k == 50)
      row.Note(run ? "the paper's dt" : "the paper's dt; tumbler not run at this size");
    else if (!run)
      row.Note("tumbler not run at this size");
  }
  // Is the drift per pass resolved at this size? Its rows differ by no more than their
  // combined 95 % intervals, or the intervals are as wide as the paper's whole signal (~1 d).
  bool resolved = false;
  double widest = 0;
  int fewest = 1 << 30;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    widest = std::max(widest, runs[i].drift_ci);
    fewest = std::min(fewest, runs[i].passes_used);
    for (std::size_t j = i + 1; j < runs.size(); ++j) {
      resolved = resolved || std::fabs(runs[i].drift - runs[j].drift) > std::hypot(runs[i].drift_ci, runs[j].drift_ci);
    }
  }
  if (!runs.empty() && (!resolved || !(widest < 0.5))) {
    file.AddContext(
        fmt::format("drift per pass at this size is noise: {} or more passes per row, 95 % "
                    "intervals up to +-{:.2f} d{}",
                    fewest, widest, resolved ? "" : ", every row within the others' intervals"));
  }
  if (!json_path.empty() && !file.Write(json_path)) return 2;
  return 0;
}
