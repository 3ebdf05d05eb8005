#pragma once
// The one pair loop and the one wall loop (internal): templates over the contact laws
// (contact_laws.h), instantiated once per law pair; step.cpp chooses the pair once per call.
// No virtual calls, no allocation, no "which effect" branches inside: the tangential law's
// kHasHistory removes the slip velocity, the torques and the history at compile time.
//
// The rows run block by block (neighbor.h ForceBlocks): a block writes the forces of the slots it
// owns straight into state.force/torque and those of slots other blocks own into its scratch
// rows, which the owners add in block order once all blocks ran (step.cpp): threads never race
// and every sum has an order fixed by the list alone.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "engine_internal.h"
#include "simd_pack.h"
#include "tumbler/sim/contact_laws.h"

namespace tumbler::sim::detail {

struct OverlapCount {
  std::int64_t count = 0;
  double max_fraction = 0.0;
};

// Touching pairs of the half list, gathered for one evaluation pass (structure of arrays, so
// the laws run on two independent contacts per SSE2 instruction, without a branch). Filled in
// list order; scattered back in the same order.
inline constexpr int kBatch = 64;
struct ContactBatch {
  int n = 0;
  std::int32_t k[kBatch], i[kBatch], j[kBatch], kind[kBatch];
  // in: centre difference x_i - x_j, its square length, radii, relative velocity v_i - v_j,
  // W = r_i w_i + r_j w_j, 1/m_i + 1/m_j, history
  double dx[kBatch], dy[kBatch], dz[kBatch], r2[kBatch], ri[kBatch], rj[kBatch];
  double vx[kBatch], vy[kBatch], vz[kBatch], wx[kBatch], wy[kBatch], wz[kBatch];
  double im_sum[kBatch], z0[kBatch], z1[kBatch], z2[kBatch];
  // out: force on i, n x F_t (the torques are -r n x F_t), overlap
  double fx[kBatch], fy[kBatch], fz[kBatch], cx[kBatch], cy[kBatch], cz[kBatch], delta[kBatch];
};

// One lane of plain doubles (the packs' own are in simd_pack.h).
inline double LoadLanes(const double* p, double) { return *p; }
inline void StoreLanes(double* p, double v) { *p = v; }

// The laws on the contact(s) of the batch at q: one (T = double) or two (T = Double2) lanes,
// all of one kind (parameters np, tp). The same operations in the same order as on one contact.
template <class Normal, class Tangential, class T>
inline void EvaluateLanes(ContactBatch& b, int q, const typename Normal::Params& np,
                          const typename Tangential::Params& tp, double dt) {
  const auto L = [q](const double* a) { return LoadLanes(a + q, T()); };
  const auto S = [q](double* a, T v) { StoreLanes(a + q, v); };
  const T r = Sqrt(L(b.r2));
  const T inv_r = 1.0 / r;
  const T nx = L(b.dx) * inv_r, ny = L(b.dy) * inv_r, nz = L(b.dz) * inv_r;
  const T rs = L(b.ri) + L(b.rj);
  const T delta = rs - r;
  const T m_eff = 1.0 / L(b.im_sum);
  const T vrx = L(b.vx), vry = L(b.vy), vrz = L(b.vz);
  const T vn = vrx * nx + vry * ny + vrz * nz;
  const T fn = Normal::Evaluate(np, delta, vn, m_eff);
  T fx = fn * nx, fy = fn * ny, fz = fn * nz;
  if constexpr (Tangential::kHasHistory) {
    // slip velocity of i on j at the contact: v_r - (v_r.n) n - (r_i w_i + r_j w_j) x n
    const T Wx = L(b.wx), Wy = L(b.wy), Wz = L(b.wz);
    const T nvec[3] = {nx, ny, nz};
    const T vt[3] = {vrx - vn * nx - (Wy * nz - Wz * ny), vry - vn * ny - (Wz * nx - Wx * nz),
                     vrz - vn * nz - (Wx * ny - Wy * nx)};
    T zeta[3] = {L(b.z0), L(b.z1), L(b.z2)};
    T ft[3];
    Tangential::Evaluate(tp, nvec, vt, fn, dt, zeta, ft);
    S(b.z0, zeta[0]);
    S(b.z1, zeta[1]);
    S(b.z2, zeta[2]);
    fx += ft[0];
    fy += ft[1];
    fz += ft[2];
    S(b.cx, ny * ft[2] - nz * ft[1]);
    S(b.cy, nz * ft[0] - nx * ft[2]);
    S(b.cz, nx * ft[1] - ny * ft[0]);
  }
  S(b.fx, fx);
  S(b.fy, fy);
  S(b.fz, fz);
  S(b.delta, delta);
}

// The laws on the batch from its start, four contacts at a time, up to the first four not all
// of one kind; returns how many it evaluated (pair_kernel_avx2.cpp: call only where the processor
// has AVX2). Instantiated for the law pairs of step.cpp's WithLaws.
template <class Normal, class Tangential>
int EvaluateBatchAvx2(ContactBatch& b, const typename Normal::Params* np, const typename Tangential::Params* tp,
                      double dt);

// The laws on every contact of the batch: four at a time with AVX2 (`avx2`), then two at a time
// where both are of one kind, then one.
template <class Normal, class Tangential>
inline void EvaluateBatch(ContactBatch& b, const typename Normal::Params* np, const typename Tangential::Params* tp,
                          double dt, bool avx2) {
  const int nb = b.n;
  int q = avx2 ? EvaluateBatchAvx2<Normal, Tangential>(b, np, tp, dt) : 0;
  for (; q + 1 < nb; q += 2) {
    const int k0 = b.kind[q], k1 = b.kind[q + 1];
    if (k0 == k1) [[likely]] {
      EvaluateLanes<Normal, Tangential, simd::Double2>(b, q, np[k0], tp[k0], dt);
    } else {
      EvaluateLanes<Normal, Tangential, double>(b, q, np[k0], tp[k0], dt);
      EvaluateLanes<Normal, Tangential, double>(b, q + 1, np[k1], tp[k1], dt);
    }
  }
  if (q < nb) EvaluateLanes<Normal, Tangential, double>(b, q, np[b.kind[q]], tp[b.kind[q]], dt);
}

// Pair rows [row_begin, row_end) of the half list: partner slots j < own_end into (bf, bt), the
// others into their scratch rows (6 doubles: force, torque) of `scratch`, entry k's row being
// scratch_row[k].
// Per batch of touching pairs: the entries are sorted into touching and not without a branch
// (about half touch, in no pattern a predictor could learn); the touching ones' data are
// gathered; the laws run on them two at a time (EvaluateBatch); their forces are added in list
// order, so every sum has the order of a plain loop over the rows and the result has the same
// bits as one (measured: the same position hashes in bench/dem_throughput; at D = 8 cm on one
// core SSE2 lanes were 12-14 % faster than the plain loop, AVX2 lanes a further 5-22 %).
template <class Normal, class Tangential>
void PairRows(const Model& m, State& s, int row_begin, int row_end, int own_end, double* bf, double* bt,
              double* scratch, const std::int32_t* scratch_row, OverlapCount& warn) {
  constexpr bool kHistory = Tangential::kHasHistory;
  const int nm = s.n_moving;
  const double* x = s.x.data();
  const double* v = s.v.data();
  const double* w = s.omega.data();
  const double* rad = s.radius.data();
  const double* im = s.inv_mass.data();
  const std::int32_t* start = s.pairs.start.data();
  const std::int32_t* partner = s.pairs.partner.data();
  double* zeta = kHistory ? s.pairs.zeta.data() : nullptr;
  const typename Normal::Params np[2] = {Normal::Make(m.particle_particle), Normal::Make(m.particle_wall)};
  const typename Tangential::Params tp[2] = {Tangential::Make(m.particle_particle), Tangential::Make(m.particle_wall)};
  const double dt = m.dt;
  const double warn2 = 2.0 * m.overlap_warn_fraction;
  static const bool cpu_avx2 = __builtin_cpu_supports("avx2");  // a property of the processor
  const bool avx2 = cpu_avx2 && m.execution.avx2;

  ContactBatch b;
  std::int32_t apart[kBatch];
  // the row whose force and torque sums are open (flushed when the next row's contact comes)
  int row = -1;
  double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
  auto flush_row = [&] {
    if (row < 0) return;
    bf[3 * row] += fxi;
    bf[3 * row + 1] += fyi;
    bf[3 * row + 2] += fzi;
    if constexpr (kHistory) {
      bt[3 * row] += txi;
      bt[3 * row + 1] += tyi;
      bt[3 * row + 2] += tzi;
    }
  };
  auto forget_apart = [&](int na) {  // contact lost: the spring is forgotten (most are 0)
    if constexpr (kHistory)
      for (int a = 0; a < na; ++a) {
        double* z = zeta + 3 * apart[a];
        if (z[0] != 0.0 || z[1] != 0.0 || z[2] != 0.0) z[0] = z[1] = z[2] = 0.0;
      }
  };
  auto run_batch = [&] {
    const int nb = b.n;
    for (int q = 0; q < nb; ++q) {  // gather
      const int i = b.i[q], j = b.j[q];
      b.ri[q] = rad[i];
      b.rj[q] = rad[j];
      b.vx[q] = v[3 * i] - v[3 * j];
      b.vy[q] = v[3 * i + 1] - v[3 * j + 1];
      b.vz[q] = v[3 * i + 2] - v[3 * j + 2];
      b.im_sum[q] = im[i] + im[j];
      b.kind[q] = j >= nm ? 1 : 0;  // fixed partner: wall coefficients
      if constexpr (kHistory) {
        const double ri = b.ri[q], rj = b.rj[q];
        b.wx[q] = ri * w[3 * i] + rj * w[3 * j];
        b.wy[q] = ri * w[3 * i + 1] + rj * w[3 * j + 1];
        b.wz[q] = ri * w[3 * i + 2] + rj * w[3 * j + 2];
        const double* z = zeta + 3 * b.k[q];
        b.z0[q] = z[0];
        b.z1[q] = z[1];
        b.z2[q] = z[2];
      }
    }
    EvaluateBatch<Normal, Tangential>(b, np, tp, dt, avx2);
    for (int q = 0; q < nb; ++q) {  // scatter, in list order
      const int i = b.i[q], j = b.j[q];
      if (i != row) {
        flush_row();
        row = i;
        fxi = fyi = fzi = txi = tyi = tzi = 0;
      }
      const double ri = b.ri[q], rj = b.rj[q];
      if (b.delta[q] > warn2 * std::min(ri, rj)) [[unlikely]] {
        ++warn.count;
        warn.max_fraction = std::max(warn.max_fraction, b.delta[q] / (2.0 * std::min(ri, rj)));
      }
      const bool mine = j < own_end;
      double* fj = mine ? bf + 3 * j : scratch + 6 * scratch_row[b.k[q]];
      const double fx = b.fx[q], fy = b.fy[q], fz = b.fz[q];
      if constexpr (kHistory) {
        double* tj = mine ? bt + 3 * j : fj + 3;
        const double cx = b.cx[q], cy = b.cy[q], cz = b.cz[q];
        txi -= ri * cx;
        tyi -= ri * cy;
        tzi -= ri * cz;
        tj[0] -= rj * cx;
        tj[1] -= rj * cy;
        tj[2] -= rj * cz;
        double* z = zeta + 3 * b.k[q];
        z[0] = b.z0[q];
        z[1] = b.z1[q];
        z[2] = b.z2[q];
      }
      fxi += fx;
      fyi += fy;
      fzi += fz;
      fj[0] -= fx;
      fj[1] -= fy;
      fj[2] -= fz;
    }
    b.n = 0;
  };

  // The sort into touching and not. Its counters and pointers are its own locals (never seen by
  // the lambdas), so they stay in registers across the stores into the batch.
  const double* const xs = x;
  const double* const rads = rad;
  const std::int32_t* const partners = partner;
  const std::int32_t* const starts = start;
  std::int32_t* const apart_k = apart;
  int nt = 0, na = 0;
  for (int i = row_begin; i < row_end; ++i) {
    const int k0 = starts[i], k1 = starts[i + 1];
    const double xi = xs[3 * i], yi = xs[3 * i + 1], zi = xs[3 * i + 2];
    const double ri = rads[i];
    for (int k = k0; k < k1; ++k) {
      const int j = partners[k];
      const double dx = xi - xs[3 * j], dy = yi - xs[3 * j + 1], dz = zi - xs[3 * j + 2];
      const double rs = ri + rads[j];
      const double r2 = dx * dx + dy * dy + dz * dz;
      const bool touch = r2 < rs * rs;
      b.k[nt] = k;
      b.i[nt] = i;
      b.j[nt] = j;
      b.dx[nt] = dx;
      b.dy[nt] = dy;
      b.dz[nt] = dz;
      b.r2[nt] = r2;
      apart_k[na] = k;
      nt += touch;
      na += !touch;
      if (nt == kBatch) {
        b.n = nt;
        run_batch();
        nt = 0;
      }
      if (na == kBatch) {
        forget_apart(na);
        na = 0;
      }
    }
  }
  b.n = nt;
  run_batch();
  forget_apart(na);
  flush_row();
}

// Wall entries [e_begin, e_end) (their slots are owned by the caller: straight into bf, bt).
template <class Normal, class Tangential>
void WallEntries(const Model& m, State& s, const WallPrimitive* prims, int e_begin, int e_end, double* bf, double* bt,
                 OverlapCount& warn) {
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
      const double vt[3] = {vrx - vn * nx - (Wy * nz - Wz * ny), vry - vn * ny - (Wz * nx - Wx * nz),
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

}  // namespace tumbler::sim::detail
