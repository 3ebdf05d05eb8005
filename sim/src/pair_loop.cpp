// The one pair loop and the one wall loop, templates over the contact laws
// (contact_laws.h), instantiated once per law pair and chosen once per call by Dispatch.
//
// Determinism: every thread owns a force/torque buffer (n x 6); the pair rows and the wall
// entries are split among threads by a static schedule, so each buffer is summed in a fixed
// order, and the buffers are reduced in thread order. Same thread count -> bitwise the same
// result; other thread counts differ by round-off only.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include <omp.h>

#include "engine_internal.h"
#include "tumbler/sim/contact_laws.h"

namespace tumbler::sim::detail {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct OverlapCount {
  std::int64_t count = 0;
  double max_fraction = 0.0;
};

// Pair rows [row_begin, row_end) of the half list into buffer (f: [0, 3n), t: [3n, 6n)).
template <class Normal, class Tangential>
void PairRows(const Model& m, State& s, int row_begin, int row_end, double* buf,
              OverlapCount& warn) {
  const int n = s.n;
  const int nm = s.n_moving;
  double* bf = buf;
  double* bt = buf + 3 * static_cast<std::size_t>(n);
  const double* x = s.x.data();
  const double* v = s.v.data();
  const double* w = s.omega.data();
  const double* rad = s.radius.data();
  const double* im = s.inv_mass.data();
  const std::int32_t* start = s.pairs.start.data();
  const std::int32_t* partner = s.pairs.partner.data();
  double* zeta = Tangential::kHasHistory ? s.pairs.zeta.data() : nullptr;
  const typename Normal::Params np[2] = {Normal::Make(m.particle_particle),
                                         Normal::Make(m.particle_wall)};
  const typename Tangential::Params tp[2] = {Tangential::Make(m.particle_particle),
                                             Tangential::Make(m.particle_wall)};
  const double dt = m.dt;
  const double warn2 = 2.0 * m.overlap_warn_fraction;

  for (int i = row_begin; i < row_end; ++i) {
    const int k0 = start[i], k1 = start[i + 1];
    if (k0 == k1) continue;
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    const double vxi = v[3 * i], vyi = v[3 * i + 1], vzi = v[3 * i + 2];
    const double ri = rad[i], imi = im[i];
    double wxi = 0, wyi = 0, wzi = 0;
    if constexpr (Tangential::kHasHistory) {
      wxi = w[3 * i];
      wyi = w[3 * i + 1];
      wzi = w[3 * i + 2];
    }
    double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
    for (int k = k0; k < k1; ++k) {
      const int j = partner[k];
      const double dx = xi - x[3 * j], dy = yi - x[3 * j + 1], dz = zi - x[3 * j + 2];
      const double rj = rad[j];
      const double rs = ri + rj;
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= rs * rs) {
        if constexpr (Tangential::kHasHistory) {
          zeta[3 * k] = 0.0;
          zeta[3 * k + 1] = 0.0;
          zeta[3 * k + 2] = 0.0;
        }
        continue;
      }
      const double r = std::sqrt(r2);
      const double inv_r = 1.0 / r;
      const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
      const double delta = rs - r;
      const int kind = j >= nm ? 1 : 0;  // fixed partner: wall coefficients
      const double m_eff = 1.0 / (imi + im[j]);
      const double vrx = vxi - v[3 * j], vry = vyi - v[3 * j + 1], vrz = vzi - v[3 * j + 2];
      const double vn = vrx * nx + vry * ny + vrz * nz;
      const double fn = Normal::Evaluate(np[kind], delta, vn, m_eff);
      double fx = fn * nx, fy = fn * ny, fz = fn * nz;
      if (delta > warn2 * std::min(ri, rj)) [[unlikely]] {
        ++warn.count;
        warn.max_fraction = std::max(warn.max_fraction, delta / (2.0 * std::min(ri, rj)));
      }
      if constexpr (Tangential::kHasHistory) {
        // slip velocity of i on j at the contact: v_r - (v_r.n) n - (r_i w_i + r_j w_j) x n
        const double Wx = ri * wxi + rj * w[3 * j];
        const double Wy = ri * wyi + rj * w[3 * j + 1];
        const double Wz = ri * wzi + rj * w[3 * j + 2];
        const double nvec[3] = {nx, ny, nz};
        const double vt[3] = {vrx - vn * nx - (Wy * nz - Wz * ny),
                              vry - vn * ny - (Wz * nx - Wx * nz),
                              vrz - vn * nz - (Wx * ny - Wy * nx)};
        double ft[3];
        Tangential::Evaluate(tp[kind], nvec, vt, fn, dt, zeta + 3 * k, ft);
        fx += ft[0];
        fy += ft[1];
        fz += ft[2];
        // torque on i: -r_i n x F_t, on j: -r_j n x F_t
        const double cx = ny * ft[2] - nz * ft[1];
        const double cy = nz * ft[0] - nx * ft[2];
        const double cz = nx * ft[1] - ny * ft[0];
        txi -= ri * cx;
        tyi -= ri * cy;
        tzi -= ri * cz;
        bt[3 * j] -= rj * cx;
        bt[3 * j + 1] -= rj * cy;
        bt[3 * j + 2] -= rj * cz;
      }
      fxi += fx;
      fyi += fy;
      fzi += fz;
      bf[3 * j] -= fx;
      bf[3 * j + 1] -= fy;
      bf[3 * j + 2] -= fz;
    }
    bf[3 * i] += fxi;
    bf[3 * i + 1] += fyi;
    bf[3 * i + 2] += fzi;
    if constexpr (Tangential::kHasHistory) {
      bt[3 * i] += txi;
      bt[3 * i + 1] += tyi;
      bt[3 * i + 2] += tzi;
    }
  }
}

