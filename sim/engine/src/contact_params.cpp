#include "tumbler/sim/contact_params.h"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace tumbler::sim {
namespace {

constexpr double kPi = std::numbers::pi;

bool Close(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b)); }

void CheckPositive(const char* key, double v, const char* unit) {
  if (!(v > 0.0) || !std::isfinite(v))
    throw ContactError(key, fmt::format("{}: expected a positive number ({}), got {:g}", key, unit, v));
}
void CheckRestitution(double e) {
  if (!(e > 0.0 && e <= 1.0))
    throw ContactError("restitution", fmt::format("restitution: expected a number in (0, 1], got {:g}", e));
}

ContactLaw MakeLaw(double m_eff, double t_c, double e, double friction, double ks_ratio) {
  ContactLaw law;
  law.m_eff = m_eff;
  const NormalPair n = NormalFromCollision(m_eff, t_c, e);
  law.stiffness = n.stiffness;
  law.damping = n.damping;
  law.tangential_stiffness = ks_ratio * n.stiffness;
  law.friction = friction;
  law.collision_time = t_c;
  law.restitution = e;
  return law;
}

}  // namespace

const char* ToString(ContactSource source) {
  switch (source) {
    case ContactSource::kCollisionTimeRestitution:
      return "collision_time+restitution";
    case ContactSource::kStiffnessDamping:
      return "stiffness+damping";
    case ContactSource::kStiffnessRestitution:
      return "stiffness+restitution";
  }
  return "?";
}

double SphereMass(double density, double diameter) { return density * kPi * diameter * diameter * diameter / 6.0; }

NormalPair NormalFromCollision(double m_eff, double collision_time, double restitution) {
  CheckPositive("mass", m_eff, "kg");
  CheckPositive("collision_time", collision_time, "s");
  CheckRestitution(restitution);
  NormalPair p;
  p.damping = -std::log(restitution) / collision_time;
  const double w = kPi / collision_time;
  p.stiffness = m_eff * (w * w + p.damping * p.damping);
  return p;
}

CollisionPair CollisionFromNormal(double m_eff, double stiffness, double damping) {
  CheckPositive("mass", m_eff, "kg");
  CheckPositive("stiffness", stiffness, "N/m");
  if (!(damping >= 0.0) || !std::isfinite(damping))
    throw ContactError("damping", fmt::format("damping: expected a number >= 0 (1/s), got {:g}", damping));
  const double w2 = stiffness / m_eff - damping * damping;
  if (!(w2 > 0.0))
    throw ContactError("damping", fmt::format("damping: {:g} 1/s is overdamped for stiffness {:g} N/m (needs "
                                              "damping^2 < stiffness/m_eff = {:g} 1/s^2)",
                                              damping, stiffness, stiffness / m_eff));
  CollisionPair c;
  c.collision_time = kPi / std::sqrt(w2);
  c.restitution = std::exp(-damping * c.collision_time);
  return c;
}

double CollisionTimeFromStiffness(double m_eff, double stiffness, double restitution) {
  CheckPositive("mass", m_eff, "kg");
  CheckPositive("stiffness", stiffness, "N/m");
  CheckRestitution(restitution);
  // k = m_eff (pi^2 + ln^2 e) / t_c^2
  const double le = std::log(restitution);
  return std::sqrt(m_eff * (kPi * kPi + le * le) / stiffness);
}

