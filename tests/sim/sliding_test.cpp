// Sphere on a plane: oblique impact in gross sliding (Chung & Ooi 2011
// benchmark family). Rigid-body impulse theory with Coulomb friction acting throughout:
//   v_n' = e v_n,  v_t' = v_t - mu (1 + e) v_n,  omega' = 5 mu (1 + e) v_n / (2 R).
// Gross sliding holds when v_t / v_n > 7/2 mu (1 + e).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "engine_fixtures.h"

namespace tumbler::sim {
namespace {

using namespace testing;

struct Rebound {
  double vn, vt, spin;
  Warnings warnings;
};

Rebound Oblique(double e, double mu, double vn0, double vt0, double dt,
                TangentialLaw law = TangentialLaw::kCundallStrack) {
  Model m = MaterialModel(e, mu, dt);
  m.tangential_law = law;
  m.walls.push_back(Plane({0, 0, 0}, {0, 1, 0}));
  AddSphere(m, kD, kRho);
  ValidateModel(m);
  const double R = 0.5 * kD;
  State s = MakeState(m, {0.0, R + 0.1 * kD, 0.0}, {vt0, -vn0, 0.0});
  bool touched = false;
  for (int k = 0; k < 1000000; ++k) {
    Step(m, s);
    const double y = ById(s, s.x, 0).y();
    if (y < R)
      touched = true;
    else if (touched)
      break;
  }
  const Eigen::Vector3d v = ById(s, s.v, 0);
  const Eigen::Vector3d w = ById(s, s.omega, 0);
  return {v.y(), v.x(), w.z(), s.warnings};
}

// Impulse theory of a gross-sliding rebound (friction mu |F_n| against the slip throughout):
// v_n' = e v_n, v_t' = v_t - mu (1 + e) v_n, spin 5 mu (1 + e) v_n / (2 R), each within 3 %.
void ExpectGrossSlidingRebound(const Rebound& r, double e, double mu, double vn, double vt) {
  const double R = 0.5 * kD;
  EXPECT_NEAR(r.vn, e * vn, 0.03 * e * vn);
  EXPECT_NEAR(r.vt, vt - mu * (1 + e) * vn, 0.03 * (vt - mu * (1 + e) * vn));
  // the surface moves in +x, friction on the sphere points -x at the bottom: spin about -z
  const double spin = 5.0 * mu * (1 + e) * vn / (2.0 * R);
  EXPECT_NEAR(-r.spin, spin, 0.03 * spin);
  EXPECT_EQ(r.warnings.total(), 0);
}

TEST(SlidingTest, GrossSlidingReboundMatchesImpulseTheory) {
  const double e = 0.87, mu = 0.1, vn = 1.0, vt = 2.0;
  ASSERT_GT(vt / vn, 3.5 * mu * (1 + e));  // gross sliding
  const Rebound r = Oblique(e, mu, vn, vt, kTc / 50);
  ExpectGrossSlidingRebound(r, e, mu, vn, vt);
  const double spin = 5.0 * mu * (1 + e) * vn / kD;
  std::printf("[ sliding ] v_n' %.5f (theory %.5f), v_t' %.5f (%.5f), spin %.3f (%.3f) rad/s\n", r.vn, e * vn, r.vt,
              vt - mu * (1 + e) * vn, -r.spin, spin);
}

// Appendix B's slip-direction law gives the same gross-sliding rebound (the force is mu |F_n|
// against the slip throughout the contact, as in impulse theory), through the engine's loops.
TEST(SlidingTest, SlipDirectionLawGivesTheSameGrossSlidingRebound) {
  const double e = 0.87, mu = 0.1, vn = 1.0, vt = 2.0;
  const Rebound r = Oblique(e, mu, vn, vt, kTc / 50, TangentialLaw::kSlipDirection);
  ExpectGrossSlidingRebound(r, e, mu, vn, vt);
}

// Below gross sliding (v_t / v_n < 7/2 mu (1 + e)) the laws differ: Cundall-Strack's stretched
// spring reverses the slip late in the contact (the rebound can even roll backwards), appendix
// B's force only ever opposes the present slip and stops at rolling (v_t = R omega). Rolling
// without slip after impact: v_t' = 5/7 v_t for a contact that sticks (impulse theory).
TEST(SlidingTest, StickingImpactEndsRollingWithTheSlipDirectionLaw) {
  const double e = 0.87, mu = 0.7, vn = 1.0, vt = 0.5;
  ASSERT_LT(vt / vn, 3.5 * mu * (1 + e));
  const Rebound r = Oblique(e, mu, vn, vt, kTc / 50, TangentialLaw::kSlipDirection);
  const double R = 0.5 * kD;
  // rolling: the contact point's slip v_t + omega_z R (omega_z < 0 for rolling in +x) is ~0
  EXPECT_NEAR(r.vt + r.spin * R, 0.0, 0.02 * vt);
  EXPECT_NEAR(r.vt, 5.0 / 7.0 * vt, 0.03 * vt);
}

TEST(SlidingTest, FrictionlessObliqueImpactKeepsTangentialVelocityAndNoSpin) {
  const Rebound r = Oblique(0.87, 0.0, 1.0, 2.0, kTc / 50);
  EXPECT_DOUBLE_EQ(r.vt, 2.0);
  EXPECT_EQ(r.spin, 0.0);
  EXPECT_NEAR(r.vn, 0.87, 0.01);
}

TEST(SlidingTest, SmallAngleImpactEndsRollingNotSliding) {
  // Below the gross-sliding limit the contact sticks; the tangential impulse is then at most
  // the Coulomb bound and the rebound spin stays below the sliding value.
  const double e = 0.87, mu = 0.5, vn = 1.0, vt = 0.5;
  ASSERT_LT(vt / vn, 3.5 * mu * (1 + e));
  const Rebound r = Oblique(e, mu, vn, vt, kTc / 50);
  EXPECT_GT(r.vt, vt - mu * (1 + e) * vn);
  EXPECT_LT(std::fabs(r.spin) * 0.5 * kD, 5.0 * mu * (1 + e) * vn / 2.0);
  EXPECT_LT(r.vt, vt);
}

}  // namespace
}  // namespace tumbler::sim
