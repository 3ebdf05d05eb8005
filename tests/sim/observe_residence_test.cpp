// Residence observer on a synthetic tracer path with a known truth: solid-body rotation through
// the bed arc |phi| < phi_b = acos(-h/rho), so tau/T = phi_b / pi exactly (core geometry's
// TauOverT(rho, h)), then a flowing-layer pass of prescribed length t_fl = 0.08 T. The bed arc
// is what the "solid-body" method cuts; the default "wall" method (the tracer seen at the wall)
// also keeps the ends of the flowing pass that run within 0.75 d of the wall, so its stays are
// at least the arc, and its cycles (stay start to stay start) are the same.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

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

struct Measured {
  std::vector<double> tau, tau_fl, cycle;
};

Measured Observe(double fill, ResidenceMethod method, double* truth, double* dt_out, std::size_t* stays_out) {
  const int n = 3, tracer = 1;
  const ObserverContext ctx = Context(fill, tracer);
  const double t_end = 6 * kT, t_fl = 0.08 * kT, gap = 0.5 * kd;
  const synthetic::Path path = synthetic::MakePath(
      kR, ctx.level, kOmega, 0.004, 0.0, gap, t_fl, [](double) { return 0.0; }, t_end);
  const double rho = std::sqrt((kR - gap) * (kR - gap) - 0.004 * 0.004);
  *truth = TauOverT(rho, ctx.level);
  ResidenceOptions ro;
  ro.method = method;
  auto obs = MakeResidenceObserver(ctx, ro);
  const double dt = obs->sampling().interval;
  EXPECT_NEAR(dt, kT / 200, 1e-12);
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
  if (out.tables.size() != 1u) {
    ADD_FAILURE() << "expected one table";
    return {};
  }
  const ObservationTable& t = out.tables[0];
  EXPECT_EQ(t.name, "residence");
  EXPECT_EQ(t.Find("tau_over_T")->unit, "1");
  EXPECT_EQ(t.attributes.at("method"), ToString(method));
  *dt_out = dt;
  *stays_out = path.CompleteStays(t_end - dt).size();
  Measured m;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    m.tau.push_back(t.Real("tau_over_T")[r]);
    m.tau_fl.push_back(t.Real("tau_fl_over_T")[r]);
    m.cycle.push_back(t.Real("cycle_over_T")[r]);
    EXPECT_DOUBLE_EQ(t.Real("z")[r], 0.004);
  }
  return m;
}

void Check(double fill) {
  double truth = 0, dt = 0;
  std::size_t stays = 0;
  const Measured m = Observe(fill, ResidenceMethod::kSolidBody, &truth, &dt, &stays);
  ASSERT_GE(stays, 4u);
  // rows: each complete stay followed by another one
  EXPECT_EQ(m.tau.size(), stays - 1);
  std::printf("fill %.1f: %zu cycles, tau/T truth %.4f, first measured %.4f\n", fill, m.tau.size(), truth,
              m.tau.empty() ? -1.0 : m.tau[0]);
  const double t_fl = 0.08 * kT;
  for (std::size_t r = 0; r < m.tau.size(); ++r) {
    // midpoint boundaries: each end within half a sample, so the length within one sample
    EXPECT_NEAR(m.tau[r], truth, dt / kT + 1e-12) << "fill " << fill << " row " << r;
    EXPECT_NEAR(m.tau_fl[r], t_fl / kT, dt / kT + 1e-12) << "fill " << fill << " row " << r;
  }
  // The wall method on the same path: stays at least the arc, the same cycles.
  const Measured w = Observe(fill, ResidenceMethod::kWall, &truth, &dt, &stays);
  ASSERT_EQ(w.tau.size(), m.tau.size());
  for (std::size_t r = 0; r < w.tau.size(); ++r) {
    EXPECT_GE(w.tau[r], truth - dt / kT - 1e-12) << "fill " << fill << " row " << r;
    EXPECT_NEAR(w.cycle[r], m.cycle[r], 2 * dt / kT + 1e-12) << "fill " << fill << " row " << r;
  }
}

TEST(ObserveResidence, HalfFillTauOverTIsOneHalfAtTheEquatorSlice) { Check(0.5); }
TEST(ObserveResidence, ThirtyPercentFillMatchesTheBedArc) { Check(0.3); }
TEST(ObserveResidence, SeventyPercentFillMatchesTheBedArc) { Check(0.7); }

// Several tracers: each its own stays, the rows pooled with each tracer's particle id; a bead
// that is not a tracer (bead 1, on the same kind of path) gives no rows.
TEST(ObserveResidence, EveryTracerGivesItsOwnCyclesUnderItsId) {
  ObserverContext ctx = Context(0.5, -1);
  ctx.tracer_ids = {2, 0};
  const double t_end = 6 * kT, t_fl = 0.08 * kT, gap = 0.5 * kd;
  const double zs[3] = {0.004, -0.009, -0.006};
  synthetic::Beads beads;
  for (double z : zs)
    beads.Add(synthetic::MakePath(
                  kR, ctx.level, kOmega, z, 0.0, gap, t_fl, [](double) { return 0.0; }, t_end),
              0);
  const std::vector<synthetic::Path>& paths = beads.paths;
  ResidenceOptions ro;
  ro.method = ResidenceMethod::kSolidBody;
  auto obs = MakeResidenceObserver(ctx, ro);
  const double dt = obs->sampling().interval;
  synthetic::Feed(*obs, beads, dt, t_end);
  const Observations out = obs->Finish();
  ASSERT_EQ(out.tables.size(), 1u);
  const ObservationTable& t = out.tables[0];
  ASSERT_NE(t.Find("id"), nullptr);
  EXPECT_EQ(t.attributes.at("tracer_ids"), "2,0");
  std::size_t rows_of[3] = {0, 0, 0};
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const std::int64_t id = t.Integer("id")[r];
    ASSERT_TRUE(id == 0 || id == 2) << "row " << r << ": id " << id;
    ++rows_of[id];
    const double z = zs[id];
    EXPECT_DOUBLE_EQ(t.Real("z")[r], z) << "row " << r;
    const double rho = std::sqrt((kR - gap) * (kR - gap) - z * z);
    EXPECT_NEAR(t.Real("tau_over_T")[r], TauOverT(rho, ctx.level), dt / kT + 1e-12) << "row " << r;
  }
  EXPECT_EQ(rows_of[0], paths[0].CompleteStays(t_end - dt).size() - 1);
  EXPECT_EQ(rows_of[2], paths[2].CompleteStays(t_end - dt).size() - 1);
  EXPECT_GE(rows_of[0], 3u);
  // the first tracer named comes first
  EXPECT_EQ(t.Integer("id")[0], 2);
}

TEST(ObserveResidence, NoTracerIsAnInputError) { EXPECT_THROW(MakeResidenceObserver(Context(0.5, -1)), InputError); }

}  // namespace
}  // namespace tumbler::sim
