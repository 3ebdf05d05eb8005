#pragma once
// The one pair loop and the one wall loop (internal): templates over the contact laws
// (contact_laws.h), instantiated once per law pair; step.cpp chooses the pair once per call.
// No virtual calls, no allocation, no "which effect" branches inside: the tangential law's
// kHasHistory removes the slip velocity, the torques and the history at compile time.
//
// Threads own slot ranges (step.cpp): a thread writes the forces of the slots it owns straight
// into state.force/torque (bf, bt) and those of partners owned by a later thread into its own
// scratch (sf, st, (n x 3) each, zero outside what it writes), which the owner adds in thread
// order after a barrier: threads never race and every sum has a fixed order.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "engine_internal.h"
#include "tumbler/sim/contact_laws.h"

namespace tumbler::sim::detail {

struct OverlapCount {
  std::int64_t count = 0;
  double max_fraction = 0.0;
};

// Pair rows [row_begin, row_end) of the half list: partner slots j < own_end into (bf, bt),
// the others into (sf, st) (pass sf = bf, st = bt and own_end = n for a single thread).
template <class Normal, class Tangential>
void PairRows(const Model& m, State& s, int row_begin, int row_end, int own_end, double* bf,
              double* bt, double* sf, double* st, OverlapCount& warn) {
  const int nm = s.n_moving;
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
          // contact lost: the spring is forgotten (read first: most entries are already 0)
          double* z = zeta + 3 * k;
          if (z[0] != 0.0 || z[1] != 0.0 || z[2] != 0.0) z[0] = z[1] = z[2] = 0.0;
        }
        continue;
      }
      const double r = std::sqrt(r2);
      const double inv_r = 1.0 / r;
      const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
      const double delta = rs - r;
      const int kind = j >= nm ? 1 : 0;  // fixed partner: wall coefficients
      const bool mine = j < own_end;
      double* fj = (mine ? bf : sf) + 3 * j;
      double* tj = (mine ? bt : st) + 3 * j;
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
        tj[0] -= rj * cx;
        tj[1] -= rj * cy;
        tj[2] -= rj * cz;
      }
      fxi += fx;
      fyi += fy;
      fzi += fz;
      fj[0] -= fx;
      fj[1] -= fy;
      fj[2] -= fz;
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

// Wall entries [e_begin, e_end) (their slots are owned by the caller: straight into bf, bt).
template <class Normal, class Tangential>
void WallEntries(const Model& m, State& s, const WallPrimitive* prims, int e_begin, int e_end,
                 double* bf, double* bt, OverlapCount& warn) {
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

}  // namespace tumbler::sim::detail
