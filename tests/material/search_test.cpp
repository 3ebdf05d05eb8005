#include "tumbler/material/search.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace tumbler::material {
namespace {

// A smooth bowl with its minimum at (0.3, -0.2) inside the box.
double Bowl(const std::vector<double>& u) { return 10.0 * std::pow(u[0] - 0.3, 2) + 5.0 * std::pow(u[1] + 0.2, 2); }

TEST(Search, MethodNamesRoundTrip) {
  for (Method m : {Method::kFactorial, Method::kBobyqa, Method::kNelderMead}) EXPECT_EQ(ParseMethod(MethodName(m)), m);
  EXPECT_FALSE(ParseMethod("cma-es").has_value());
}

TEST(Search, BobyqaFindsTheMinimumOfASmoothBowl) {
  SearchOptions o;
  o.method = Method::kBobyqa;
  o.budget = 40;
  o.tolerance = 1e-6;
  const SearchResult r = MinimizeNoisy(2, o, Bowl);
  ASSERT_EQ(r.best.size(), 2u);
  EXPECT_NEAR(r.best[0], 0.3, 1e-3);
  EXPECT_NEAR(r.best[1], -0.2, 1e-3);
  EXPECT_LE(r.points.size(), 40u);
  EXPECT_EQ(r.points.size(), r.values.size());
  EXPECT_DOUBLE_EQ(r.points.front()[0], 0.0);  // from the centre of the box
}

TEST(Search, NelderMeadFindsTheMinimumOfASmoothBowl) {
  SearchOptions o;
  o.method = Method::kNelderMead;
  o.budget = 200;
  o.tolerance = 1e-6;
  const SearchResult r = MinimizeNoisy(2, o, Bowl);
  EXPECT_NEAR(r.best[0], 0.3, 1e-2);
  EXPECT_NEAR(r.best[1], -0.2, 1e-2);
}

TEST(Search, StaysInTheBoxWhenTheMinimumIsOutside) {
  SearchOptions o;
  o.budget = 30;
  const SearchResult r = MinimizeNoisy(1, o, [](const std::vector<double>& u) { return std::pow(u[0] - 3.0, 2); });
  for (const auto& p : r.points) {
    EXPECT_GE(p[0], -1.0);
    EXPECT_LE(p[0], 1.0);
  }
  EXPECT_NEAR(r.best[0], 1.0, 1e-3);
}

TEST(Search, SpendsNoMoreThanTheBudgetOnANoisyObjective) {
  // Bowl plus a deterministic rough term of amplitude 0.5 (a DEM run's noise: its own seed per point).
  auto noisy = [](const std::vector<double>& u) { return Bowl(u) + 0.5 * std::sin(997.0 * u[0] + 331.0 * u[1]); };
  for (Method m : {Method::kBobyqa, Method::kNelderMead}) {
    SearchOptions o;
    o.method = m;
    o.budget = 9;
    const SearchResult r = MinimizeNoisy(2, o, noisy);
    EXPECT_LE(r.points.size(), 9u) << MethodName(m);
    EXPECT_GE(r.points.size(), 4u) << MethodName(m);
    EXPECT_TRUE(std::isfinite(r.best_value));
    EXPECT_FALSE(r.stop.empty());
  }
}

TEST(Search, ARunThatMeasuredNothingIsNotTheBest) {
  SearchOptions o;
  o.budget = 12;
  const SearchResult r =
      MinimizeNoisy(2, o, [](const std::vector<double>& u) { return u[0] > 0.1 ? std::nan("") : Bowl(u); });
  EXPECT_TRUE(std::isfinite(r.best_value));
  EXPECT_LE(r.best[0], 0.1);
}

TEST(Search, RefusesWhatIsNotASearch) {
  SearchOptions o;
  o.method = Method::kFactorial;
  EXPECT_THROW(MinimizeNoisy(2, o, Bowl), std::invalid_argument);
  o.method = Method::kBobyqa;
  o.budget = 3;
  EXPECT_THROW(MinimizeNoisy(2, o, Bowl), std::invalid_argument);
  EXPECT_THROW(MinimizeNoisy(0, SearchOptions{}, Bowl), std::invalid_argument);
}

}  // namespace
}  // namespace tumbler::material
