// Model helpers, validation and wall primitives (model.h, walls.h, step.h).
#include "tumbler/sim/model.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/sim/state.h"
#include "tumbler/sim/step.h"
#include "tumbler/sim/walls.h"

namespace tumbler::sim {

const char* ToString(WallGeometry geometry) {
  switch (geometry) {
    case WallGeometry::kPlane:
      return "plane";
    case WallGeometry::kSphere:
      return "sphere";
    case WallGeometry::kCylinder:
      return "cylinder";
    case WallGeometry::kDoubleCone:
      return "double-cone";
  }
  return "?";
}

int Model::NumMoving() const {
  int count = 0;
  for (int i = 0; i < n; ++i) count += fixed[i] ? 0 : 1;
  return count;
}

int AddSphere(Model& model, double diameter, double density, std::int32_t species) {
  const double r = 0.5 * diameter;
  const double m = density * std::numbers::pi * diameter * diameter * diameter / 6.0;
  model.radius.push_back(r);
  model.inv_mass.push_back(m > 0.0 ? 1.0 / m : 0.0);
  model.inv_inertia.push_back(m > 0.0 ? 1.0 / (0.4 * m * r * r) : 0.0);
  model.species.push_back(species);
  model.fixed.push_back(0);
  if (!model.x_ref.empty()) model.x_ref.insert(model.x_ref.end(), {0.0, 0.0, 0.0});
  return model.n++;
}

int AddFixedSphere(Model& model, double diameter, const Eigen::Vector3d& x_ref, std::int32_t species) {
  if (model.x_ref.size() < static_cast<std::size_t>(3 * model.n))
    model.x_ref.resize(3 * static_cast<std::size_t>(model.n), 0.0);
  model.radius.push_back(0.5 * diameter);
  model.inv_mass.push_back(0.0);
  model.inv_inertia.push_back(0.0);
  model.species.push_back(species);
  model.fixed.push_back(1);
  model.x_ref.insert(model.x_ref.end(), {x_ref.x(), x_ref.y(), x_ref.z()});
  return model.n++;
}

double CollisionTime(const ContactCoefficients& c, double m_eff) {
  const double w2 = c.k_n / m_eff - c.gamma_n * c.gamma_n;
  return w2 > 0.0 ? std::numbers::pi / std::sqrt(w2) : 0.0;
}

double Restitution(const ContactCoefficients& c, double m_eff) {
  const double tc = CollisionTime(c, m_eff);
  return tc > 0.0 ? std::exp(-c.gamma_n * tc) : 0.0;
}

int PrimitiveCount(const Wall& wall) {
  switch (wall.geometry) {
    case WallGeometry::kPlane:
      return 1;
    case WallGeometry::kSphere:
      return 1;
    case WallGeometry::kCylinder:
      return 3;
    case WallGeometry::kDoubleCone:
      return 4;
  }
  return 0;
}

int BuildPrimitives(const Model& model, WallPrimitive* out) {
  int count = 0;
  auto push = [&](WallPrimitive p) {
    if (count >= kMaxPrimitives) std::abort();
    out[count++] = p;
  };
  auto plane = [&](int wi, const Wall& w, double pz, double nz) {
    WallPrimitive p;
    p.kind = PrimitiveKind::kPlane;
    p.p[2] = pz;
    p.n[0] = 0.0;
    p.n[1] = 0.0;
    p.n[2] = nz;
    p.rotates = w.rotates;
    p.wall = wi;
    push(p);
  };
  for (int wi = 0; wi < static_cast<int>(model.walls.size()); ++wi) {
    const Wall& w = model.walls[wi];
    WallPrimitive p;
    p.rotates = w.rotates;
    p.wall = wi;
    switch (w.geometry) {
      case WallGeometry::kPlane: {
        p.kind = PrimitiveKind::kPlane;
        const Eigen::Vector3d nn = w.normal.normalized();
        for (int k = 0; k < 3; ++k) {
          p.p[k] = w.point[k];
          p.n[k] = nn[k];
        }
        push(p);
        break;
      }
      case WallGeometry::kSphere:
        p.kind = PrimitiveKind::kSphere;
        p.radius = w.radius;
        push(p);
        break;
      case WallGeometry::kCylinder:
        p.kind = PrimitiveKind::kCylinder;
        p.radius = w.radius;
        push(p);
        plane(wi, w, w.half_width, -1.0);
        plane(wi, w, -w.half_width, 1.0);
        break;
      case WallGeometry::kDoubleCone: {
        const double s = (w.radius - w.pole_radius) / w.half_width;
        p.kind = PrimitiveKind::kCone;
        p.a = w.radius;
        p.b = -s;  // z >= 0 nappe: rho <= R_e - s z
        p.inv_norm = 1.0 / std::sqrt(1.0 + s * s);
        push(p);
        p.b = s;  // z <= 0 nappe
        push(p);
        plane(wi, w, w.half_width, -1.0);
        plane(wi, w, -w.half_width, 1.0);
        break;
      }
    }
  }
  return count;
}

namespace {

[[noreturn]] void Fail(const std::string& what) { throw InputError("model: " + what); }

void CheckCoefficients(const char* name, const ContactCoefficients& c) {
  if (!(c.k_n > 0.0) || !std::isfinite(c.k_n))
    Fail(fmt::format("{} k_n: expected a positive stiffness (N/m), got {:g}", name, c.k_n));
  if (!(c.gamma_n >= 0.0) || !std::isfinite(c.gamma_n))
    Fail(fmt::format("{} gamma_n: expected a damping rate >= 0 (1/s), got {:g}", name, c.gamma_n));
  if (!(c.mu >= 0.0) || !std::isfinite(c.mu))
    Fail(fmt::format("{} mu: expected a friction coefficient >= 0, got {:g}", name, c.mu));
  if (!(c.k_s >= 0.0) || !std::isfinite(c.k_s))
    Fail(fmt::format("{} k_s: expected a tangential stiffness >= 0 (N/m), got {:g}", name, c.k_s));
  if (c.mu > 0.0 && !(c.k_s > 0.0))
    Fail(fmt::format("{} k_s: expected a positive tangential stiffness with mu = {:g}", name, c.mu));
}

}  // namespace

void ValidateModel(const Model& m) {
  const std::size_t n = static_cast<std::size_t>(m.n);
  if (m.n < 0) Fail("n: expected a particle count >= 0");
  if (m.radius.size() != n || m.inv_mass.size() != n || m.inv_inertia.size() != n || m.species.size() != n ||
      m.fixed.size() != n)
    Fail(
        fmt::format("per-particle arrays: expected {} entries each (radius {}, inv_mass {}, "
                    "inv_inertia {}, species {}, fixed {})",
                    n, m.radius.size(), m.inv_mass.size(), m.inv_inertia.size(), m.species.size(), m.fixed.size()));
  bool any_fixed = false;
  double min_mass = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(m.radius[i] > 0.0) || !std::isfinite(m.radius[i]))
      Fail(fmt::format("particle {}: radius must be positive, got {:g} m", i, m.radius[i]));
    if (m.fixed[i]) {
      any_fixed = true;
      continue;
    }
    if (!(m.inv_mass[i] > 0.0) || !(m.inv_inertia[i] > 0.0) || !std::isfinite(m.inv_mass[i]) ||
        !std::isfinite(m.inv_inertia[i]))
      Fail(
          fmt::format("particle {}: a moving particle needs a positive finite mass and moment "
                      "of inertia (inv_mass {:g}, inv_inertia {:g})",
                      i, m.inv_mass[i], m.inv_inertia[i]));
    const double mass = 1.0 / m.inv_mass[i];
    if (min_mass == 0.0 || mass < min_mass) min_mass = mass;
  }
  if (any_fixed && m.x_ref.size() != 3 * n)
    Fail(fmt::format("x_ref: expected {} values (n x 3) with fixed particles, got {}", 3 * n, m.x_ref.size()));
  if (!(m.dt > 0.0) || !std::isfinite(m.dt)) Fail(fmt::format("dt: expected a positive time step (s), got {:g}", m.dt));
  if (!(m.skin > 0.0) || !std::isfinite(m.skin))
    Fail(fmt::format("skin: expected a positive neighbour skin (m), got {:g}", m.skin));
  if (m.execution.threads < 1) Fail(fmt::format("threads: expected >= 1, got {}", m.execution.threads));
  if (m.execution.sort_every < 0) Fail(fmt::format("sort_every: expected >= 0, got {}", m.execution.sort_every));
  if (!std::isfinite(m.omega)) Fail("omega: expected a finite rotation rate (rad/s)");
  if (!m.gravity.allFinite()) Fail("gravity: expected finite components (m/s^2)");
  if (!(m.overlap_warn_fraction > 0.0))
    Fail(fmt::format("overlap_warn_fraction: expected > 0, got {:g}", m.overlap_warn_fraction));
  CheckCoefficients("particle_particle", m.particle_particle);
  CheckCoefficients("particle_wall", m.particle_wall);

  int primitives = 0;
  for (std::size_t wi = 0; wi < m.walls.size(); ++wi) {
    const Wall& w = m.walls[wi];
    primitives += PrimitiveCount(w);
    switch (w.geometry) {
      case WallGeometry::kPlane:
        if (!(w.normal.norm() > 0.0) || !w.normal.allFinite() || !w.point.allFinite())
          Fail(fmt::format("wall {} (plane): expected a finite point and a nonzero normal", wi));
        break;
      case WallGeometry::kSphere:
        if (!(w.radius > 0.0)) Fail(fmt::format("wall {} (sphere): radius must be positive, got {:g} m", wi, w.radius));
        break;
      case WallGeometry::kCylinder:
        if (!(w.radius > 0.0) || !(w.half_width > 0.0))
          Fail(
              fmt::format("wall {} (cylinder): radius and half_width must be positive, got "
                          "{:g} m, {:g} m",
                          wi, w.radius, w.half_width));
        break;
      case WallGeometry::kDoubleCone:
        if (!(w.radius > 0.0) || !(w.half_width > 0.0) || !(w.pole_radius > 0.0) || !(w.pole_radius <= w.radius))
          Fail(
              fmt::format("wall {} (double-cone): expected 0 < pole_radius <= radius and "
                          "half_width > 0, got radius {:g} m, pole_radius {:g} m, half_width "
                          "{:g} m",
                          wi, w.radius, w.pole_radius, w.half_width));
        break;
    }
  }
  if (primitives > kMaxPrimitives)
    Fail(fmt::format("walls: at most {} wall primitives supported, got {}", kMaxPrimitives, primitives));
  if (m.container >= static_cast<int>(m.walls.size()) || m.container < -1)
    Fail(fmt::format("container: expected -1 or a wall index below {}, got {}", m.walls.size(), m.container));

  // dt against the shortest collision time of the contact kinds present.
  if (min_mass > 0.0) {
    struct Kind {
      const char* name;
      const ContactCoefficients* c;
      double m_eff;
    };
    const Kind kinds[2] = {{"particle-particle", &m.particle_particle, 0.5 * min_mass},
                           {"particle-wall", &m.particle_wall, min_mass}};
    const bool has_wall = !m.walls.empty() || any_fixed;
    for (int k = 0; k < 2; ++k) {
      if (k == 1 && !has_wall) continue;
      const double tc = CollisionTime(*kinds[k].c, kinds[k].m_eff);
      if (!(tc > 0.0))
        Fail(
            fmt::format("{} contact is overdamped for the lightest particle (k_n {:g} N/m, "
                        "gamma_n {:g} 1/s, m_eff {:g} kg): no collision time",
                        kinds[k].name, kinds[k].c->k_n, kinds[k].c->gamma_n, kinds[k].m_eff));
      if (m.dt >= tc / 5.0)
        Fail(
            fmt::format("dt = {:g} s is not below t_c / 5 = {:g} s ({} t_c = {:g} s for the "
                        "lightest particle); use a smaller dt",
                        m.dt, tc / 5.0, kinds[k].name, tc));
    }
  }
}

