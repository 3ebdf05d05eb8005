// Velocity-Verlet stepping, state construction and the observables of step.h.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>

#include "engine_internal.h"
#include "tumbler/core/error.h"
#include "tumbler/sim/step.h"

namespace tumbler::sim {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void FillDerived(const Model& m, State& s) {
  const int n = s.n;
  s.slot_of.assign(n, 0);
  s.radius.resize(n);
  s.inv_mass.resize(n);
  s.inv_inertia.resize(n);
  s.x_ref.assign(3 * static_cast<std::size_t>(n), 0.0);
  for (int slot = 0; slot < n; ++slot) {
    const int id = s.id[slot];
    s.slot_of[id] = slot;
    s.radius[slot] = m.radius[id];
    s.inv_mass[slot] = m.fixed[id] ? 0.0 : m.inv_mass[id];
    s.inv_inertia[slot] = m.fixed[id] ? 0.0 : m.inv_inertia[id];
    if (m.fixed[id])
      for (int c = 0; c < 3; ++c) s.x_ref[3 * slot + c] = m.x_ref[3 * id + c];
  }
  const int threads = std::max(1, m.execution.threads);
  s.thread_force.assign(static_cast<std::size_t>(threads) * 6 * n, 0.0);
}

}  // namespace

namespace detail {

void PlaceFixed(const Model& m, State& s) {
  const double c = std::cos(s.wall_angle), sn = std::sin(s.wall_angle);
  const double om = m.omega;
  for (int i = s.n_moving; i < s.n; ++i) {
    const double* r = &s.x_ref[3 * i];
    double* x = &s.x[3 * i];
    x[0] = c * r[0] - sn * r[1];
    x[1] = sn * r[0] + c * r[1];
    x[2] = r[2];
    s.v[3 * i] = -om * x[1];
    s.v[3 * i + 1] = om * x[0];
    s.v[3 * i + 2] = 0.0;
    s.omega[3 * i] = 0.0;
    s.omega[3 * i + 1] = 0.0;
    s.omega[3 * i + 2] = om;
  }
}

}  // namespace detail

State MakeState(const Model& m, const std::vector<double>& x, const std::vector<double>& v,
                const std::vector<double>& w) {
  const std::size_t n3 = 3 * static_cast<std::size_t>(m.n);
  if (x.size() != n3)
    throw InputError(fmt::format("MakeState: x: expected {} values (n x 3), got {}", n3, x.size()));
  if (!v.empty() && v.size() != n3)
    throw InputError(fmt::format("MakeState: v: expected {} values (n x 3), got {}", n3, v.size()));
  if (!w.empty() && w.size() != n3)
    throw InputError(fmt::format("MakeState: w: expected {} values (n x 3), got {}", n3, w.size()));
  State s;
  s.n = m.n;
  s.id.reserve(m.n);
  for (int i = 0; i < m.n; ++i)
    if (!m.fixed[i]) s.id.push_back(i);
  s.n_moving = static_cast<int>(s.id.size());
  for (int i = 0; i < m.n; ++i)
    if (m.fixed[i]) s.id.push_back(i);
  FillDerived(m, s);
  s.x.resize(n3);
  s.v.assign(n3, 0.0);
  s.omega.assign(n3, 0.0);
  s.force.assign(n3, 0.0);
  s.torque.assign(n3, 0.0);
  for (int slot = 0; slot < m.n; ++slot) {
    const int id = s.id[slot];
    for (int c = 0; c < 3; ++c) {
      s.x[3 * slot + c] = x[3 * id + c];
      if (!v.empty()) s.v[3 * slot + c] = v[3 * id + c];
      if (!w.empty()) s.omega[3 * slot + c] = w[3 * id + c];
    }
  }
  detail::PlaceFixed(m, s);
  ComputeForces(m, s);  // first call builds the lists
  return s;
}

void RestoreDerived(const Model& m, State& s) {
  const std::size_t n = static_cast<std::size_t>(m.n);
  if (s.n != m.n || s.id.size() != n || s.x.size() != 3 * n || s.v.size() != 3 * n ||
      s.omega.size() != 3 * n || s.force.size() != 3 * n || s.torque.size() != 3 * n ||
      s.x_at_build.size() != 3 * n || s.pairs.start.size() != n + 1)
    throw InputError(fmt::format("checkpoint: state arrays do not fit the model ({} particles)", n));
  std::vector<std::uint8_t> seen(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const int id = s.id[k];
    if (id < 0 || id >= m.n || seen[id])
      throw InputError("checkpoint: id: expected a permutation of the particle ids");
    seen[id] = 1;
  }
  FillDerived(m, s);
}

void ComputeForces(const Model& m, State& s) {
  WallPrimitive prims[kMaxPrimitives];
  const int np = BuildPrimitives(m, prims);
  const bool no_lists = s.pairs.start.size() != static_cast<std::size_t>(s.n) + 1;
  const bool need_history = m.HasFriction() && s.pairs.zeta.size() != 3 * s.pairs.partner.size();
  if (no_lists || need_history) {
    const auto t0 = Clock::now();
    detail::RebuildLists(m, s, prims, np, true);
    s.timing.neighbor += Seconds(t0, Clock::now());
  }
  detail::ContactForces(m, s, prims, np);
  s.forces_valid = true;
}

