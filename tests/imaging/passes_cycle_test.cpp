// Pass counting from the cycle time (imaging/passes.h, core/cycle.h) on synthetic sightings of
// known cycles: a tracer goes round stays of tau = tau_geom(z) + 0.04 T (Table II: the stay
// exceeds geometry by 0.03-0.09 T) jittered by sigma 0.02 T, and flowing-layer passages of
// tau_fl jittered by 0.015 T (Table II's sigma: 0.005-0.015 T), tau_fl/T from 0.05 to 0.25; it is
// seen in a random third of its stays, at the middle of the stay +- 0.02 T (a partial view), and
// its z random-walks (2.5 mm per cycle). Truth: the number of cycles between two sightings.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/cycle.h"
#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/imaging/passes.h"

namespace tumbler::imaging {
namespace {

constexpr double kD = 0.14, kRpm = 30.0, kT = 2.0;

struct Synthetic {
  std::vector<Sighting> sightings;
  std::vector<int> true_n;  // per consecutive pair
  double mean_offset = 0;   // s: the mean of (cycle - tau_geom) over the cycles
};

Synthetic Make(double fill, double tau_fl_T, unsigned seed, int cycles = 2000, double seen = 0.33) {
  const Tumbler sphere = Tumbler::Sphere(kD);
  const double h = SolveFreeSurface(sphere, FreeSurfaceOptions{fill, 2}).level;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Synthetic s;
  double t = 0.0, z = 0.0, off_sum = 0.0;
  int since = -1;
  for (int k = 0; k < cycles; ++k) {
    const double tg = kT * TauOverT(sphere.Radius(z), h);
    const double stay = tg + kT * (0.04 + 0.02 * g(rng));
    const double fl = kT * std::max(0.01, tau_fl_T + 0.015 * g(rng));
    off_sum += stay + fl - tg;
    if (u(rng) < seen) {
      Sighting si;
      si.wall_ok = true;
      si.z = z;
      si.t_mid = t + 0.5 * stay + 0.02 * kT * g(rng);
      si.first_frame = si.last_frame = static_cast<std::int64_t>(si.t_mid * 30);
      if (since >= 0) s.true_n.push_back(since);
      s.sightings.push_back(si);
      since = 0;
    }
    if (since >= 0) ++since;
    t += stay + fl;
    z = std::clamp(z + 0.0025 * g(rng), -0.8 * 0.5 * kD, 0.8 * 0.5 * kD);
  }
  // true_n[i]: cycles between sighting i and i+1 (counted at the next sighting)
  s.mean_offset = off_sum / cycles;
  return s;
}

ComputePassesOptions Options(double fill) {
  ComputePassesOptions o;
  o.rpm = kRpm;
  o.diameter = kD;
  o.fill = fill;
  return o;
}

// Fraction of the pairs within 6 true passes whose n is right (a pair dropped as n > 6 or n = 0
// counts as wrong).
double RightFraction(const Synthetic& s, const PassesSummary& p, int* pairs) {
  int right = 0, total = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i + 1 < s.sightings.size(); ++i) {
    const int n = s.true_n[i];
    const Pass* found = nullptr;
    while (j < p.passes.size() && p.passes[j].t_first < s.sightings[i].t_mid) ++j;
    if (j < p.passes.size() && p.passes[j].t_first == s.sightings[i].t_mid) found = &p.passes[j];
    if (n > 6) continue;
    ++total;
    if (found && found->n_passes == n) ++right;
  }
  *pairs = total;
  return total ? static_cast<double>(right) / total : 0.0;
}

class CycleFromIntervals : public ::testing::TestWithParam<double> {};

TEST_P(CycleFromIntervals, NRightForAtLeast98PercentOfPairsWithinSixPasses) {
  const double tau_fl = GetParam();
  for (double fill : {0.5, 0.3}) {
    const Synthetic s = Make(fill, tau_fl, 17 + static_cast<unsigned>(100 * tau_fl));
    const PassesSummary p = ComputePasses(s.sightings, Options(fill));
    int pairs = 0;
    const double right = RightFraction(s, p, &pairs);
    ASSERT_GT(pairs, 400);
    EXPECT_EQ(p.cycle_source, CycleSource::kEstimate);
    EXPECT_GE(right, 0.98) << "f " << fill << " tau_fl/T " << tau_fl << ": " << pairs << " pairs";
    EXPECT_NEAR(p.cycle_offset / kT, s.mean_offset / kT, 0.01) << "f " << fill << " tau_fl/T " << tau_fl;
    EXPECT_GT(p.integer_fraction, 0.9);
    // The geometric stay alone (the old count) gets n wrong for many pairs: the same check fails.
    ComputePassesOptions geo = Options(fill);
    geo.cycle = CycleSource::kGeometry;
    const PassesSummary pg = ComputePasses(s.sightings, geo);
    int pg_pairs = 0;
    const double right_geo = RightFraction(s, pg, &pg_pairs);
    std::printf(
        "f %.1f tau_fl/T %.2f: %d pairs, n right %.4f (geometry alone %.3f); offset %.4f T (truth %.4f T); "
        "within 0.25: %.3f (geometry %.3f)\n",
        fill, tau_fl, pairs, right, right_geo, p.cycle_offset / kT, s.mean_offset / kT, p.integer_fraction,
        pg.integer_fraction);
    EXPECT_LT(right_geo, 0.9) << "f " << fill << " tau_fl/T " << tau_fl;
    EXPECT_LT(pg.integer_fraction, p.integer_fraction);
  }
}

INSTANTIATE_TEST_SUITE_P(TauFl, CycleFromIntervals, ::testing::Values(0.05, 0.10, 0.15, 0.20, 0.25));

TEST(CycleCount, AGivenCycleIsUsedAsGiven) {
  const Synthetic s = Make(0.5, 0.13, 3, 600);
  ComputePassesOptions o = Options(0.5);
  o.cycle = CycleSource::kGiven;
  o.cycle_offset = s.mean_offset;
  o.cycle_origin = "test";
  const PassesSummary p = ComputePasses(s.sightings, o);
  EXPECT_EQ(p.cycle_source, CycleSource::kGiven);
  EXPECT_EQ(p.cycle_origin, "test");
  EXPECT_DOUBLE_EQ(p.cycle_offset, s.mean_offset);
  EXPECT_NEAR(p.cycle_equator, 0.5 * kT + s.mean_offset, 1e-12);
  int pairs = 0;
  EXPECT_GE(RightFraction(s, p, &pairs), 0.98);
}

TEST(CycleCount, TooFewIntervalsFallBackToGeometryAndSaySo) {
  Synthetic s = Make(0.5, 0.1, 4, 12, 0.5);
  s.sightings.resize(4);
  const PassesSummary p = ComputePasses(s.sightings, Options(0.5));
  EXPECT_EQ(p.cycle_source, CycleSource::kGeometry);
  EXPECT_DOUBLE_EQ(p.cycle_offset, 0.0);
  EXPECT_NE(p.cycle_origin.find("no estimate"), std::string::npos) << p.cycle_origin;
}

TEST(CycleFit, ExactMultiplesGiveTheOffsetAndFractionOne) {
  // dt = n (tau + offset) exactly, offset 0.2 T, n = 1..6, tau varying with the pair.
  std::vector<double> dt, tg;
  for (int i = 0; i < 60; ++i) {
    const double tau = kT * (0.45 + 0.001 * i);
    const int n = 1 + i % 6;
    dt.push_back(n * (tau + 0.2 * kT));
    tg.push_back(tau);
  }
  const core::CycleFit f = core::FitCycleOffset(dt, tg, kT);
  ASSERT_TRUE(f.ok) << f.note;
  EXPECT_NEAR(f.offset, 0.2 * kT, 1e-9);
  EXPECT_DOUBLE_EQ(f.fraction, 1.0);
  EXPECT_EQ(f.pairs, 60);
  // Half the cycle (every interval is also a multiple of it) lies outside the default range.
  EXPECT_THROW(core::FitCycleOffset(dt, std::vector<double>(3, 1.0), kT), InputError);
  core::CycleFitOptions bad;
  bad.max_offset = bad.min_offset;
  EXPECT_THROW(core::FitCycleOffset(dt, tg, kT, bad), InputError);
}

// A cycle longer than the default range allows (a small tumbler at f = 30 %: ~1 T, offset ~0.6 T
// beyond max_offset 0.4 T): the grid finds half the cycle (every interval is an even multiple of
// it), and the half-cycle guard doubles it: n right again, the offset the truth's.
TEST(CycleCount, ACycleBeyondTheRangeIsFoundByTheHalfCycleGuard) {
  const Synthetic s = Make(0.3, 0.55, 23);
  ASSERT_GT(s.mean_offset / kT, 0.55);  // beyond the default range [-0.1, 0.4] T
  const PassesSummary p = ComputePasses(s.sightings, Options(0.3));
  int pairs = 0;
  EXPECT_GE(RightFraction(s, p, &pairs), 0.98);
  EXPECT_NEAR(p.cycle_offset / kT, s.mean_offset / kT, 0.01);
  EXPECT_NE(p.cycle_origin.find("it was half the cycle"), std::string::npos) << p.cycle_origin;
  // Without the guard: half the cycle, every n doubled.
  ComputePassesOptions off = Options(0.3);
  off.cycle_fit.min_odd_share = 0.0;
  const PassesSummary half = ComputePasses(s.sightings, off);
  EXPECT_LT(RightFraction(s, half, &pairs), 0.1);
  // A cycle inside the range is left alone.
  const Synthetic normal = Make(0.3, 0.15, 24);
  const PassesSummary pn = ComputePasses(normal.sightings, Options(0.3));
  EXPECT_EQ(pn.cycle_origin.find("half the cycle"), std::string::npos) << pn.cycle_origin;
  EXPECT_GE(RightFraction(normal, pn, &pairs), 0.98);
}

}  // namespace
}  // namespace tumbler::imaging
