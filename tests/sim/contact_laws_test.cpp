// The two tangential laws (contact_laws.h) on one contact, against what each formula says:
// Cundall-Strack (F_t = -k_s zeta, capped) and appendix B as printed
// (F_t = -min(mu |F_n|, k_s |zeta|) v_t / |v_t|).
#include "tumbler/sim/contact_laws.h"

#include <cmath>

#include <gtest/gtest.h>

namespace tumbler::sim {
namespace {

constexpr double kN[3] = {0.0, 1.0, 0.0};  // contact normal
constexpr double kKs = 800.0, kMu = 0.5, kFn = 0.02, kDt = 1e-6;

template <class Law>
struct Contact {
  typename Law::Params p = Law::Make(ContactCoefficients{0.0, 0.0, kKs, kMu});
  double zeta[3] = {0.0, 0.0, 0.0};
  double ft[3] = {0.0, 0.0, 0.0};
  void Slip(double vx, int steps) {
    const double vt[3] = {vx, 0.0, 0.0};
    for (int k = 0; k < steps; ++k) Law::Evaluate(p, kN, vt, kFn, kDt, zeta, ft);
  }
};

TEST(ContactLaws, BelowTheCapBothLawsAreTheSpring) {
  Contact<CundallStrackSpring> cs;
  Contact<SlipDirectionSpring> sd;
  cs.Slip(0.01, 100);  // zeta = 1e-6 m: k_s zeta = 8e-4 N < mu F_n = 1e-2 N
  sd.Slip(0.01, 100);
  EXPECT_NEAR(cs.zeta[0], 1e-6, 1e-15);
  EXPECT_NEAR(sd.zeta[0], 1e-6, 1e-15);
  EXPECT_NEAR(cs.ft[0], -kKs * 1e-6, 1e-12);
  EXPECT_NEAR(sd.ft[0], -kKs * 1e-6, 1e-12);
}

TEST(ContactLaws, SlidingIsCappedAtMuFnAndOnlyCundallStrackRescalesZeta) {
  Contact<CundallStrackSpring> cs;
  Contact<SlipDirectionSpring> sd;
  cs.Slip(0.1, 1000);  // zeta would be 1e-4 m: k_s zeta = 0.08 N > mu F_n = 0.01 N
  sd.Slip(0.1, 1000);
  EXPECT_NEAR(cs.ft[0], -kMu * kFn, 1e-12);
  EXPECT_NEAR(sd.ft[0], -kMu * kFn, 1e-12);
  EXPECT_NEAR(cs.zeta[0], kMu * kFn / kKs, 1e-15);  // rescaled to the cap
  EXPECT_NEAR(sd.zeta[0], 1e-4, 1e-12);             // the whole integral of the slip
}

TEST(ContactLaws, OnAReversalOnlyCundallStrackPushesBack) {
  Contact<CundallStrackSpring> cs;
  Contact<SlipDirectionSpring> sd;
  cs.Slip(0.01, 100);
  sd.Slip(0.01, 100);
  // The slip turns round: the spring (stretched in +x) still pulls -x, while appendix B's force
  // follows the new slip direction at once.
  cs.Slip(-0.001, 1);
  sd.Slip(-0.001, 1);
  const double zeta = 1e-6 - 1e-9;
  EXPECT_NEAR(cs.ft[0], -kKs * zeta, 1e-12);
  EXPECT_NEAR(sd.ft[0], +kKs * zeta, 1e-12);
  // No slip at all: no force from appendix B (sign(0) = 0); the spring keeps its force.
  cs.Slip(0.0, 1);
  sd.Slip(0.0, 1);
  EXPECT_NEAR(cs.ft[0], -kKs * zeta, 1e-12);
  EXPECT_EQ(sd.ft[0], 0.0);
  EXPECT_EQ(sd.ft[1], 0.0);
  EXPECT_EQ(sd.ft[2], 0.0);
}

TEST(ContactLaws, TheHistoryStaysInTheTangentPlaneWithItsLength) {
  Contact<SlipDirectionSpring> sd;
  sd.Slip(0.01, 100);
  // The contact turns by 30 degrees about z: the old zeta (along x) is projected on the new
  // tangent plane and keeps its length, then the new slip adds to it.
  const double a = M_PI / 6, n[3] = {-std::sin(a), std::cos(a), 0.0};
  const double vt[3] = {0.0, 0.0, 0.0};
  SlipDirectionSpring::Evaluate(sd.p, n, vt, kFn, kDt, sd.zeta, sd.ft);
  const double zn = sd.zeta[0] * n[0] + sd.zeta[1] * n[1] + sd.zeta[2] * n[2];
  EXPECT_NEAR(zn, 0.0, 1e-18);
  EXPECT_NEAR(std::hypot(sd.zeta[0], sd.zeta[1], sd.zeta[2]), 1e-6, 1e-15);
}

}  // namespace
}  // namespace tumbler::sim
