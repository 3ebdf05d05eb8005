#pragma once
// Synthetic bead paths with a known truth for the observer tests: a bead at the wall of a
// sphere in solid-body rotation through the bed arc |phi| < phi_b(z) (phi from the downward
// vertical, increasing with omega > 0: p = (rho sin phi, -rho cos phi, z)), then a straight
// jump along the free-surface chord (a "flowing layer" pass of prescribed length t_fl) to the
// other end of the bed arc at z' = z + dz(z), and so on. Beside it, the observer tests' fixture:
// a sphere's ObserverContext, a set of beads (paths + species) and the frames fed from them.
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tumbler/core/geometry.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim::synthetic {

struct Segment {
  bool stay = true;
  double t0 = 0, t1 = 0;
  double z = 0, rho = 0, phi0 = 0;                                             // stay: phi(t) = phi0 + omega (t - t0)
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), p1 = Eigen::Vector3d::Zero();  // flow: p0 -> p1
};

struct Path {
  std::vector<Segment> seg;
  double omega = 0;
  // Position and velocity at t (within the path's time span).
  void At(double t, Eigen::Vector3d* p, Eigen::Vector3d* v) const {
    for (const Segment& s : seg) {
      if (t < s.t0 || t >= s.t1) continue;
      if (s.stay) {
        const double phi = s.phi0 + omega * (t - s.t0);
        *p = Eigen::Vector3d(s.rho * std::sin(phi), -s.rho * std::cos(phi), s.z);
        *v = Eigen::Vector3d(-omega * p->y(), omega * p->x(), 0.0);
      } else {
        const double a = (t - s.t0) / (s.t1 - s.t0);
        *p = s.p0 + a * (s.p1 - s.p0);
        *v = (s.p1 - s.p0) / (s.t1 - s.t0);
      }
      return;
    }
    *p = seg.back().stay ? Eigen::Vector3d(0, 0, seg.back().z) : seg.back().p1;
    *v = Eigen::Vector3d::Zero();
  }
  // Stays that start after t = 0 (the observers cannot see the start of the first one).
  std::vector<const Segment*> CompleteStays(double t_end) const {
    std::vector<const Segment*> out;
    for (const Segment& s : seg)
      if (s.stay && s.t0 > 0 && s.t1 < t_end) out.push_back(&s);
    return out;
  }
};

// wall_gap: distance of the bead centre from the sphere wall (R - |p|), m; level: h, m.
inline Path MakePath(double R, double level, double omega, double z0, double phi_start, double wall_gap, double t_fl,
                     const std::function<double(double)>& dz, double t_end) {
  Path path;
  path.omega = omega;
  auto rho_of = [&](double z) { return std::sqrt((R - wall_gap) * (R - wall_gap) - z * z); };
  auto phib_of = [&](double z) { return std::acos(-level / rho_of(z)); };
  double t = 0, z = z0, phi = phi_start;
  while (t < t_end) {
    Segment s;
    s.stay = true;
    s.t0 = t;
    s.z = z;
    s.rho = rho_of(z);
    s.phi0 = phi;
    s.t1 = t + (phib_of(z) - phi) / omega;
    path.seg.push_back(s);
    const double phib = phib_of(z);
    Segment f;
    f.stay = false;
    f.t0 = s.t1;
    f.t1 = s.t1 + t_fl;
    f.p0 = Eigen::Vector3d(s.rho * std::sin(phib), -s.rho * std::cos(phib), z);
    const double z2 = z + dz(z);
    const double rho2 = rho_of(z2), phib2 = phib_of(z2);
    f.p1 = Eigen::Vector3d(rho2 * std::sin(-phib2), -rho2 * std::cos(-phib2), z2);
    path.seg.push_back(f);
    t = f.t1;
    z = z2;
    phi = -phib2;
  }
  return path;
}

// The observers' view of a sphere of radius R, filled to `fill` with beads of diameter d,
// turning at 30 rpm (omega = pi rad/s, T = 2 s); engine dt 1e-5 s; tracer id or -1.
inline ObserverContext SphereContext(double R, double d, double fill, int tracer = -1) {
  TumblerKeys k;
  k.tumbler.shape = TumblerShape::kSphere;
  k.tumbler.diameter = 2 * R;
  k.fill = fill;
  k.rpm = 30.0;
  k.particle_diameter = d;
  return ObserverContext::FromKeys(k, 1e-5, tracer >= 0 ? std::vector<int>{tracer} : std::vector<int>{});
}

// Beads moved by hand: bead i follows paths[i] and has species[i] (sim/fill.h: kSpeciesWall for
// a fixed wall bead, which the observers must not count).
struct Beads {
  std::vector<Path> paths;
  std::vector<std::int32_t> species;
  void Add(Path p, std::int32_t sp) {
    paths.push_back(std::move(p));
    species.push_back(sp);
  }
};

// Feeds obs the frames t = 0, dt, 2 dt, ... <= t_end: positions, species and (unless
// with_velocity is false: an imported dump without velocities) the paths' velocities.
inline void Feed(Observer& obs, const Beads& b, double dt, double t_end, bool with_velocity = true) {
  const std::size_t n = b.paths.size();
  std::vector<double> x(3 * n), v(3 * n);
  for (double t = 0; t <= t_end; t += dt) {
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Vector3d p, u;
      b.paths[i].At(t, &p, &u);
      for (int a = 0; a < 3; ++a) x[3 * i + a] = p[a], v[3 * i + a] = u[a];
    }
    ObservedFrame f;
    f.time = t;
    f.frame.time = t;
    f.frame.position = x;
    if (with_velocity) f.frame.velocity = v;
    f.frame.species = b.species;
    obs.Observe(f);
  }
}

}  // namespace tumbler::sim::synthetic
