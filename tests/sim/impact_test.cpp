// Two-sphere head-on impact: the realised restitution against appendix B's
// e, convergence as dt -> 0, momentum to round-off; and the extreme restitutions.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "engine_fixtures.h"

namespace tumbler::sim {
namespace {

using namespace testing;

struct Impact {
  double e_realised = 0.0;
  double momentum_error = 0.0;  // |p_after - p_before| / (m v0)
  double contact_time = 0.0;    // s
  Warnings warnings;
};

// phase in [0, 1): where in a time step the spheres first touch (the initial gap is shifted by
// phase * 2 v0 dt), since contact onset and end fall between steps.
Impact HeadOn(double e, double dt, double v0 = 0.5, double mu = 0.0, double phase = 0.0) {
  Model m = MaterialModel(e, mu, dt);
  AddSphere(m, kD, kRho);
  AddSphere(m, kD, kRho);
  ValidateModel(m);
  const double gap = 0.25 * kD + phase * 2.0 * v0 * dt;
  std::vector<double> x = {-(0.5 * kD + 0.5 * gap), 0, 0, 0.5 * kD + 0.5 * gap, 0, 0};
  std::vector<double> v = {v0, 0, 0, -v0, 0, 0};
  State s = MakeState(m, x, v);
  const Eigen::Vector3d p0 = Momentum(m, s);
  double t_first = -1.0, t_last = -1.0;
  for (int k = 0; k < 1000000; ++k) {
    Step(m, s);
    const double sep = (ById(s, s.x, 1) - ById(s, s.x, 0)).x();
    if (sep < kD) {
      if (t_first < 0) t_first = s.time;
      t_last = s.time;
    } else if (t_first >= 0) {
      break;
    }
  }
  Impact out;
  const double vrel = (ById(s, s.v, 1) - ById(s, s.v, 0)).x();
  out.e_realised = vrel / (2.0 * v0);
  out.momentum_error = (Momentum(m, s) - p0).norm() / (BeadMass() * v0);
  out.contact_time = t_last - t_first + dt;
  out.warnings = s.warnings;
  return out;
}

struct PhaseStats {
  double mean_error = 0.0;  // |mean over phases of e_realised - e| / e
  double max_error = 0.0;   // max over phases of |e_realised - e| / e
};
PhaseStats OverPhases(double e, double dt, int phases = 16) {
  PhaseStats st;
  double sum = 0.0;
  for (int k = 0; k < phases; ++k) {
    const Impact r = HeadOn(e, dt, 0.5, 0.0, (k + 0.5) / phases);
    sum += r.e_realised;
    st.max_error = std::max(st.max_error, std::fabs(r.e_realised - e) / e);
  }
  st.mean_error = std::fabs(sum / phases - e) / e;
  return st;
}

TEST(ImpactTest, RealisesRestitutionWithinHalfPercentAtTcOver50) {
  // Contact onset and end fall between steps (the dashpot force jumps at onset), so the
  // realised e depends on the phase by O(dt): the mean over phases is the realised e, and the
  // worst phase stays within 1 %.
  const PhaseStats st = OverPhases(0.87, kTc / 50);
  EXPECT_LT(st.mean_error, 0.005);
  EXPECT_LT(st.max_error, 0.01);
  std::printf("[ impact ] dt = t_c/50: e error mean over phases %.3f %%, worst phase %.3f %%\n", 100 * st.mean_error,
              100 * st.max_error);
  const Impact r = HeadOn(0.87, kTc / 50);
  EXPECT_NEAR(r.contact_time, kTc, 2.0 * kTc / 50);
  EXPECT_EQ(r.warnings.total(), 0);
}

TEST(ImpactTest, MomentumConservedToRoundOff) {
  const Impact r = HeadOn(0.87, kTc / 50);
  EXPECT_LT(r.momentum_error, 1e-13);
}

TEST(ImpactTest, ConvergesAsDtShrinks) {
  double prev = 1e9;
  for (int steps : {10, 40, 160}) {
    const PhaseStats st = OverPhases(0.87, kTc / steps, 8);
    EXPECT_LT(st.max_error, prev) << "t_c/dt = " << steps;
    prev = st.max_error;
  }
  EXPECT_LT(prev, 0.002);
}

TEST(ImpactTest, ElasticLimitBouncesBackFully) {
  const Impact r = HeadOn(1.0, kTc / 50);
  EXPECT_NEAR(r.e_realised, 1.0, 2e-3);
}

TEST(ImpactTest, StronglyDampedRestitution) {
  // e = 0.01: gamma_n t_c = 4.6, the dashpot is stiff (2 gamma_n dt = 0.18 at t_c/50): the
  // spheres still separate slowly, nothing blows up, and e converges to 0.01 as dt shrinks.
  const Impact coarse = HeadOn(0.01, kTc / 50);
  EXPECT_TRUE(std::isfinite(coarse.e_realised));
  EXPECT_GE(coarse.e_realised, 0.0);
  EXPECT_LT(coarse.e_realised, 0.02);
  EXPECT_EQ(coarse.warnings.total(), 0);
  const Impact fine = HeadOn(0.01, kTc / 800);
  EXPECT_LT(std::fabs(fine.e_realised - 0.01), std::fabs(coarse.e_realised - 0.01));
  EXPECT_NEAR(fine.e_realised, 0.01, 0.1 * 0.01);
}

TEST(ImpactTest, FrictionDoesNotChangeAHeadOnImpact) {
  const Impact a = HeadOn(0.87, kTc / 50, 0.5, 0.0);
  const Impact b = HeadOn(0.87, kTc / 50, 0.5, 0.7);
  EXPECT_NEAR(a.e_realised, b.e_realised, 1e-12);
}

}  // namespace
}  // namespace tumbler::sim