// Wall entries [e_begin, e_end).
template <class Normal, class Tangential>
void WallEntries(const Model& m, State& s, const WallPrimitive* prims, int e_begin, int e_end,
                 double* buf, OverlapCount& warn) {
  const int n = s.n;
  double* bf = buf;
  double* bt = buf + 3 * static_cast<std::size_t>(n);
  const double* x = s.x.data();
  const double* v = s.v.data();
  const double* w = s.omega.data();
  const double* rad = s.radius.data();
  const double* im = s.inv_mass.data();
  const std::int32_t* slot = s.wall_contacts.slot.data();
  const std::int32_t* prim = s.wall_contacts.primitive.data();
  double* zeta = Tangential::kHasHistory ? s.wall_contacts.zeta.data() : nullptr;
  const typename Normal::Params np = Normal::Make(m.particle_wall);
  const typename Tangential::Params tp = Tangential::Make(m.particle_wall);
  const double dt = m.dt;
  const double omega = m.omega;
  const double warn2 = 2.0 * m.overlap_warn_fraction;

  for (int e = e_begin; e < e_end; ++e) {
    const int i = slot[e];
    const WallPrimitive& wp = prims[prim[e]];
    const double* xi = x + 3 * i;
    double nvec[3];
    const double gap = WallGap(wp, xi, nvec);
    const double ri = rad[i];
    if (gap >= ri) {
      if constexpr (Tangential::kHasHistory) {
        zeta[3 * e] = 0.0;
        zeta[3 * e + 1] = 0.0;
        zeta[3 * e + 2] = 0.0;
      }
      continue;
    }
    const double nx = nvec[0], ny = nvec[1], nz = nvec[2];
    const double delta = ri - gap;
    // contact point on the wall and the wall's surface velocity omega z^ x c
    const double c0 = xi[0] - gap * nx, c1 = xi[1] - gap * ny;
    const double om = wp.rotates ? omega : 0.0;
    const double vrx = v[3 * i] + om * c1, vry = v[3 * i + 1] - om * c0, vrz = v[3 * i + 2];
    const double vn = vrx * nx + vry * ny + vrz * nz;
    const double m_eff = 1.0 / im[i];
    const double fn = Normal::Evaluate(np, delta, vn, m_eff);
    double fx = fn * nx, fy = fn * ny, fz = fn * nz;
    if (delta > warn2 * ri) [[unlikely]] {
      ++warn.count;
      warn.max_fraction = std::max(warn.max_fraction, delta / (2.0 * ri));
    }
    if constexpr (Tangential::kHasHistory) {
      const double Wx = ri * w[3 * i], Wy = ri * w[3 * i + 1], Wz = ri * w[3 * i + 2];
      const double vt[3] = {vrx - vn * nx - (Wy * nz - Wz * ny),
                            vry - vn * ny - (Wz * nx - Wx * nz),
                            vrz - vn * nz - (Wx * ny - Wy * nx)};
      double ft[3];
      Tangential::Evaluate(tp, nvec, vt, fn, dt, zeta + 3 * e, ft);
      fx += ft[0];
      fy += ft[1];
      fz += ft[2];
      bt[3 * i] -= ri * (ny * ft[2] - nz * ft[1]);
      bt[3 * i + 1] -= ri * (nz * ft[0] - nx * ft[2]);
      bt[3 * i + 2] -= ri * (nx * ft[1] - ny * ft[0]);
    }
    bf[3 * i] += fx;
    bf[3 * i + 1] += fy;
    bf[3 * i + 2] += fz;
  }
}

