// The wall cycle from a passes table (core/cycle.h WallCycleFromPasses) on synthetic passes of
// known cycles: G beads, each with its own mean excess over the geometric stay (the beads differ:
// depth, neighbours) and a jitter per cycle. Truth: the generator's mean excess; the clustered
// standard error against the spread of the estimate over many replicas.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/cycle.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/observations.h"

namespace tumbler::core {
namespace {

constexpr double kD = 0.03, kT = 1.5, kW = 0.5 * kD;

struct Scene {
  Tumbler sphere = Tumbler::Sphere(kD);
  double level = SolveFreeSurface(Tumbler::Sphere(kD), FreeSurfaceOptions{0.3, 2}).level;
  double Tau(double z) const { return TauOverT(sphere.Radius(z), level); }
};

// `beads` beads of `per_bead` single-cycle intervals each, bead b's excess offset + N(0, between)
// and each cycle's + N(0, within), in T (n_passes 1); z uniform in |z| < 0.6 w (where the surface cuts every slice), dz
// ~ 1 mm. Plus rows that must not count: two cycles, a split stay of 0.1 T (n_passes 1, as the simulation's observer
// writes it), and intervals beginning before `from`.
ObservationTable Passes(const Scene& s, unsigned seed, int beads, int per_bead, double offset, double between,
                        double within, double from, double* true_mean = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.6 * kW, 0.6 * kW);
  std::vector<double> z, dz, t1, t2;
  std::vector<std::int64_t> n, id;
  double sum = 0.0;
  int count = 0;
  for (int b = 0; b < beads; ++b) {
    const double mine = offset + between * g(rng);
    double t = from;
    for (int k = 0; k < per_bead; ++k) {
      const double za = u(rng), dza = 0.001 * g(rng);
      const double x = mine + within * g(rng);
      const double cycle = kT * (0.5 * (s.Tau(za) + s.Tau(za + dza)) + x);
      z.push_back(za), dz.push_back(dza), t1.push_back(t), t2.push_back(t + cycle), n.push_back(1), id.push_back(b);
      sum += x, ++count;
      t += cycle;
    }
    // not single cycles (two cycles; a split stay, whatever the table's n_passes says), or
    // before `from`: never counted
    z.push_back(0.0), dz.push_back(0.0), t1.push_back(t), t2.push_back(t + 1.9 * kT), n.push_back(2), id.push_back(b);
    z.push_back(0.0), dz.push_back(0.0), t1.push_back(t), t2.push_back(t + 0.1 * kT), n.push_back(1), id.push_back(b);
    z.push_back(0.0), dz.push_back(0.0), t1.push_back(from - 1.0), t2.push_back(from - 1.0 + 9.0 * kT);
    n.push_back(1), id.push_back(b);
  }
  if (true_mean) *true_mean = sum / count;
  ObservationTable t;
  t.name = "passes";
  t.AddReal("z", "m", z);
  t.AddReal("dz", "m", dz);
  t.AddInteger("n_passes", "1", n);
  t.AddReal("t_first", "s", t1);
  t.AddReal("t_second", "s", t2);
  t.AddInteger("id", "1", id);
  return t;
}

TEST(WallCycle, RecoversTheExcessOverTheGeometricStayAndTheCycleAtTheEquator) {
  const Scene s;
  double truth = 0.0;
  const ObservationTable t = Passes(s, 7, 30, 20, 0.30, 0.02, 0.05, 0.75, &truth);
  const WallCycle w = WallCycleFromPasses(t, s.sphere, s.level, kT, 0.75);
  ASSERT_TRUE(w.ok) << w.note;
  EXPECT_EQ(w.candidates, 660);  // the rows before `from` left out
  EXPECT_EQ(w.intervals, 600);   // and the two cycles and split stays
  EXPECT_EQ(w.beads, 30);
  EXPECT_NEAR(w.offset_over_T, truth, 1e-12);  // the sample mean of the single cycles' excess
  EXPECT_NEAR(w.cycle_equator_over_T, s.Tau(0.0) + w.offset_over_T, 1e-12);
  EXPECT_GT(s.Tau(0.0), 0.3);  // f = 30 %: the equator's stay is below T/2, not zero
  EXPECT_LT(s.Tau(0.0), 0.5);
}

// Successive cycles of one bead are correlated (its own mean), so the standard error must count
// beads, not intervals: over 300 replicas the reported SE matches the estimates' spread, where
// the naive sd/sqrt(N) would be half of it.
TEST(WallCycle, StandardErrorIsClusteredByBead) {
  const Scene s;
  const int replicas = 300;
  double sum = 0.0, sum2 = 0.0, se_mean = 0.0;
  for (int r = 0; r < replicas; ++r) {
    const ObservationTable t = Passes(s, 100 + r, 12, 10, 0.30, 0.04, 0.05, 0.0);
    const WallCycle w = WallCycleFromPasses(t, s.sphere, s.level, kT, 0.0);
    ASSERT_TRUE(w.ok) << w.note;
    sum += w.offset_over_T, sum2 += w.offset_over_T * w.offset_over_T;
    se_mean += w.se_over_T / replicas;
  }
  const double mean = sum / replicas, sd = std::sqrt(sum2 / replicas - mean * mean);
  EXPECT_NEAR(mean, 0.30, 4.0 * sd / std::sqrt(replicas));
  EXPECT_NEAR(se_mean / sd, 1.0, 0.15) << "clustered SE " << se_mean << ", spread " << sd;
  // sd/sqrt(N) with N = 120 intervals: sqrt(0.04^2 + 0.05^2)/sqrt(120) = 0.0058, the spread 0.0127
  EXPECT_LT(std::sqrt((0.04 * 0.04 + 0.05 * 0.05) / 120.0), 0.6 * sd);
}

TEST(WallCycle, TooFewIntervalsOrOneBeadOrNoTimesIsNotAMeasurement) {
  const Scene s;
  const WallCycle few = WallCycleFromPasses(Passes(s, 1, 2, 2, 0.3, 0.0, 0.05, 0.0), s.sphere, s.level, kT, 0.0);
  EXPECT_FALSE(few.ok);
  EXPECT_EQ(few.intervals, 4);
  EXPECT_NE(few.note.find("4 single-cycle intervals of 2 beads"), std::string::npos) << few.note;
  const WallCycle one = WallCycleFromPasses(Passes(s, 1, 1, 50, 0.3, 0.0, 0.05, 0.0), s.sphere, s.level, kT, 0.0);
  EXPECT_FALSE(one.ok);  // one bead: no spread between beads to measure
  EXPECT_EQ(one.beads, 1);
  ObservationTable no_times = Passes(s, 1, 5, 5, 0.3, 0.0, 0.05, 0.0);
  no_times.columns.erase(no_times.columns.begin() + 3);  // t_first
  const WallCycle none = WallCycleFromPasses(no_times, s.sphere, s.level, kT, 0.0);
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.note.find("'t_first'"), std::string::npos) << none.note;
  const WallCycle no_period = WallCycleFromPasses(Passes(s, 1, 5, 5, 0.3, 0.0, 0.05, 0.0), s.sphere, s.level, 0.0, 0.0);
  EXPECT_FALSE(no_period.ok);
  EXPECT_TRUE(std::isfinite(no_period.offset_over_T));
}

}  // namespace
}  // namespace tumbler::core
