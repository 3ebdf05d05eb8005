// The cost of accuracy (issue 4, item 14): dt = t_c/10, /20, /50, /100 against
//  - the head-on restitution error (mean over 16 contact phases, and the worst phase),
//  - the energy drift of elastic frictionless beads in a box of planes over 0.05 s,
//  - a tumbler statistic: the dynamic angle of repose of a D = 4 cm sphere, f = 30 %,
//    30 rpm, Table I material (sim/free_surface.h FitFreeSurface after 0.25 s of rotation,
//    averaged over 0.1 s),
// and the CPU time of each (the machine is shared: CPU seconds, not wall seconds).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <span>

#include "dem_scene.h"
#include "tumbler/core/geometry.h"
#include "tumbler/sim/free_surface.h"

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
  State s = MakeState(m, {-(0.5 * kD + 0.5 * gap), 0, 0, 0.5 * kD + 0.5 * gap, 0, 0},
                      {v0, 0, 0, -v0, 0, 0});
  bool touched = false;
  for (int k = 0; k < 10000000; ++k) {
    Step(m, s);
    const double sep = (ById(s, s.x, 1) - ById(s, s.x, 0)).x();
    if (sep < kD) touched = true;
    else if (touched) break;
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
        const double r = std::hypot(s.x[3 * i] - s.x[3 * j], s.x[3 * i + 1] - s.x[3 * j + 1],
                                    s.x[3 * i + 2] - s.x[3 * j + 2]);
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

// Free-surface angle (degrees) in the slice |z| < 3d: the highest bead per 2d column in x,
// a least-squares line through the columns with |x| < 0.5 R.
// The dynamic angle of repose of the bed (deg), with the project's one free-surface fit
// (sim/free_surface.h: plane through the column tops of the central region). The state's slot
// order does not matter to it.
double ReposeAngle(const State& s, double D, double fill) {
  tumbler::FreeSurfaceOptions fo;
  fo.fill = fill;
  FreeSurfaceFitOptions o;
  o.tumbler = tumbler::Tumbler::Sphere(D).options();
  o.particle_diameter = kD;
  o.level = tumbler::SolveFreeSurface(tumbler::Tumbler::Sphere(D), fo).level;
  tumbler::FrameView f;
  f.position = std::span<const double>(s.x.data(), 3 * static_cast<std::size_t>(s.n_moving));
  const FreeSurfaceFit fit = FitFreeSurface(f, o);
  return std::fabs(fit.angle) * 180.0 / std::numbers::pi;
}

}  // namespace

int main() {
  std::printf("| dt | e realised (mean of 16 phases) | e error mean / worst | elastic box energy "
              "drift (0.05 s) | repose angle D=4cm 30rpm (deg) | CPU s: impacts / box / tumbler |\n");
  std::printf("|---|---|---|---|---|---|\n");
  const double D = 0.04;
  const int n = bench::BedCount(D, 0.30);
  const std::vector<double> bed = bench::SettledBed(D, n);
  for (int k : {10, 20, 50, 100}) {
    const double dt = kTc / k;
    bench::Clocks c0 = bench::Now();
    double sum = 0, worst = 0;
    for (int p = 0; p < 16; ++p) {
      const double e = HeadOnE(0.87, dt, (p + 0.5) / 16);
      sum += e;
      worst = std::max(worst, std::fabs(e - 0.87) / 0.87);
    }
    const double mean = sum / 16;
    bench::Clocks c1 = bench::Now();
    const double drift = BoxEnergyDrift(dt);
    bench::Clocks c2 = bench::Now();
    Model m = bench::SphereModel(D, n, dt);
    m.gravity = Eigen::Vector3d(0, -9.81, 0);
    m.omega = 30.0 * 2 * std::numbers::pi / 60.0;
    ValidateModel(m);
    State s = MakeState(m, bed);
    StepN(m, s, static_cast<std::int64_t>(std::lround(0.25 / dt)));
    double angle = 0;
    for (int q = 0; q < 10; ++q) {
      StepN(m, s, static_cast<std::int64_t>(std::lround(0.01 / dt)));
      angle += ReposeAngle(s, D, 0.30) / 10;
    }
    bench::Clocks c3 = bench::Now();
    std::printf("| t_c/%d = %.1e s | %.5f | %.3f %% / %.3f %% | %.2e | %.1f | %.1f / %.1f / %.1f |\n",
                k, dt, mean, 100 * std::fabs(mean - 0.87) / 0.87, 100 * worst, drift, angle,
                c1.cpu - c0.cpu, c2.cpu - c1.cpu, c3.cpu - c2.cpu);
    std::fflush(stdout);
  }
  return 0;
}
