// Contact parameters both ways (appendix B), against hand computation and against an
// independent numerical integration of the contact's equation of motion.
#include "tumbler/sim/contact_params.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace tumbler::sim {
namespace {

// Integrates m_eff x'' = -k x - 2 gamma m_eff x' from x = 0, x' = v0 > 0 (a collision: x is the
// overlap) with RK4 until the overlap returns to 0. Returns {duration, -x'(end)/v0}.
CollisionPair IntegrateCollision(double m_eff, double k, double gamma) {
  const double v0 = 1.0;
  double x = 0.0, v = v0, t = 0.0;
  const double h = 1e-4 * std::numbers::pi / std::sqrt(k / m_eff);
  auto acc = [&](double xx, double vv) { return -k / m_eff * xx - 2.0 * gamma * vv; };
  while (true) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (t > 0 && xn <= 0.0) {
      const double frac = x / (x - xn);  // linear interpolation of the crossing
      return {t + frac * h, -(v + frac * (vn - v)) / v0};
    }
    x = xn;
    v = vn;
    t += h;
  }
}

TEST(ContactParams, PaperBeadsByHand) {
  // d = 2 mm, rho = 1308 kg/m^3: m = rho pi d^3 / 6 = 1308 * 4.18879e-9 = 5.47894e-6 kg.
  const double m = SphereMass(1308.0, 0.002);
  EXPECT_NEAR(m, 5.47894e-6, 1e-10);
  ContactInput in;
  in.collision_time = 1e-4;
  in.restitution = 0.87;
  in.friction = 0.7;
  const ContactParams p = DeriveContact(in, m);
  EXPECT_EQ(p.source, ContactSource::kCollisionTimeRestitution);
  // gamma_n = -ln 0.87 / 1e-4 = 0.1392621 / 1e-4 = 1392.621 1/s
  EXPECT_NEAR(p.particle.damping, 1392.621, 1e-3);
  EXPECT_NEAR(p.wall.damping, 1392.621, 1e-3);
  // k_n = m/2 [(pi/1e-4)^2 + 1392.621^2] = 2.73947e-6 * (9.869604e8 + 1.939393e6) = 2709.06 N/m
  // (appendix B: ~2.7e3 N/m, not Table I's 7.32e4; docs/scenes.md)
  EXPECT_NEAR(p.particle.stiffness, 2709.06, 0.05);
  EXPECT_NEAR(p.wall.stiffness, 2.0 * p.particle.stiffness, 1e-9);
  EXPECT_NEAR(p.particle.tangential_stiffness, 2.0 / 7.0 * p.particle.stiffness, 1e-9);
  EXPECT_NEAR(p.wall.tangential_stiffness, 2.0 / 7.0 * p.wall.stiffness, 1e-9);
  EXPECT_DOUBLE_EQ(p.particle.friction, 0.7);
  EXPECT_DOUBLE_EQ(p.wall.friction, 0.7);  // the wall shares mu unless wall_friction is given
  ContactInput w = in;
  w.wall_friction = 0.3;
  const ContactParams pw = DeriveContact(w, m);
  EXPECT_DOUBLE_EQ(pw.particle.friction, 0.7);
  EXPECT_DOUBLE_EQ(pw.wall.friction, 0.3);
  EXPECT_NE(pw.Describe().find(", mu = 0.3"), std::string::npos);
  w.wall_friction = -1.0;
  EXPECT_ANY_THROW(DeriveContact(w, m));
  EXPECT_NEAR(p.particle.m_eff, m / 2, 1e-18);
  EXPECT_NEAR(p.wall.m_eff, m, 1e-18);
  EXPECT_TRUE(p.warnings.empty());
  EXPECT_NE(p.Describe().find("collision_time+restitution"), std::string::npos);
}

