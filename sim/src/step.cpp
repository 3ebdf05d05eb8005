// Velocity-Verlet stepping, state construction and the observables of step.h.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>

#include <omp.h>

#include "engine_internal.h"
#include "pair_loop.h"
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
  s.thread_force.assign(static_cast<std::size_t>(threads - 1) * 6 * n, 0.0);
  s.thread_rows.clear();
  s.thread_foreign.clear();
  s.thread_rows_rebuild = -1;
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

namespace {

// Static split of [0, count) into `parts` contiguous chunks; chunk t.
inline void Chunk(int count, int parts, int t, int& begin, int& end) {
  begin = static_cast<int>(static_cast<long long>(count) * t / parts);
  end = static_cast<int>(static_cast<long long>(count) * (t + 1) / parts);
}

struct StepTimes {
  double integrate = 0.0, neighbor = 0.0, pair = 0.0, wall = 0.0;
};

// Scratch buffers for `threads` threads; (re)allocated zero when the count or n changed.
void EnsureScratch(const Model& m, State& s) {
  const int threads = std::max(1, m.execution.threads);
  const std::size_t need = static_cast<std::size_t>(threads - 1) * 6 * s.n;
  if (s.thread_force.size() != need) {
    s.thread_force.assign(need, 0.0);
    s.thread_rows_rebuild = -1;
  }
}

// Serial, after every list rebuild (cheap: one pass over the list): the rows of each of nt
// threads (about the same number of list entries each) and, for every thread but the last,
// the sorted slots outside its own that its rows write to. The scratch holds zeros here.
void UpdateOwnership(State& s, int nt) {
  if (s.thread_rows_rebuild == s.rebuilds && static_cast<int>(s.thread_rows.size()) == nt + 1)
    return;
  const int nm = s.n_moving;
  const std::int32_t* start = s.pairs.start.data();
  s.thread_rows.assign(nt + 1, 0);
  for (int t = 1; t < nt; ++t) {
    int eb, ee;
    Chunk(start[nm], nt, t, eb, ee);
    s.thread_rows[t] = static_cast<int>(std::lower_bound(start, start + nm, eb) - start);
  }
  s.thread_rows[nt] = nm;
  s.thread_foreign.assign(nt - 1, {});
  std::vector<std::uint8_t> mark;
  for (int t = 0; t + 1 < nt; ++t) {
    const int own_end = s.thread_rows[t + 1];
    mark.assign(s.n, 0);
    for (int k = start[s.thread_rows[t]]; k < start[own_end]; ++k) {
      const int j = s.pairs.partner[k];
      if (j >= own_end) mark[j] = 1;
    }
    std::vector<std::int32_t>& f = s.thread_foreign[t];
    for (int j = own_end; j < s.n; ++j)
      if (mark[j]) f.push_back(j);
  }
  s.thread_rows_rebuild = s.rebuilds;
}

// Slots owned by thread t of nt: [begin, end).
inline void Owned(const State& s, int t, int nt, int& begin, int& end) {
  begin = s.thread_rows[t];
  end = t == nt - 1 ? s.n : s.thread_rows[t + 1];
}

// Velocity Verlet on the moving slots [begin, end): with `close`, the closing half kick of the
// step that ends (forces of the new positions); with `open`, then the opening half kick and the
// drift of the next step, returning the largest squared displacement since the last rebuild
// (0 without `open`).
template <bool close, bool open>
double KickDrift(State& s, int begin, int end, double half, double dt) {
  double* x = s.x.data();
  double* v = s.v.data();
  double* w = s.omega.data();
  const double* f = s.force.data();
  const double* tq = s.torque.data();
  const double* im = s.inv_mass.data();
  const double* ii = s.inv_inertia.data();
  const double* xb = s.x_at_build.data();
  double local = 0.0;
  for (int i = begin; i < end; ++i) {
    const double a = half * im[i], b = half * ii[i];
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      const int k = 3 * i + c;
      if constexpr (close) {
        v[k] += a * f[k];
        w[k] += b * tq[k];
      }
      if constexpr (open) {
        v[k] += a * f[k];
        w[k] += b * tq[k];
        x[k] += dt * v[k];
        const double d = x[k] - xb[k];
        d2 += d * d;
      }
    }
    local = std::max(local, d2);
  }
  return local;
}