ContactParams DeriveContact(const ContactInput& in, double reference_mass) {
  CheckPositive("mass", reference_mass, "kg");
  if (!(in.friction >= 0.0) || !std::isfinite(in.friction))
    throw ContactError("friction", fmt::format("friction: expected a number >= 0, got {:g}", in.friction));
  const double m_pp = reference_mass / 2.0;
  ContactParams out;
  out.reference_mass = reference_mass;
  double t_c = 0.0, e = 0.0;
  if (in.collision_time && in.restitution) {
    out.source = ContactSource::kCollisionTimeRestitution;
    CheckPositive("collision_time", *in.collision_time, "s");
    CheckRestitution(*in.restitution);
    t_c = *in.collision_time;
    e = *in.restitution;
    const NormalPair n = NormalFromCollision(m_pp, t_c, e);
    if (in.stiffness && !Close(*in.stiffness, n.stiffness))
      out.warnings.push_back(
          fmt::format("[material] gives both stiffness = {:g} N/m and collision_time = {:g} s: they disagree "
                      "(collision_time and restitution give k_n = {:.4g} N/m for m_eff = {:.4g} kg); the "
                      "stiffness is ignored",
                      *in.stiffness, t_c, n.stiffness, m_pp));
    if (in.damping && !Close(*in.damping, n.damping))
      out.warnings.push_back(
          fmt::format("[material] gives both damping = {:g} 1/s and restitution = {:g}: they disagree "
                      "(collision_time and restitution give gamma_n = {:.4g} 1/s); the damping is ignored",
                      *in.damping, e, n.damping));
  } else if (in.stiffness && in.damping) {
    out.source = ContactSource::kStiffnessDamping;
    const CollisionPair c = CollisionFromNormal(m_pp, *in.stiffness, *in.damping);
    t_c = c.collision_time;
    e = c.restitution;
    if (in.restitution && !Close(*in.restitution, e))
      out.warnings.push_back(
          fmt::format("[material] gives stiffness, damping and restitution = {:g}: they disagree (stiffness and "
                      "damping give e = {:.6g}); the restitution is ignored",
                      *in.restitution, e));
    if (in.collision_time && !Close(*in.collision_time, t_c))
      out.warnings.push_back(
          fmt::format("[material] gives stiffness, damping and collision_time = {:g} s: they disagree "
                      "(stiffness and damping give t_c = {:.6g} s); the collision_time is ignored",
                      *in.collision_time, t_c));
  } else if (in.stiffness && in.restitution) {
    out.source = ContactSource::kStiffnessRestitution;
    e = *in.restitution;
    t_c = CollisionTimeFromStiffness(m_pp, *in.stiffness, e);
    if (in.collision_time && !Close(*in.collision_time, t_c))
      out.warnings.push_back(
          fmt::format("[material] gives stiffness, restitution and collision_time = {:g} s: they disagree "
                      "(stiffness and restitution give t_c = {:.6g} s); the collision_time is ignored",
                      *in.collision_time, t_c));
  } else {
    const char* key = !in.restitution ? "restitution" : "collision_time";
    throw ContactError(key,
                       "expected collision_time and restitution, or stiffness and damping, or "
                       "stiffness and restitution");
  }
  double ks_ratio = 2.0 / 7.0;
  if (in.tangential_stiffness) {
    const NormalPair n = NormalFromCollision(m_pp, t_c, e);
    CheckPositive("tangential_stiffness", *in.tangential_stiffness, "N/m");
    ks_ratio = *in.tangential_stiffness / n.stiffness;
  }
  out.particle = MakeLaw(m_pp, t_c, e, in.friction, ks_ratio);
  if (in.wall_friction && !(*in.wall_friction >= 0.0 && std::isfinite(*in.wall_friction)))
    throw ContactError("wall_friction",
                       fmt::format("wall_friction: expected a number >= 0, got {:g}", *in.wall_friction));
  out.wall = MakeLaw(reference_mass, t_c, e, in.wall_friction.value_or(in.friction), ks_ratio);
  return out;
}

std::string ContactParams::Describe() const {
  return fmt::format(
      "contact from {}: t_c = {:.4g} s, e = {:.4g}, mu = {:.3g} -> particle-particle (m_eff = "
      "{:.4g} kg) k_n = {:.4g} N/m, gamma_n = {:.4g} 1/s, k_s = {:.4g} N/m; particle-wall (m_eff "
      "= {:.4g} kg) k_n = {:.4g} N/m, gamma_n = {:.4g} 1/s, k_s = {:.4g} N/m{}",
      ToString(source), particle.collision_time, particle.restitution, particle.friction, particle.m_eff,
      particle.stiffness, particle.damping, particle.tangential_stiffness, wall.m_eff, wall.stiffness, wall.damping,
      wall.tangential_stiffness,
      wall.friction != particle.friction ? fmt::format(", mu = {:.3g}", wall.friction) : std::string());
}

}  // namespace tumbler::sim