TEST(ContactParams, DerivedLawRealisesTcAndEInAnIndependentIntegration) {
  const double m = SphereMass(1308.0, 0.002);
  for (double e : {0.1, 0.5, 0.87, 0.99, 1.0}) {
    const NormalPair n = NormalFromCollision(m / 2, 1e-4, e);
    const CollisionPair c = IntegrateCollision(m / 2, n.stiffness, n.damping);
    EXPECT_NEAR(c.collision_time, 1e-4, 1e-8) << "e = " << e;
    EXPECT_NEAR(c.restitution, e, 1e-5) << "e = " << e;
  }
}

TEST(ContactParams, StiffnessAndDampingGiveTheCollisionBack) {
  const double m_eff = 3e-6;
  const CollisionPair c = CollisionFromNormal(m_eff, 2000.0, 900.0);
  const CollisionPair num = IntegrateCollision(m_eff, 2000.0, 900.0);
  EXPECT_NEAR(c.collision_time, num.collision_time, 1e-8);
  EXPECT_NEAR(c.restitution, num.restitution, 1e-5);
  // Round trip.
  const NormalPair n = NormalFromCollision(m_eff, c.collision_time, c.restitution);
  EXPECT_NEAR(n.stiffness, 2000.0, 1e-8);
  EXPECT_NEAR(n.damping, 900.0, 1e-8);
  // k + e -> t_c
  EXPECT_NEAR(CollisionTimeFromStiffness(m_eff, 2000.0, c.restitution), c.collision_time, 1e-15);
}

TEST(ContactParams, TableOnePairIsInconsistentAndWarned) {
  const double m = SphereMass(1308.0, 0.002);
  ContactInput in;
  in.collision_time = 1e-4;
  in.restitution = 0.87;
  in.stiffness = 7.32e4;  // Table I
  in.damping = 0.206;
  const ContactParams p = DeriveContact(in, m);
  EXPECT_EQ(p.source, ContactSource::kCollisionTimeRestitution);
  EXPECT_EQ(p.warnings.size(), 2u);
  EXPECT_NEAR(p.particle.stiffness, 2709.06, 0.05);  // Table I's value was ignored
  // Table I's stiffness alone with e = 0.87 would mean a much shorter collision:
  // t_c = sqrt(m/2 (pi^2 + ln^2 e) / k) = sqrt(2.73947e-6 * 9.88899 / 7.32e4) = 1.9238e-5 s.
  ContactInput k_only;
  k_only.stiffness = 7.32e4;
  k_only.restitution = 0.87;
  const ContactParams q = DeriveContact(k_only, m);
  EXPECT_EQ(q.source, ContactSource::kStiffnessRestitution);
  EXPECT_NEAR(q.particle.collision_time, 1.9238e-5, 1e-8);
  EXPECT_TRUE(q.warnings.empty());
}

TEST(ContactParams, ConsistentPairIsNotWarned) {
  const double m = SphereMass(1308.0, 0.002);
  const NormalPair n = NormalFromCollision(m / 2, 1e-4, 0.87);
  ContactInput in;
  in.collision_time = 1e-4;
  in.restitution = 0.87;
  in.stiffness = n.stiffness;
  in.damping = n.damping;
  EXPECT_TRUE(DeriveContact(in, m).warnings.empty());
}

TEST(ContactParams, BadInputsNameTheKey) {
  const double m = 1e-5;
  ContactInput in;
  in.collision_time = 1e-4;
  in.restitution = 1.3;
  try {
    DeriveContact(in, m);
    FAIL();
  } catch (const ContactError& e) {
    EXPECT_EQ(e.key(), "restitution");
  }
  ContactInput none;
  none.collision_time = 1e-4;
  EXPECT_THROW(DeriveContact(none, m), ContactError);
  ContactInput over;
  over.stiffness = 1.0;
  over.damping = 1e6;  // overdamped
  try {
    DeriveContact(over, m);
    FAIL();
  } catch (const ContactError& e) {
    EXPECT_EQ(e.key(), "damping");
  }
}

}  // namespace
}  // namespace tumbler::sim
