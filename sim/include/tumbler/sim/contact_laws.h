#pragma once
// Contact laws as small value types (HOOMD habit): each has a Params built once from the
// Model's ContactCoefficients and a static, inline Evaluate. The ONE pair loop (pair_loop.cpp)
// and the wall loop are templates over a (normal law, tangential law) pair, instantiated once
// per model when Step dispatches: no virtual calls and no "which effect" branches inside the
// loops. A second law (e.g. Hertz) is one more struct here plus one dispatch line.
#include <cmath>

#include "tumbler/sim/model.h"

namespace tumbler::sim {

// F_n = k_n delta - 2 gamma_n m_eff v_n (appendix B). v_n = (v_i - v_j) . n with n from j to
// i, so v_n < 0 while approaching. Returns the force on i along n, N (positive: repulsive; no
// clamp, as LIGGGHTS hooke/stiffness without limitForce).
struct LinearSpringDashpot {
  struct Params {
    double k_n = 0.0;          // N/m
    double two_gamma_n = 0.0;  // 2 gamma_n, 1/s
  };
  static Params Make(const ContactCoefficients& c) { return {c.k_n, 2.0 * c.gamma_n}; }
  static double Evaluate(const Params& p, double delta, double v_n, double m_eff) {
    return p.k_n * delta - p.two_gamma_n * m_eff * v_n;
  }
};

// The tangential history of both spring laws, one step on: zeta is turned into the present
// tangent plane (its normal part removed, its length kept) and the slip v_t dt is added.
inline void AdvanceHistory(const double n[3], const double vt[3], double dt, double zeta[3]) {
  double z0 = zeta[0], z1 = zeta[1], z2 = zeta[2];
  const double old2 = z0 * z0 + z1 * z1 + z2 * z2;
  if (old2 > 0.0) {
    const double zn = z0 * n[0] + z1 * n[1] + z2 * n[2];
    z0 -= zn * n[0];
    z1 -= zn * n[1];
    z2 -= zn * n[2];
    const double new2 = z0 * z0 + z1 * z1 + z2 * z2;
    if (new2 > 0.0) {
      const double s = std::sqrt(old2 / new2);
      z0 *= s;
      z1 *= s;
      z2 *= s;
    }
  }
  zeta[0] = z0 + vt[0] * dt;
  zeta[1] = z1 + vt[1] * dt;
  zeta[2] = z2 + vt[2] * dt;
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
  static void Evaluate(const Params& p, const double n[3], const double vt[3], double f_n,
                       double dt, double zeta[3], double ft[3]) {
    AdvanceHistory(n, vt, dt, zeta);
    double f0 = -p.k_s * zeta[0], f1 = -p.k_s * zeta[1], f2 = -p.k_s * zeta[2];
    const double ft2 = f0 * f0 + f1 * f1 + f2 * f2;
    const double cap = p.mu * std::fabs(f_n);
    if (ft2 > cap * cap) {
      const double r = cap / std::sqrt(ft2);
      f0 *= r;
      f1 *= r;
      f2 *= r;
      const double inv_ks = 1.0 / p.k_s;
      zeta[0] = -f0 * inv_ks;
      zeta[1] = -f1 * inv_ks;
      zeta[2] = -f2 * inv_ks;
    }
    ft[0] = f0;
    ft[1] = f1;
    ft[2] = f2;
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
  static void Evaluate(const Params& p, const double n[3], const double vt[3], double f_n,
                       double dt, double zeta[3], double ft[3]) {
    AdvanceHistory(n, vt, dt, zeta);
    const double z0 = zeta[0], z1 = zeta[1], z2 = zeta[2];
    const double v2 = vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2];
    if (!(v2 > 0.0)) {
      ft[0] = ft[1] = ft[2] = 0.0;
      return;
    }
    const double mag = std::fmin(p.mu * std::fabs(f_n), p.k_s * std::sqrt(z0 * z0 + z1 * z1 + z2 * z2));
    const double s = -mag / std::sqrt(v2);
    ft[0] = s * vt[0];
    ft[1] = s * vt[1];
    ft[2] = s * vt[2];
  }
};

// mu = 0: no tangential force, no history, no torque (the loops skip the slip velocity).
struct Frictionless {
  static constexpr bool kHasHistory = false;
  struct Params {};
  static Params Make(const ContactCoefficients&) { return {}; }
  static void Evaluate(const Params&, const double*, const double*, double, double, double*,
                       double* ft) {
    ft[0] = ft[1] = ft[2] = 0.0;
  }
};

}  // namespace tumbler::sim