// What ForcePhase does to the thread's slots after the forces: nothing (forces only), the
// closing half kick v += F dt/2m, w += T dt/2I (the last step of a call), or that kick followed
// by the next step's opening half kick and drift in the same pass (same operations in the same
// order as two passes: the same bits), which returns the largest squared displacement since the
// last rebuild among the thread's slots in *max_d2.
enum class Kick { kNone, kClose, kCloseOpen };

// The body of one force evaluation, run by every thread t of nt inside a parallel region
// (or alone). Each thread starts the force/torque of its own slots at m g, 0, sums its pair
// rows and its slots' wall entries; after a barrier it adds, in thread order, what earlier
// threads wrote for its slots into their scratch (zeroing that scratch again) and applies `kick`
// to its moving slots.
// Timing (thread 0's clock): pair = its pair rows plus the wait at the barrier for the
// others, wall = its wall entries, integrate = the reduction and the kick.

template <class Normal, class Tangential>
void ForcePhase(const Model& m, State& s, const WallPrimitive* prims, int t, int nt, Kick kick,
                detail::OverlapCount& warn, StepTimes* times, double* max_d2 = nullptr) {
  using Clock = std::chrono::steady_clock;
  const int n = s.n;
  const int nm = s.n_moving;
  const std::size_t n3 = 3 * static_cast<std::size_t>(n);
  const auto c0 = Clock::now();
  int ob, oe;
  Owned(s, t, nt, ob, oe);
  const int rb = s.thread_rows[t], re = s.thread_rows[t + 1];
  double* f = s.force.data();
  double* tq = s.torque.data();
  {
    const double gx = m.gravity.x(), gy = m.gravity.y(), gz = m.gravity.z();
    const double* im = s.inv_mass.data();
    for (int i = ob; i < std::min(oe, nm); ++i) {
      const double mass = 1.0 / im[i];
      f[3 * i] = mass * gx;
      f[3 * i + 1] = mass * gy;
      f[3 * i + 2] = mass * gz;
    }
    if (oe > nm) std::fill(f + 3 * static_cast<std::size_t>(std::max(ob, nm)), f + 3 * oe, 0.0);
    std::fill(tq + 3 * static_cast<std::size_t>(ob), tq + 3 * static_cast<std::size_t>(oe), 0.0);
  }
  double* sf = f;
  double* st = tq;
  if (t + 1 < nt) {
    sf = s.thread_force.data() + t * 2 * n3;
    st = sf + n3;
  }
  detail::PairRows<Normal, Tangential>(m, s, rb, re, oe, f, tq, sf, st, warn);
  const auto c1 = Clock::now();
  {
    const std::int32_t* slot = s.wall_contacts.slot.data();
    const int ne = static_cast<int>(s.wall_contacts.slot.size());
    const int wb = static_cast<int>(std::lower_bound(slot, slot + ne, rb) - slot);
    const int we = static_cast<int>(std::lower_bound(slot, slot + ne, re) - slot);
    detail::WallEntries<Normal, Tangential>(m, s, prims, wb, we, f, tq, warn);
  }
  const auto c2 = Clock::now();
  if (nt > 1) {
#pragma omp barrier
  }
  const auto c3 = Clock::now();
  for (int b = 0; b < t; ++b) {
    const std::vector<std::int32_t>& fl = s.thread_foreign[b];
    double* bf = s.thread_force.data() + b * 2 * n3;
    double* bt = bf + n3;
    for (auto it = std::lower_bound(fl.begin(), fl.end(), ob); it != fl.end() && *it < oe; ++it) {
      const std::size_t j = 3 * static_cast<std::size_t>(*it);
      for (int c = 0; c < 3; ++c) {
        f[j + c] += bf[j + c];
        tq[j + c] += bt[j + c];
        bf[j + c] = 0.0;
        bt[j + c] = 0.0;
      }
    }
  }
  if (kick == Kick::kClose) KickDrift<true, false>(s, ob, std::min(oe, nm), 0.5 * m.dt, m.dt);
  if (kick == Kick::kCloseOpen)
    *max_d2 = KickDrift<true, true>(s, ob, std::min(oe, nm), 0.5 * m.dt, m.dt);
  if (t == 0 && times) {
    const auto c4 = Clock::now();
    times->pair += std::chrono::duration<double>((c1 - c0) + (c3 - c2)).count();
    times->wall += std::chrono::duration<double>(c2 - c1).count();
    times->integrate += std::chrono::duration<double>(c4 - c3).count();
  }
}