std::string Warnings::Describe() const {
  return fmt::format("nonfinite {}, overlap {} (max {:.3g} d), outside {}", nonfinite, overlap, max_overlap_fraction,
                     outside);
}

const char* ToString(TangentialLaw law) {
  switch (law) {
    case TangentialLaw::kCundallStrack:
      return "cundall-strack";
    case TangentialLaw::kSlipDirection:
      return "slip-direction";
  }
  return "?";
}

std::vector<std::string> ActiveEffects(const Model& m) {
  std::vector<std::string> out;
  out.push_back("normal: linear spring-dashpot");
  if (m.HasFriction() && m.tangential_law == TangentialLaw::kSlipDirection)
    out.push_back("tangential: slip-direction (appendix B as printed: -min(mu F_n, k_s |zeta|) sign(v_t))");
  else if (m.HasFriction())
    out.push_back("tangential: Cundall-Strack spring with history, Coulomb cap");
  else
    out.push_back("tangential: none (mu = 0)");
  if (m.gravity.squaredNorm() > 0.0) out.push_back("gravity");
  for (const Wall& w : m.walls)
    out.push_back(fmt::format("wall: {}{}", ToString(w.geometry), (w.rotates && m.omega != 0.0) ? " (rotating)" : ""));
  int fixed = 0;
  for (int i = 0; i < m.n; ++i) fixed += m.fixed[i] ? 1 : 0;
  if (fixed > 0) out.push_back(fmt::format("rough wall: {} fixed particles", fixed));
  if (m.execution.threads > 1) out.push_back(fmt::format("threads: {}", m.execution.threads));
  return out;
}

}  // namespace tumbler::sim
