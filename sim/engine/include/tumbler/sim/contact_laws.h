#pragma once
// Contact laws as small value types (HOOMD habit): each has a Params built once from the
// Model's ContactCoefficients and a static, inline Evaluate. The ONE pair loop (sim/engine/src/pair_loop.h)
// and the wall loop are templates over a (normal law, tangential law) pair, instantiated once
// per model when Step dispatches: no virtual calls and no "which effect" branches inside the
// loops. A second law (e.g. Hertz) is one more struct here plus one dispatch line.
#include <cmath>

#include "tumbler/sim/model.h"

namespace tumbler::sim {

// The laws are templates over their number type T: double, or the engine's pack of two doubles
// (sim/engine/src/simd_pack.h), with which the pair loop evaluates two contacts at once. They are written
// without branches (both sides computed, one chosen by Select): each lane gives the same bits
// as the same law on plain doubles. The helpers below are the plain-double forms.
inline double Sqrt(double x) { return std::sqrt(x); }
inline double Abs(double x) { return std::fabs(x); }
inline double Min(double a, double b) { return std::fmin(a, b); }
inline double Select(bool c, double a, double b) { return c ? a : b; }

// F_n = k_n delta - 2 gamma_n m_eff v_n (appendix B). v_n = (v_i - v_j) . n with n from j to
// i, so v_n < 0 while approaching. Returns the force on i along n, N (positive: repulsive; no
// clamp, as LIGGGHTS hooke/stiffness without limitForce).
struct LinearSpringDashpot {
  struct Params {
    double k_n = 0.0;          // N/m
    double two_gamma_n = 0.0;  // 2 gamma_n, 1/s
  };
  static Params Make(const ContactCoefficients& c) { return {c.k_n, 2.0 * c.gamma_n}; }
  template <class T>
  static T Evaluate(const Params& p, T delta, T v_n, T m_eff) {
    return p.k_n * delta - p.two_gamma_n * m_eff * v_n;
  }
};

// The tangential history of both spring laws, one step on: zeta is turned into the present
// tangent plane (its normal part removed, its length kept) and the slip v_t dt is added.
template <class T>
inline void AdvanceHistory(const T n[3], const T vt[3], double dt, T zeta[3]) {
  const T z0 = zeta[0], z1 = zeta[1], z2 = zeta[2];
  const T old2 = z0 * z0 + z1 * z1 + z2 * z2;
  const T zn = z0 * n[0] + z1 * n[1] + z2 * n[2];
  const T y0 = z0 - zn * n[0], y1 = z1 - zn * n[1], y2 = z2 - zn * n[2];
  const T new2 = y0 * y0 + y1 * y1 + y2 * y2;
  const T s = Sqrt(old2 / new2);  // used only where old2, new2 > 0
  const T u0 = y0 * s, u1 = y1 * s, u2 = y2 * s;
  const auto turn = old2 > 0.0, keep_length = new2 > 0.0;
  zeta[0] = Select(turn, Select(keep_length, u0, y0), z0) + vt[0] * dt;
  zeta[1] = Select(turn, Select(keep_length, u1, y1), z1) + vt[1] * dt;
  zeta[2] = Select(turn, Select(keep_length, u2, y2), z2) + vt[2] * dt;
}

// Cundall-Strack tangential spring with history zeta (m), capped by Coulomb (LIGGGHTS
// `tangential history`, tangential_damping off):
//   zeta <- zeta - (zeta . n) n, rescaled to its previous length   (contact plane turned)
//   zeta <- zeta + v_t dt                                           (v_t: slip velocity of i on j)
//   F_t = -k_s zeta;  if |F_t| > mu |F_n|: F_t <- F_t mu |F_n| / |F_t|, zeta <- -F_t / k_s.
struct CundallStrackSpring {
  static constexpr bool kHasHistory = true;
  struct Params {
    double k_s = 0.0;  // N/m
    double mu = 0.0;
  };
  static Params Make(const ContactCoefficients& c) { return {c.k_s, c.mu}; }
  // n: unit normal (j to i); vt: tangential slip velocity at the contact, m/s; f_n: normal
  // force, N; zeta: history in/out, m; ft: tangential force on i, N.
  template <class T>
  static void Evaluate(const Params& p, const T n[3], const T vt[3], T f_n, double dt, T zeta[3], T ft[3]) {
    AdvanceHistory(n, vt, dt, zeta);
    const T f0 = -p.k_s * zeta[0], f1 = -p.k_s * zeta[1], f2 = -p.k_s * zeta[2];
    const T ft2 = f0 * f0 + f1 * f1 + f2 * f2;
    const T cap = p.mu * Abs(f_n);
    const T r = cap / Sqrt(ft2);  // used only when sliding (ft2 > cap^2 >= 0)
    const auto slide = ft2 > cap * cap;
    const double inv_ks = 1.0 / p.k_s;
    const T h0 = f0 * r, h1 = f1 * r, h2 = f2 * r;
    zeta[0] = Select(slide, -h0 * inv_ks, zeta[0]);
    zeta[1] = Select(slide, -h1 * inv_ks, zeta[1]);
    zeta[2] = Select(slide, -h2 * inv_ks, zeta[2]);
    ft[0] = Select(slide, h0, f0);
    ft[1] = Select(slide, h1, f1);
    ft[2] = Select(slide, h2, f2);
  }
};

// Appendix B's tangential force as printed: F_t = -min(|mu F_n|, |k_s zeta|) sign(V_s), with
// zeta(t) = integral of the slip velocity since the contact began (kept in the tangent plane as
// the contact turns, like CundallStrackSpring, but never rescaled to the cap) and sign(V_s) the
// unit vector of the CURRENT slip velocity (zero when there is no slip). Unlike Cundall-Strack
// the force always opposes the present slip: it cannot hold a contact against a reversal (no
// elastic restoring force), which makes static friction weaker. Not a peer law (LIGGGHTS and
// LAMMPS have no equivalent); chosen with [material] tangential_law = "slip-direction".
struct SlipDirectionSpring {
  static constexpr bool kHasHistory = true;
  using Params = CundallStrackSpring::Params;
  static Params Make(const ContactCoefficients& c) { return {c.k_s, c.mu}; }
  template <class T>
  static void Evaluate(const Params& p, const T n[3], const T vt[3], T f_n, double dt, T zeta[3], T ft[3]) {
    AdvanceHistory(n, vt, dt, zeta);
    const T z0 = zeta[0], z1 = zeta[1], z2 = zeta[2];
    const T v2 = vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2];
    const T mag = Min(p.mu * Abs(f_n), p.k_s * Sqrt(z0 * z0 + z1 * z1 + z2 * z2));
    const T s = -mag / Sqrt(v2);  // used only when slipping (v2 > 0)
    const auto slips = v2 > 0.0;
    ft[0] = Select(slips, s * vt[0], T(0.0));
    ft[1] = Select(slips, s * vt[1], T(0.0));
    ft[2] = Select(slips, s * vt[2], T(0.0));
  }
};

// mu = 0: no tangential force, no history, no torque (the loops skip the slip velocity).
struct Frictionless {
  static constexpr bool kHasHistory = false;
  struct Params {};
  static Params Make(const ContactCoefficients&) { return {}; }
  template <class T>
  static void Evaluate(const Params&, const T*, const T*, T, double, T*, T* ft) {
    ft[0] = ft[1] = ft[2] = T(0.0);
  }
};

}  // namespace tumbler::sim