// Static split of [0, count) into `parts` contiguous chunks; chunk t.
inline void Chunk(int count, int parts, int t, int& begin, int& end) {
  const long long b = static_cast<long long>(count) * t / parts;
  const long long e = static_cast<long long>(count) * (t + 1) / parts;
  begin = static_cast<int>(b);
  end = static_cast<int>(e);
}

template <class Normal, class Tangential>
void Forces(const Model& m, State& s, const WallPrimitive* prims) {
  const int n = s.n;
  const int nm = s.n_moving;
  const int threads = std::max(1, m.execution.threads);
  const std::size_t stride = 6 * static_cast<std::size_t>(n);
  if (s.thread_force.size() != threads * stride) s.thread_force.assign(threads * stride, 0.0);
  const int n_wall = static_cast<int>(s.wall_contacts.slot.size());
  // Balance the pair rows by list entries, not by rows: split points on the row offsets.
  OverlapCount warn_total;
  double t_pair = 0.0, t_wall = 0.0, t_reduce = 0.0;
  const double gx = m.gravity.x(), gy = m.gravity.y(), gz = m.gravity.z();

#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int t = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    double* buf = s.thread_force.data() + t * stride;
    const auto c0 = Clock::now();
    std::fill(buf, buf + stride, 0.0);
    OverlapCount warn;
    // rows split so every thread gets about the same number of list entries
    const int entries = s.pairs.start[nm];
    int eb, ee;
    Chunk(entries, nt, t, eb, ee);
    const int rb = t == 0 ? 0
                          : static_cast<int>(std::lower_bound(s.pairs.start.begin(),
                                                              s.pairs.start.begin() + nm, eb) -
                                             s.pairs.start.begin());
    const int re = t == nt - 1 ? nm
                               : static_cast<int>(std::lower_bound(s.pairs.start.begin(),
                                                                   s.pairs.start.begin() + nm, ee) -
                                                  s.pairs.start.begin());
    PairRows<Normal, Tangential>(m, s, rb, re, buf, warn);
    const auto c1 = Clock::now();
    int wb, we;
    Chunk(n_wall, nt, t, wb, we);
    WallEntries<Normal, Tangential>(m, s, prims, wb, we, buf, warn);
    const auto c2 = Clock::now();
#pragma omp barrier
    const auto c3 = Clock::now();
    // reduce in thread order, add gravity
    int ib, ie;
    Chunk(n, nt, t, ib, ie);
    double* f = s.force.data();
    double* tq = s.torque.data();
    const double* base = s.thread_force.data();
    for (int i = ib; i < ie; ++i) {
      if (i >= nm) {
        for (int c = 0; c < 3; ++c) f[3 * i + c] = tq[3 * i + c] = 0.0;
        continue;
      }
      double f0 = base[3 * i], f1 = base[3 * i + 1], f2 = base[3 * i + 2];
      double t0 = base[3 * n + 3 * i], t1 = base[3 * n + 3 * i + 1], t2 = base[3 * n + 3 * i + 2];
      for (int b = 1; b < nt; ++b) {
        const double* bb = base + b * stride;
        f0 += bb[3 * i];
        f1 += bb[3 * i + 1];
        f2 += bb[3 * i + 2];
        t0 += bb[3 * n + 3 * i];
        t1 += bb[3 * n + 3 * i + 1];
        t2 += bb[3 * n + 3 * i + 2];
      }
      const double mass = 1.0 / s.inv_mass[i];
      f[3 * i] = f0 + mass * gx;
      f[3 * i + 1] = f1 + mass * gy;
      f[3 * i + 2] = f2 + mass * gz;
      tq[3 * i] = t0;
      tq[3 * i + 1] = t1;
      tq[3 * i + 2] = t2;
    }
    const auto c4 = Clock::now();
#pragma omp critical
    {
      warn_total.count += warn.count;
      warn_total.max_fraction = std::max(warn_total.max_fraction, warn.max_fraction);
      if (t == 0) {
        t_pair = Seconds(c0, c1);
        t_wall = Seconds(c1, c3);
        t_reduce = Seconds(c3, c4);
      }
      (void)c2;
    }
  }
  s.warnings.overlap += warn_total.count;
  s.warnings.max_overlap_fraction = std::max(s.warnings.max_overlap_fraction, warn_total.max_fraction);
  s.timing.pair += t_pair;
  s.timing.wall += t_wall;
  s.timing.integrate += t_reduce;
}

}  // namespace

void ContactForces(const Model& model, State& state, const WallPrimitive* prims, int) {
  // The one place a law pair is chosen; add a law = add a branch here.
  if (model.HasFriction())
    Forces<LinearSpringDashpot, CundallStrackSpring>(model, state, prims);
  else
    Forces<LinearSpringDashpot, Frictionless>(model, state, prims);
}

}  // namespace tumbler::sim::detail