void Step(const Model& m, State& s) {
  if (!s.forces_valid) ComputeForces(m, s);
  WallPrimitive prims[kMaxPrimitives];
  const int np = BuildPrimitives(m, prims);
  const double dt = m.dt;
  const double half = 0.5 * dt;
  const int nm = s.n_moving;
  const int threads = std::max(1, m.execution.threads);
  double* x = s.x.data();
  double* v = s.v.data();
  double* w = s.omega.data();
  const double* f = s.force.data();
  const double* tq = s.torque.data();
  const double* im = s.inv_mass.data();
  const double* ii = s.inv_inertia.data();
  const double* xb = s.x_at_build.data();

  const auto t0 = Clock::now();
  double max_d2 = 0.0;
#pragma omp parallel for num_threads(threads) if (threads > 1) schedule(static) reduction(max : max_d2)
  for (int i = 0; i < nm; ++i) {
    const double a = half * im[i], b = half * ii[i];
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      const int k = 3 * i + c;
      v[k] += a * f[k];
      w[k] += b * tq[k];
      x[k] += dt * v[k];
      const double d = x[k] - xb[k];
      d2 += d * d;
    }
    max_d2 = std::max(max_d2, d2);
  }
  s.wall_angle += m.omega * dt;
  s.time += dt;
  ++s.step;
  if (s.n > nm) {
    detail::PlaceFixed(m, s);
    for (int i = nm; i < s.n; ++i) {
      double d2 = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double d = x[3 * i + c] - xb[3 * i + c];
        d2 += d * d;
      }
      max_d2 = std::max(max_d2, d2);
    }
  }
  const auto t1 = Clock::now();
  s.timing.integrate += Seconds(t0, t1);

  if (max_d2 > 0.25 * m.skin * m.skin) {
    detail::RebuildLists(m, s, prims, np, detail::SortDue(m, s));
    // the arrays may have been permuted
    x = s.x.data();
    v = s.v.data();
    w = s.omega.data();
    f = s.force.data();
    tq = s.torque.data();
    im = s.inv_mass.data();
    ii = s.inv_inertia.data();
    s.timing.neighbor += Seconds(t1, Clock::now());
  }

  detail::ContactForces(m, s, prims, np);

  const auto t2 = Clock::now();
#pragma omp parallel for num_threads(threads) if (threads > 1) schedule(static)
  for (int i = 0; i < nm; ++i) {
    const double a = half * im[i], b = half * ii[i];
    for (int c = 0; c < 3; ++c) {
      const int k = 3 * i + c;
      v[k] += a * f[k];
      w[k] += b * tq[k];
    }
  }
  s.timing.integrate += Seconds(t2, Clock::now());
}

void StepN(const Model& m, State& s, std::int64_t steps) {
  for (std::int64_t k = 0; k < steps; ++k) Step(m, s);
}

double KineticEnergy(const Model&, const State& s) {
  double e = 0.0;
  for (int i = 0; i < s.n_moving; ++i) {
    const double m = 1.0 / s.inv_mass[i];
    const double I = 1.0 / s.inv_inertia[i];
    double v2 = 0.0, w2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      v2 += s.v[3 * i + c] * s.v[3 * i + c];
      w2 += s.omega[3 * i + c] * s.omega[3 * i + c];
    }
    e += 0.5 * m * v2 + 0.5 * I * w2;
  }
  return e;
}

Eigen::Vector3d Momentum(const Model&, const State& s) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < s.n_moving; ++i) {
    const double m = 1.0 / s.inv_mass[i];
    for (int c = 0; c < 3; ++c) p[c] += m * s.v[3 * i + c];
  }
  return p;
}

std::int64_t CountContacts(const Model& m, const State& s) {
  std::int64_t count = 0;
  for (int i = 0; i < s.n_moving; ++i)
    for (int k = s.pairs.start[i]; k < s.pairs.start[i + 1]; ++k) {
      const int j = s.pairs.partner[k];
      double r2 = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double d = s.x[3 * i + c] - s.x[3 * j + c];
        r2 += d * d;
      }
      const double rs = s.radius[i] + s.radius[j];
      count += r2 < rs * rs ? 1 : 0;
    }
  WallPrimitive prims[kMaxPrimitives];
  BuildPrimitives(m, prims);
  for (std::size_t e = 0; e < s.wall_contacts.slot.size(); ++e) {
    const int i = s.wall_contacts.slot[e];
    double n[3];
    count += WallGap(prims[s.wall_contacts.primitive[e]], &s.x[3 * i], n) < s.radius[i] ? 1 : 0;
  }
  return count;
}

std::vector<double> GatherById(const State& s, const std::vector<double>& per_slot) {
  std::vector<double> out(per_slot.size());
  if (s.n == 0) return out;
  const std::size_t comps = per_slot.size() / static_cast<std::size_t>(s.n);
  for (int slot = 0; slot < s.n; ++slot)
    for (std::size_t c = 0; c < comps; ++c)
      out[comps * s.id[slot] + c] = per_slot[comps * slot + c];
  return out;
}

Eigen::Vector3d ById(const State& s, const std::vector<double>& per_slot, int id) {
  const int slot = s.slot_of[id];
  return {per_slot[3 * slot], per_slot[3 * slot + 1], per_slot[3 * slot + 2]};
}

}  // namespace tumbler::sim
