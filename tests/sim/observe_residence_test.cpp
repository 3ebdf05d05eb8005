// Residence observer on a synthetic tracer path with a known truth: solid-body rotation through
// the bed arc |phi| < phi_b = acos(-h/rho), so tau/T = phi_b / pi exactly (core geometry's
// TauOverT(rho, h)), then a flowing-layer pass of prescribed length t_fl = 0.08 T.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "sim/observe_synthetic.h"
#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/sim/observer.h"

namespace tumbler::sim {
namespace {

constexpr double kR = 0.02, kd = 0.002;
constexpr double kOmega = std::numbers::pi, kT = 2.0;

ObserverContext Context(double fill, int tracer) { return synthetic::SphereContext(kR, kd, fill, tracer); }

void Check(double fill) {
  const int n = 3, tracer = 1;
  const ObserverContext ctx = Context(fill, tracer);
  const double t_end = 6 * kT, t_fl = 0.08 * kT, gap = 0.5 * kd;
  const synthetic::Path path =
      synthetic::MakePath(kR, ctx.level, kOmega, 0.004, 0.0, gap, t_fl, [](double) { return 0.0; }, t_end);
  const double rho = std::sqrt((kR - gap) * (kR - gap) - 0.004 * 0.004);
  const double truth = TauOverT(rho, ctx.level);
  auto obs = MakeResidenceObserver(ctx);
  const double dt = obs->sampling().interval;
  ASSERT_NEAR(dt, kT / 200, 1e-12);
  std::vector<double> x(3 * n, 0.0), v(3 * n, 0.0);
  for (double t = 0; t <= t_end; t += dt) {
    Eigen::Vector3d p, u;
    path.At(t, &p, &u);
    for (int a = 0; a < 3; ++a) x[3 * tracer + a] = p[a], v[3 * tracer + a] = u[a];
    // the other beads sit still at the origin: not in solid-body rotation about their position
    // only if they move; they are not looked at anyway
    ObservedFrame f;
    f.time = t;
    f.frame.position = x;
    f.frame.velocity = v;
    obs->Observe(f);
  }
  const Observations out = obs->Finish();
  ASSERT_EQ(out.tables.size(), 1u);
  const ObservationTable& t = out.tables[0];
  EXPECT_EQ(t.name, "residence");
  EXPECT_EQ(t.Find("tau_over_T")->unit, "1");
  const auto stays = path.CompleteStays(t_end - dt);
  ASSERT_GE(stays.size(), 4u);
  // rows: each complete stay followed by another one
  EXPECT_EQ(t.rows(), stays.size() - 1);
  std::printf("fill %.1f: %zu cycles, tau/T truth %.4f, first measured %.4f\n", fill, t.rows(), truth,
              t.rows() ? t.Real("tau_over_T")[0] : -1.0);
  for (std::size_t r = 0; r < t.rows(); ++r) {
    // midpoint boundaries: each end within half a sample, so the length within one sample
    EXPECT_NEAR(t.Real("tau_over_T")[r], truth, dt / kT + 1e-12) << "fill " << fill << " row " << r;
    EXPECT_NEAR(t.Real("tau_fl_over_T")[r], t_fl / kT, dt / kT + 1e-12) << "fill " << fill << " row " << r;
    EXPECT_DOUBLE_EQ(t.Real("z")[r], 0.004);
  }
}

TEST(ObserveResidence, HalfFillTauOverTIsOneHalfAtTheEquatorSlice) { Check(0.5); }
TEST(ObserveResidence, ThirtyPercentFillMatchesTheBedArc) { Check(0.3); }
TEST(ObserveResidence, SeventyPercentFillMatchesTheBedArc) { Check(0.7); }

TEST(ObserveResidence, NoTracerIsAnInputError) {
  EXPECT_THROW(MakeResidenceObserver(Context(0.5, -1)), InputError);
}

}  // namespace
}  // namespace tumbler::sim
