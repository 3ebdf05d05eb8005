#pragma once
// A settled bed in a rotating sphere, built directly through the engine API (no scene file),
// for the DEM benchmarks: Table I material (d = 2 mm, rho = 1308 kg/m^3, mu = 0.7, e = 0.87,
// t_c = 1e-4 s -> k_n from appendix B, k_s = 2/7 k_n), like the peers' decks.
// Fill: N = round(f phi V / V_bead) with phi = 0.6 on a jittered cubic lattice (spacing 1.1 d)
// from the bottom up, settled under gravity with a heavily damped contact (e = 0.3, dt =
// t_c/20) for 0.15 s; the settled positions are cached in /tmp so reruns skip the settling.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <sys/resource.h>

#include "tumbler/sim/contact_params.h"
#include "tumbler/sim/model.h"
#include "tumbler/sim/state.h"
#include "tumbler/sim/step.h"

namespace bench {

using namespace tumbler::sim;

constexpr double kD = 0.002, kRho = 1308.0, kTc = 1e-4;

inline double BeadMass() { return kRho * std::numbers::pi * kD * kD * kD / 6.0; }

inline ContactCoefficients Coefficients(double m_eff, double tc, double e, double mu) {
  const NormalPair n = NormalFromCollision(m_eff, tc, e);  // appendix B (contact_params.h)
  ContactCoefficients c;
  c.k_n = n.stiffness;
  c.gamma_n = n.damping;
  c.k_s = 2.0 / 7.0 * c.k_n;
  c.mu = mu;
  return c;
}

// The rotating sphere of diameter D with N beads; omega = 0 (set it to rotate).
inline Model SphereModel(double D, int n, double dt, double e = 0.87, double mu = 0.7, double tc = kTc) {
  Model m;
  m.particle_particle = Coefficients(0.5 * BeadMass(), tc, e, mu);
  m.particle_wall = Coefficients(BeadMass(), tc, e, mu);
  Wall w;
  w.geometry = WallGeometry::kSphere;
  w.radius = 0.5 * D;
  m.walls.push_back(w);
  m.container = 0;
  m.dt = dt;
  m.skin = 0.2 * kD;
  for (int i = 0; i < n; ++i) AddSphere(m, kD, kRho);
  return m;
}

inline int BedCount(double D, double fill, double phi = 0.6) {
  const double V = std::numbers::pi * D * D * D / 6.0;
  const double Vb = std::numbers::pi * kD * kD * kD / 6.0;
  return static_cast<int>(std::lround(fill * phi * V / Vb));
}

inline std::vector<double> Lattice(double R, int n, unsigned seed) {
  const double a = 1.1 * kD;
  std::vector<std::array<double, 3>> sites;
  const int k = static_cast<int>(R / a) + 1;
  for (int ix = -k; ix <= k; ++ix)
    for (int iy = -k; iy <= k; ++iy)
      for (int iz = -k; iz <= k; ++iz) {
        const double p[3] = {ix * a, iy * a, iz * a};
        if (std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) < R - 0.6 * kD) sites.push_back({p[0], p[1], p[2]});
      }
  std::stable_sort(sites.begin(), sites.end(), [](const auto& u, const auto& v) { return u[1] < v[1]; });
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> j(-0.04 * kD, 0.04 * kD);
  std::vector<double> x;
  for (int i = 0; i < n && i < static_cast<int>(sites.size()); ++i)
    for (int c = 0; c < 3; ++c) x.push_back(sites[i][c] + j(rng));
  return x;
}

// Settled positions (n x 3, id order) of a bed of n beads in the sphere D (cached).
inline std::vector<double> SettledBed(double D, int n) {
  const std::string cache = "/tmp/tumbler_bench_bed_D" + std::to_string(static_cast<int>(std::lround(D * 1000))) +
                            "mm_n" + std::to_string(n) + ".bin";
  std::vector<double> x(3 * static_cast<std::size_t>(n));
  {
    std::ifstream in(cache, std::ios::binary);
    if (in.read(reinterpret_cast<char*>(x.data()), x.size() * sizeof(double))) return x;
  }
  std::fprintf(stderr, "settling %d beads in D = %.0f cm (cached in %s) ...\n", n, D * 100, cache.c_str());
  Model m = SphereModel(D, n, kTc / 20, 0.3, 0.7);
  ValidateModel(m);
  State s = MakeState(m, Lattice(0.5 * D, n, 1));
  StepN(m, s, static_cast<std::int64_t>(0.15 / m.dt));
  x = GatherById(s, s.x);
  std::ofstream out(cache, std::ios::binary);
  out.write(reinterpret_cast<const char*>(x.data()), x.size() * sizeof(double));
  return x;
}

struct Clocks {
  double wall = 0.0;  // s
  double cpu = 0.0;   // s, process CPU time (all threads)
};
inline Clocks Now() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  const double cpu = u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec + 1e-6 * u.ru_stime.tv_usec;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  return {wall, cpu};
}

// CPU seconds of one engine step (1 thread) of the settled bed in the sphere D at f = 30 %
// (D = 4 cm: the main job's sample tumbler, 1440 beads), dt = t_c/10, rotating at 30 rpm: the
// reference the observers' and the renderer's costs are set against.
inline double EngineStepCpuSeconds(double D, int steps = 200) {
  const int n = BedCount(D, 0.30);
  Model m = SphereModel(D, n, kTc / 10);
  m.gravity = Eigen::Vector3d(0, -9.81, 0);
  m.omega = 30.0 * 2 * std::numbers::pi / 60.0;
  m.execution.threads = 1;
  ValidateModel(m);
  State s = MakeState(m, SettledBed(D, n));
  StepN(m, s, 20);
  const double c0 = Now().cpu;
  StepN(m, s, steps);
  return (Now().cpu - c0) / steps;
}

inline double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

}  // namespace bench
