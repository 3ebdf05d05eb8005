// From design runs to parameters: a synthetic response with known truth. For observables that
// depend linearly on the parameters, known noise and noise-free runs, chi2 is exactly quadratic,
// so the profile interval must equal 1.96 x the Hessian's standard error and contain the truth.
#include "tumbler/material/estimate.h"

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

namespace tumbler::material {
namespace {

std::vector<std::vector<double>> Design(const std::vector<VaryRange>& r, int levels) {
  std::vector<std::vector<double>> pts;
  for (int i = 0; i < levels; ++i)
    for (int j = 0; j < levels; ++j)
      pts.push_back(
          {r[0].lo + (r[0].hi - r[0].lo) * i / (levels - 1), r[1].lo + (r[1].hi - r[1].lo) * j / (levels - 1)});
  return pts;
}

// observable o: a_o + b_o mu + c_o e
struct Linear {
  double a, b, c;
  double At(double mu, double e) const { return a + b * mu + c * e; }
};

std::vector<ObservableRuns> Observables(const std::vector<Linear>& laws, const std::vector<std::vector<double>>& pts,
                                        double mu, double e, double se, std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, se);
  std::vector<ObservableRuns> obs;
  for (std::size_t i = 0; i < laws.size(); ++i) {
    ObservableRuns o{"o" + std::to_string(i), "drift", "d", laws[i].At(mu, e) + noise(*rng), se, {}, {}};
    for (const auto& p : pts) o.simulated.push_back(laws[i].At(p[0], p[1])), o.simulated_se.push_back(se);
    obs.push_back(o);
  }
  return obs;
}

const std::vector<VaryRange> kRanges = {{"friction", 0.3, 1.0}, {"restitution", 0.4, 0.95}};

TEST(Estimate, RecoversBothParametersOfALinearResponse) {
  std::mt19937 rng(3);
  const std::vector<Linear> laws = {{0.0, 2.0, 0.5}, {1.0, -1.0, 1.5}, {0.5, 0.3, -2.0}, {0.2, 1.0, 1.0}};
  const auto pts = Design(kRanges, 3);
  const auto obs = Observables(laws, pts, 0.55, 0.7, 0.05, &rng);
  const Estimate e = EstimateParameters(kRanges, pts, obs);
  ASSERT_TRUE(e.ok) << e.failure;
  ASSERT_EQ(e.parameters.size(), 2u);
  for (const ParameterEstimate& p : e.parameters) {
    const double truth = p.key == "friction" ? 0.55 : 0.7;
    EXPECT_TRUE(p.identifiable);
    EXPECT_LE(p.interval_lo, truth) << p.key;
    EXPECT_GE(p.interval_hi, truth) << p.key;
    EXPECT_LT(p.interval_hi - p.interval_lo, 0.2) << p.key;  // informative
    // chi2 exactly quadratic: the profile interval is value +- 1.96 sigma (grid step 0.0035 / 0.00275)
    EXPECT_NEAR(p.interval_hi - p.interval_lo, 2 * 1.959964 * p.standard_error, 0.01) << p.key;
    EXPECT_NEAR(0.5 * (p.interval_hi + p.interval_lo), p.value, 0.005) << p.key;
  }
  EXPECT_EQ(e.dof, 2);
  EXPECT_TRUE(e.flat_directions.empty());
  EXPECT_NEAR(e.correlation[0][1], e.correlation[1][0], 1e-9);
  EXPECT_LT(std::abs(e.correlation[0][1]), 1.0);
}

TEST(Estimate, CoverageOverManyExperimentsIsNearTheConfidence) {
  std::mt19937 rng(11);
  const std::vector<Linear> laws = {
      {0.0, 2.0, 0.5}, {1.0, -1.0, 1.5}, {0.5, 0.3, -2.0}, {0.2, 1.0, 1.0}, {0, 0.5, 0.5}};
  const auto pts = Design(kRanges, 3);
  int covered = 0;
  const int trials = 200;
  EstimateOptions opt;
  opt.grid = 81;
  opt.bootstrap = 0;  // the profile's own coverage (noise-free runs: the bootstrap adds nothing)
  for (int t = 0; t < trials; ++t) {
    const Estimate e = EstimateParameters(kRanges, pts, Observables(laws, pts, 0.6, 0.65, 0.1, &rng), opt);
    const ParameterEstimate& mu = e.parameters[0];
    covered += mu.interval_lo <= 0.6 && 0.6 <= mu.interval_hi;
  }
  // 95 % nominal; the PDG scale factor S^2 >= 1 only widens: expect 90-100 %
  EXPECT_GE(covered, 180);
}

TEST(Estimate, TheBootstrapCarriesNoisyRunsIntoTheInterval) {
  // Five runs that scatter by 1 deg about a line, an experiment as noisy as one run: the surface's
  // own error is as large as the experiment's. Over many such fits the interval must still hold
  // the truth about 95 % of the time.
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::vector<VaryRange> one = {{"friction", 0.2, 1.0}};
  EstimateOptions opt;
  opt.grid = 161;
  opt.bootstrap = 200;
  int covered = 0, covered_profile = 0;
  const int trials = 100;
  for (int t = 0; t < trials; ++t) {
    std::vector<std::vector<double>> pts;
    ObservableRuns o{"repose", "repose", "deg", 20.0 + 15.0 * 0.5 + noise(rng), 1.0, {}, {}};
    for (int i = 0; i < 5; ++i) {
      const double mu = 0.2 + 0.2 * i;
      pts.push_back({mu});
      o.simulated.push_back(20.0 + 15.0 * mu + noise(rng));
      o.simulated_se.push_back(1.0);
    }
    opt.seed = t + 1;
    const ParameterEstimate mu = EstimateParameters(one, pts, {o}, opt).parameters[0];
    covered += mu.interval_lo <= 0.5 && 0.5 <= mu.interval_hi;
    covered_profile += mu.profile_lo <= 0.5 && 0.5 <= mu.profile_hi;
    EXPECT_LE(mu.interval_lo, mu.profile_lo + 1e-12);
    EXPECT_GE(mu.interval_hi, mu.profile_hi - 1e-12);
  }
  std::printf("coverage of 0.5: %d %% with the bootstrap, %d %% by the profile alone\n", covered, covered_profile);
  EXPECT_GE(covered, 88);
  EXPECT_GE(covered, covered_profile);
}

TEST(Estimate, AParameterNothingDependsOnIsNotIdentifiable) {
  std::mt19937 rng(4);
  const std::vector<Linear> laws = {{0.0, 2.0, 0.0}, {1.0, -1.0, 0.0}, {0.3, 0.7, 0.0}};  // no e dependence
  const auto pts = Design(kRanges, 3);
  const Estimate e = EstimateParameters(kRanges, pts, Observables(laws, pts, 0.5, 0.6, 0.05, &rng));
  ASSERT_TRUE(e.ok);
  EXPECT_TRUE(e.parameters[0].identifiable);
  EXPECT_NEAR(e.parameters[0].value, 0.5, 0.05);
  EXPECT_FALSE(e.parameters[1].identifiable);
  EXPECT_TRUE(std::isnan(e.parameters[1].value));
  EXPECT_NE(e.parameters[1].note.find("not identifiable"), std::string::npos);
  ASSERT_EQ(e.flat_directions.size(), 1u);
  EXPECT_NE(e.flat_directions[0].find("restitution"), std::string::npos);
}

TEST(Estimate, RunNoiseWidensTheIntervalsOverTheExperimentsOwnError) {
  // The experiment claims a tiny error, the runs scatter by 0.2 about the law: the interval is set
  // by the run-to-run scatter, not by the claimed error.
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 0.2);
  const std::vector<VaryRange> one = {{"friction", 0.2, 1.0}};
  std::vector<std::vector<double>> pts;
  ObservableRuns o{"repose", "repose", "deg", 20.0 + 15.0 * 0.6, 0.01, {}, {}};
  for (int i = 0; i < 9; ++i) {
    const double mu = 0.2 + 0.1 * i;
    pts.push_back({mu});
    o.simulated.push_back(20.0 + 15.0 * mu + noise(rng));
    o.simulated_se.push_back(0.01);
  }
  const Estimate e = EstimateParameters(one, pts, {o});
  ASSERT_TRUE(e.ok);
  EXPECT_GT(e.observables[0].noise_sd, 0.1);
  EXPECT_NEAR(e.observables[0].uncertainty, e.observables[0].noise_sd, 1e-12);
  const ParameterEstimate& mu = e.parameters[0];
  EXPECT_LE(mu.interval_lo, 0.6);
  EXPECT_GE(mu.interval_hi, 0.6);
  EXPECT_GT(mu.interval_hi - mu.interval_lo, 2 * 1.96 * 0.1 / 15.0);  // wider than the claimed 0.01 deg allows
}

TEST(Estimate, RefusesWithoutUsableObservables) {
  const Estimate e = EstimateParameters(kRanges, Design(kRanges, 3), {});
  EXPECT_FALSE(e.ok);
  EXPECT_FALSE(e.failure.empty());
}

}  // namespace
}  // namespace tumbler::material
