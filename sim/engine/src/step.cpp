// Velocity-Verlet stepping, state construction and the observables of step.h.
#include "tumbler/sim/step.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>
#include <omp.h>

#include "block_claims.h"
#include "engine_internal.h"
#include "pair_loop.h"
#include "simd_pack.h"
#include "tumbler/core/error.h"

namespace tumbler::sim {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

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
  s.blocks = {};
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
  if (x.size() != n3) throw InputError(fmt::format("MakeState: x: expected {} values (n x 3), got {}", n3, x.size()));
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
  if (s.n != m.n || s.id.size() != n || s.x.size() != 3 * n || s.v.size() != 3 * n || s.omega.size() != 3 * n ||
      s.force.size() != 3 * n || s.torque.size() != 3 * n || s.x_at_build.size() != 3 * n ||
      s.pairs.start.size() != n + 1)
    throw InputError(fmt::format("checkpoint: state arrays do not fit the model ({} particles)", n));
  std::vector<std::uint8_t> seen(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const int id = s.id[k];
    if (id < 0 || id >= m.n || seen[id]) throw InputError("checkpoint: id: expected a permutation of the particle ids");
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
  // Two slots (six components, three SSE2 packs) at a time: every component gets the operations
  // of the plain loop below, in its order, so the bits are the same.
  using simd::Double2;
  int i = begin;
  for (; i + 1 < end; i += 2) {
    const double a0 = half * im[i], a1 = half * im[i + 1];
    const double b0 = half * ii[i], b1 = half * ii[i + 1];
    const Double2 a[3] = {Double2(a0), Double2(_mm_set_pd(a1, a0)), Double2(a1)};
    const Double2 b[3] = {Double2(b0), Double2(_mm_set_pd(b1, b0)), Double2(b1)};
    double sq[6];
    for (int p = 0; p < 3; ++p) {
      const int k = 3 * i + 2 * p;
      Double2 vk = Double2::Load(v + k), wk = Double2::Load(w + k);
      const Double2 fk = Double2::Load(f + k), tk = Double2::Load(tq + k);
      if constexpr (close) {
        vk += a[p] * fk;
        wk += b[p] * tk;
      }
      if constexpr (open) {
        vk += a[p] * fk;
        wk += b[p] * tk;
        const Double2 xk = Double2::Load(x + k) + dt * vk;
        xk.Store(x + k);
        const Double2 d = xk - Double2::Load(xb + k);
        (d * d).Store(sq + 2 * p);
      }
      vk.Store(v + k);
      wk.Store(w + k);
    }
    if constexpr (open) {
      local = std::max(local, (sq[0] + sq[1]) + sq[2]);
      local = std::max(local, (sq[3] + sq[4]) + sq[5]);
    }
  }
  for (; i < end; ++i) {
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

// What follows the forces of a block's slots: nothing (forces only), the closing half kick
// v += F dt/2m, w += T dt/2I (the last step of a call), or that kick followed by the next step's
// opening half kick and drift in the same pass (the same operations in the same order as two
// passes: the same bits).
enum class Kick { kNone, kClose, kCloseOpen };

// The forces of block b's rows and of its slots' wall entries: its slots' force starts at m g
// (fixed slots: 0) and their torque at 0, its scratch rows at 0 (neighbor.h ForceBlocks).
// Adds the time of the wall entries to *wall_s (when not null).
template <class Normal, class Tangential>
void BlockForces(const Model& m, State& s, const WallPrimitive* prims, int b, detail::OverlapCount& warn,
                 double* wall_s) {
  ForceBlocks& fb = s.blocks;
  const int rb = fb.rows[b], re = fb.rows[b + 1];
  const int own_end = b + 1 == fb.count() ? s.n : re;
  double* f = s.force.data();
  double* tq = s.torque.data();
  {
    const double gx = m.gravity.x(), gy = m.gravity.y(), gz = m.gravity.z();
    const double* im = s.inv_mass.data();
    for (int i = rb; i < re; ++i) {
      const double mass = 1.0 / im[i];
      f[3 * i] = mass * gx;
      f[3 * i + 1] = mass * gy;
      f[3 * i + 2] = mass * gz;
    }
    std::fill(f + 3 * static_cast<std::size_t>(re), f + 3 * static_cast<std::size_t>(own_end), 0.0);
    std::fill(tq + 3 * static_cast<std::size_t>(rb), tq + 3 * static_cast<std::size_t>(own_end), 0.0);
    std::fill(fb.scratch.begin() + 6 * static_cast<std::size_t>(fb.scratch_begin[b]),
              fb.scratch.begin() + 6 * static_cast<std::size_t>(fb.scratch_begin[b + 1]), 0.0);
  }
  detail::PairRows<Normal, Tangential>(m, s, rb, re, own_end, f, tq, fb.scratch.data(), fb.scratch_row.data(), warn);
  const auto c1 = wall_s ? Clock::now() : Clock::time_point();
  detail::WallEntries<Normal, Tangential>(m, s, prims, fb.wall_begin[b], fb.wall_begin[b + 1], f, tq, warn);
  if (wall_s) *wall_s += Seconds(c1, Clock::now());
}

// After every block's forces: adds the scratch rows of other blocks into block b's slots (in
// block order) and applies `kick` to its moving slots; returns the largest squared displacement
// since the last rebuild (kCloseOpen; else 0).
double FoldAndKick(const Model& m, State& s, int b, Kick kick) {
  const ForceBlocks& fb = s.blocks;
  double* f = s.force.data();
  double* tq = s.torque.data();
  const double* scratch = fb.scratch.data();
  for (int g = fb.fold_begin[b]; g < fb.fold_begin[b + 1]; ++g) {
    const std::size_t j = 3 * static_cast<std::size_t>(fb.fold_slot[g]);
    const double* r = scratch + 6 * static_cast<std::size_t>(fb.fold_row[g]);
    for (int c = 0; c < 3; ++c) {
      f[j + c] += r[c];
      tq[j + c] += r[3 + c];
    }
  }
  const int rb = fb.rows[b], re = fb.rows[b + 1];
  if (kick == Kick::kClose) KickDrift<true, false>(s, rb, re, 0.5 * m.dt, m.dt);
  if (kick == Kick::kCloseOpen) return KickDrift<true, true>(s, rb, re, 0.5 * m.dt, m.dt);
  return 0.0;
}

void MergeWarnings(State& s, const detail::OverlapCount& w) {
  s.warnings.overlap += w.count;
  s.warnings.max_overlap_fraction = std::max(s.warnings.max_overlap_fraction, w.max_fraction);
}

void AddWarnings(detail::OverlapCount& total, const detail::OverlapCount& w) {
  total.count += w.count;
  total.max_fraction = std::max(total.max_fraction, w.max_fraction);
}

// One largest displacement per thread, each on its own cache line.
struct alignas(64) PaddedMax {
  double value = 0.0;
};

template <class Normal, class Tangential>
void ForcesOnly(const Model& m, State& s, const WallPrimitive* prims) {
  detail::BuildForceBlocks(s);
  const int threads = std::max(1, m.execution.threads);
  detail::BlockClaims claims;
  claims.Reset(s.blocks.count());
  detail::OverlapCount total;
  StepTimes times;
  const auto c0 = Clock::now();
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    detail::OverlapCount warn;
    std::vector<int> mine;
    claims.Take(t, nt, 1, mine,
                [&](int b) { BlockForces<Normal, Tangential>(m, s, prims, b, warn, t == 0 ? &times.wall : nullptr); });
    if (nt > 1) {
#pragma omp barrier
    }
    mine.clear();
    claims.Take(t, nt, 2, mine, [&](int b) { FoldAndKick(m, s, b, Kick::kNone); });
#pragma omp critical
    AddWarnings(total, warn);
  }
  MergeWarnings(s, total);
  s.timing.pair += Seconds(c0, Clock::now()) - times.wall;
  s.timing.wall += times.wall;
}

// `steps` velocity-Verlet steps in ONE parallel region (no fork and join per step). Each step:
// the threads take force blocks (BlockClaims) and compute their forces; after a barrier they
// take blocks again, fold the scratch rows into them and kick their slots (between two steps of
// the call the closing kick and the next opening kick and drift are one pass; the last step
// ends with the closing kick, so v and w are full-step values on return); after a second barrier
// every thread knows the largest displacement, and the master advances the clocks, moves the
// fixed particles and rebuilds the lists when some particle moved more than skin/2 (the others
// wait for it only then, or when there are fixed particles). Two barriers a step.
// Timing (thread 0's clock): pair = its blocks' pair rows and the wait for the other threads'
// blocks; wall = its blocks' wall entries; integrate = the folds, kicks and drifts, the wait for
// the other threads' kicks and the master's bookkeeping; neighbor = the rebuilds.
template <class Normal, class Tangential>
void StepsImpl(const Model& m, State& s, const WallPrimitive* prims, int n_prims, std::int64_t steps) {
  detail::BuildForceBlocks(s);
  const int threads = std::max(1, m.execution.threads);
  detail::BlockClaims claims;
  claims.Reset(s.blocks.count());
  std::vector<PaddedMax> moved(threads);  // each thread's largest squared displacement
  const double dt = m.dt;
  const double half = 0.5 * dt;
  const double limit2 = 0.25 * m.skin * m.skin;
  const bool fixed = s.n > s.n_moving;
  detail::OverlapCount total;
  StepTimes times;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int t = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    detail::OverlapCount warn;
    std::vector<int> mine;
    mine.reserve(s.blocks.count());
    auto c0 = Clock::now();
    {  // the first step's opening half kick and drift, any split of the moving slots
      int begin, end;
      Chunk(s.n_moving, nt, t, begin, end);
      moved[t].value = KickDrift<false, true>(s, begin, end, half, dt);
    }
    for (std::int64_t step = 0; step < steps; ++step) {
      if (nt > 1) {
#pragma omp barrier
      }
      double max_d2 = 0.0;
      for (int u = 0; u < nt; ++u) max_d2 = std::max(max_d2, moved[u].value);
      const bool rebuild = max_d2 > limit2;  // the same in every thread
#pragma omp master
      {
        s.wall_angle += m.omega * dt;
        s.time += dt;
        ++s.step;
        if (fixed) {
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
        times.integrate += Seconds(c0, c2);
        if (max_d2 > limit2) {
          detail::RebuildLists(m, s, prims, n_prims, detail::SortDue(m, s));
          detail::BuildForceBlocks(s);
          claims.Reset(s.blocks.count());
          times.neighbor += Seconds(c2, Clock::now());
        }
      }
      // the others read what the master changed (fixed particles, lists) only after it
      if (nt > 1 && (fixed || rebuild)) {
#pragma omp barrier
      }
      const auto c1 = Clock::now();
      const double wall_before = times.wall;
      mine.clear();
      claims.Take(t, nt, 2 * step + 1, mine, [&](int b) {
        BlockForces<Normal, Tangential>(m, s, prims, b, warn, t == 0 ? &times.wall : nullptr);
      });
      if (nt > 1) {
#pragma omp barrier
      }
      c0 = Clock::now();
      if (t == 0) times.pair += Seconds(c1, c0) - (times.wall - wall_before);
      const Kick kick = step + 1 < steps ? Kick::kCloseOpen : Kick::kClose;
      double local = 0.0;
      mine.clear();
      claims.Take(t, nt, 2 * step + 2, mine, [&](int b) { local = std::max(local, FoldAndKick(m, s, b, kick)); });
      moved[t].value = local;
    }
    if (t == 0) times.integrate += Seconds(c0, Clock::now());
#pragma omp critical
    AddWarnings(total, warn);
  }
  MergeWarnings(s, total);
  s.timing.pair += times.pair;
  s.timing.wall += times.wall;
  s.timing.integrate += times.integrate;
  s.timing.neighbor += times.neighbor;
}

bool ListsMissing(const Model& m, const State& s) {
  return s.pairs.start.size() != static_cast<std::size_t>(s.n) + 1 ||
         (m.HasFriction() && s.pairs.zeta.size() != 3 * s.pairs.partner.size()) || s.x_at_build.size() != s.x.size();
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
  WithLaws(m, [&]<class Normal, class Tangential>() { StepsImpl<Normal, Tangential>(m, s, prims, np, steps); });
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
    for (std::size_t c = 0; c < comps; ++c) out[comps * s.id[slot] + c] = per_slot[comps * slot + c];
  return out;
}

Eigen::Vector3d ById(const State& s, const std::vector<double>& per_slot, int id) {
  const int slot = s.slot_of[id];
  return {per_slot[3 * slot], per_slot[3 * slot + 1], per_slot[3 * slot + 2]};
}

}  // namespace tumbler::sim
