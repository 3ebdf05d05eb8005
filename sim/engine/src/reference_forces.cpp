// The plain O(n^2) reference for the optimised loops (step.h): every pair, every wall
// primitive, histories looked up in the state's lists, no threads, no lists for the search.
#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "tumbler/sim/contact_laws.h"
#include "tumbler/sim/step.h"
#include "tumbler/sim/walls.h"

namespace tumbler::sim {
namespace {

// zeta of the pair (a, b) in the state's list, sign for the (a, b) orientation; zero if absent.
void PairZeta(const State& s, int a, int b, double z[3]) {
  z[0] = z[1] = z[2] = 0.0;
  if (s.pairs.zeta.empty()) return;
  double sign = 1.0;
  if (a > b) {
    std::swap(a, b);
    sign = -1.0;
  }
  for (int k = s.pairs.start[a]; k < s.pairs.start[a + 1]; ++k)
    if (s.pairs.partner[k] == b)
      for (int c = 0; c < 3; ++c) z[c] = sign * s.pairs.zeta[3 * k + c];
}

void WallZeta(const State& s, int slot, int p, double z[3]) {
  z[0] = z[1] = z[2] = 0.0;
  if (s.wall_contacts.zeta.empty()) return;
  for (std::size_t e = 0; e < s.wall_contacts.slot.size(); ++e)
    if (s.wall_contacts.slot[e] == slot && s.wall_contacts.primitive[e] == p)
      for (int c = 0; c < 3; ++c) z[c] = s.wall_contacts.zeta[3 * e + c];
}

Eigen::Vector3d V3(const std::vector<double>& a, int i) { return {a[3 * i], a[3 * i + 1], a[3 * i + 2]}; }

// Force and torque on a (moving) from one contact with normal n (toward a), overlap delta,
// slip velocity vt, normal relative velocity vn.
void Contact(const ContactCoefficients& cc, double delta, double vn, double m_eff, const Eigen::Vector3d& n,
             const Eigen::Vector3d& vt, double dt, double zeta[3], bool friction, TangentialLaw law, Eigen::Vector3d& f,
             Eigen::Vector3d& ft) {
  const double fn = LinearSpringDashpot::Evaluate(LinearSpringDashpot::Make(cc), delta, vn, m_eff);
  f = fn * n;
  ft.setZero();
  if (friction) {
    double out[3];
    if (law == TangentialLaw::kSlipDirection)
      SlipDirectionSpring::Evaluate(SlipDirectionSpring::Make(cc), n.data(), vt.data(), fn, dt, zeta, out);
    else
      CundallStrackSpring::Evaluate(CundallStrackSpring::Make(cc), n.data(), vt.data(), fn, dt, zeta, out);
    ft = Eigen::Vector3d(out[0], out[1], out[2]);
  }
}

}  // namespace

void ReferenceForces(const Model& m, const State& s, std::vector<double>& force, std::vector<double>& torque) {
  const int n = s.n;
  force.assign(3 * static_cast<std::size_t>(n), 0.0);
  torque.assign(3 * static_cast<std::size_t>(n), 0.0);
  const bool friction = m.HasFriction();
  auto add = [](std::vector<double>& a, int i, const Eigen::Vector3d& x) {
    for (int c = 0; c < 3; ++c) a[3 * i + c] += x[c];
  };
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (i >= s.n_moving && j >= s.n_moving) continue;
      const Eigen::Vector3d d = V3(s.x, i) - V3(s.x, j);
      const double r = d.norm();
      const double ri = s.radius[i], rj = s.radius[j];
      if (!(r < ri + rj)) continue;
      const Eigen::Vector3d nn = d / r;
      const Eigen::Vector3d vr = V3(s.v, i) - V3(s.v, j);
      const double vn = vr.dot(nn);
      const Eigen::Vector3d W = ri * V3(s.omega, i) + rj * V3(s.omega, j);
      const Eigen::Vector3d vt = vr - vn * nn - W.cross(nn);
      const bool wallish = i >= s.n_moving || j >= s.n_moving;
      const ContactCoefficients& cc = wallish ? m.particle_wall : m.particle_particle;
      const double m_eff = 1.0 / (s.inv_mass[i] + s.inv_mass[j]);
      double z[3];
      PairZeta(s, i, j, z);
      Eigen::Vector3d fnv, ft;
      Contact(cc, ri + rj - r, vn, m_eff, nn, vt, m.dt, z, friction, m.tangential_law, fnv, ft);
      const Eigen::Vector3d fi = fnv + ft;
      add(force, i, fi);
      add(force, j, -fi);
      add(torque, i, -ri * nn.cross(ft));
      add(torque, j, -rj * nn.cross(ft));
    }
  }
  WallPrimitive prims[kMaxPrimitives];
  const int np = BuildPrimitives(m, prims);
  for (int i = 0; i < s.n_moving; ++i) {
    for (int p = 0; p < np; ++p) {
      double nv[3];
      const Eigen::Vector3d xi = V3(s.x, i);
      const double gap = WallGap(prims[p], xi.data(), nv);
      const double ri = s.radius[i];
      if (!(gap < ri)) continue;
      const Eigen::Vector3d nn(nv[0], nv[1], nv[2]);
      const Eigen::Vector3d c = xi - gap * nn;
      const double om = prims[p].rotates ? m.omega : 0.0;
      const Eigen::Vector3d vw = Eigen::Vector3d(0, 0, om).cross(c);
      const Eigen::Vector3d vr = V3(s.v, i) - vw;
      const double vn = vr.dot(nn);
      const Eigen::Vector3d vt = vr - vn * nn - (ri * V3(s.omega, i)).cross(nn);
      double z[3];
      WallZeta(s, i, p, z);
      Eigen::Vector3d fnv, ft;
      Contact(m.particle_wall, ri - gap, vn, 1.0 / s.inv_mass[i], nn, vt, m.dt, z, friction, m.tangential_law, fnv, ft);
      add(force, i, fnv + ft);
      add(torque, i, -ri * nn.cross(ft));
    }
  }
  for (int i = 0; i < s.n_moving; ++i) add(force, i, m.gravity / s.inv_mass[i]);
}

}  // namespace tumbler::sim