void MergeWarnings(State& s, const detail::OverlapCount& w) {
  s.warnings.overlap += w.count;
  s.warnings.max_overlap_fraction = std::max(s.warnings.max_overlap_fraction, w.max_fraction);
}

template <class Normal, class Tangential>
void ForcesOnly(const Model& m, State& s, const WallPrimitive* prims) {
  EnsureScratch(m, s);
  const int threads = std::max(1, m.execution.threads);
  UpdateOwnership(s, threads);
  detail::OverlapCount total;
  StepTimes times;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int nt = omp_get_num_threads();
    if (nt != threads) {  // OpenMP gave fewer threads (a limit, nesting): own slots anew
#pragma omp single
      UpdateOwnership(s, nt);
    }
    detail::OverlapCount warn;
    ForcePhase<Normal, Tangential>(m, s, prims, omp_get_thread_num(), nt, Kick::kNone, warn, &times);
#pragma omp critical
    {
      total.count += warn.count;
      total.max_fraction = std::max(total.max_fraction, warn.max_fraction);
    }
  }
  MergeWarnings(s, total);
  s.timing.pair += times.pair;
  s.timing.wall += times.wall;
  s.timing.integrate += times.integrate;
}

// `steps` velocity-Verlet steps in ONE parallel region (no fork and join per step). Each step:
// the threads publish their largest displacement; the master advances the clocks, moves the
// fixed particles and rebuilds the lists when some particle moved more than skin/2; then every
// thread computes the forces of its slots and kicks them (ForcePhase). Between two steps of the
// call the closing kick and the next opening kick and drift are one pass; the last step ends
// with the closing kick, so v and w are full-step values on return.
// Timing (thread 0's clock): integrate = the kicks and drifts, the wait for the others'
// displacements and the master's bookkeeping; neighbor = the rebuilds.
template <class Normal, class Tangential>
void StepsImpl(const Model& m, State& s, const WallPrimitive* prims, int n_prims,
               std::int64_t steps) {
  using Clock = std::chrono::steady_clock;
  EnsureScratch(m, s);
  const int threads = std::max(1, m.execution.threads);
  UpdateOwnership(s, threads);
  const double dt = m.dt;
  const double half = 0.5 * dt;
  const double limit2 = 0.25 * m.skin * m.skin;
  detail::OverlapCount total;
  StepTimes times;
  double max_d2 = 0.0;  // shared: largest displacement of this step (reset by the master)
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int t = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    if (nt != threads) {  // OpenMP gave fewer threads (a limit, nesting): own slots anew
#pragma omp single
      UpdateOwnership(s, nt);
    }
    detail::OverlapCount warn;
    auto c0 = Clock::now();
    // the first step's opening half kick and drift of the thread's own moving slots
    double local = KickDrift<false, true>(s, s.thread_rows[t], s.thread_rows[t + 1], half, dt);
    for (std::int64_t step = 0; step < steps; ++step) {
      if (nt > 1) {
#pragma omp critical
        max_d2 = std::max(max_d2, local);
#pragma omp barrier
      } else {
        max_d2 = local;
      }
#pragma omp master
      {
        s.wall_angle += m.omega * dt;
        s.time += dt;
        ++s.step;
        if (s.n > s.n_moving) {
          detail::PlaceFixed(m, s);
          const double* x = s.x.data();
          const double* xb = s.x_at_build.data();
          for (int i = s.n_moving; i < s.n; ++i) {
            double d2 = 0.0;
            for (int c = 0; c < 3; ++c) {
              const double d = x[3 * i + c] - xb[3 * i + c];
              d2 += d * d;
            }
            max_d2 = std::max(max_d2, d2);
          }
        }
        const auto c2 = Clock::now();
        times.integrate += std::chrono::duration<double>(c2 - c0).count();
        if (max_d2 > limit2) {
          detail::RebuildLists(m, s, prims, n_prims, detail::SortDue(m, s));
          UpdateOwnership(s, nt);
          times.neighbor += std::chrono::duration<double>(Clock::now() - c2).count();
        }
        max_d2 = 0.0;
      }
      if (nt > 1) {
#pragma omp barrier
      }
      const Kick kick = step + 1 < steps ? Kick::kCloseOpen : Kick::kClose;
      ForcePhase<Normal, Tangential>(m, s, prims, t, nt, kick, warn, &times, &local);
      c0 = Clock::now();
    }
    if (nt > 1) {
#pragma omp critical
      {
        total.count += warn.count;
        total.max_fraction = std::max(total.max_fraction, warn.max_fraction);
      }
    } else {
      total = warn;
    }
  }
  MergeWarnings(s, total);
  s.timing.pair += times.pair;
  s.timing.wall += times.wall;
  s.timing.integrate += times.integrate;
  s.timing.neighbor += times.neighbor;
}

bool ListsMissing(const Model& m, const State& s) {
  return s.pairs.start.size() != static_cast<std::size_t>(s.n) + 1 ||
         (m.HasFriction() && s.pairs.zeta.size() != 3 * s.pairs.partner.size()) ||
         s.x_at_build.size() != s.x.size();
}

}  // namespace

namespace {

// THE one place a law pair is chosen (another law = another branch here): calls
// body.template operator()<Normal, Tangential>() with the model's laws.
template <class Body>
void WithLaws(const Model& m, Body&& body) {
  if (!m.HasFriction())
    body.template operator()<LinearSpringDashpot, Frictionless>();
  else if (m.tangential_law == TangentialLaw::kSlipDirection)
    body.template operator()<LinearSpringDashpot, SlipDirectionSpring>();
  else
    body.template operator()<LinearSpringDashpot, CundallStrackSpring>();
}

}  // namespace

void ComputeForces(const Model& m, State& s) {
  WallPrimitive prims[kMaxPrimitives];
  const int np = BuildPrimitives(m, prims);
  if (ListsMissing(m, s)) {
    const auto t0 = std::chrono::steady_clock::now();
    detail::RebuildLists(m, s, prims, np, true);
    s.timing.neighbor += Seconds(t0, std::chrono::steady_clock::now());
  }
  WithLaws(m, [&]<class Normal, class Tangential>() { ForcesOnly<Normal, Tangential>(m, s, prims); });
  s.forces_valid = true;
}

void StepN(const Model& m, State& s, std::int64_t steps) {
  if (steps <= 0) return;
  if (!s.forces_valid || ListsMissing(m, s)) ComputeForces(m, s);
  WallPrimitive prims[kMaxPrimitives];
  const int np = BuildPrimitives(m, prims);
  WithLaws(m, [&]<class Normal, class Tangential>() {
    StepsImpl<Normal, Tangential>(m, s, prims, np, steps);
  });
}

void Step(const Model& m, State& s) { StepN(m, s, 1); }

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
