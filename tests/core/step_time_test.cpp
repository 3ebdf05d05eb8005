// StepTime (step_time.h): steps x dt as the decimal product, against strtod of the product
// written out in decimal (an independent correctly rounded conversion).
#include "tumbler/core/step_time.h"

#include <cstdlib>
#include <random>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace tumbler {
namespace {

TEST(StepTime, WholeSecondsAreExact) {
  EXPECT_EQ(StepTime(300000, 1e-5), 3.0);
  EXPECT_EQ(StepTime(600000, 1e-5), 6.0);
  EXPECT_EQ(StepTime(2000, 1e-5), 0.02);
  EXPECT_EQ(StepTime(0, 1e-5), 0.0);
  EXPECT_EQ(StepTime(7, 0.25), 1.75);
  // What summing does instead (the old times): 300000 additions of 1e-5 miss 3.
  double sum = 0;
  for (int i = 0; i < 300000; ++i) sum += 1e-5;
  EXPECT_NE(sum, 3.0);
  // dt = t_c / steps_per_collision as the engine computes it is still short.
  EXPECT_EQ(StepTime(300000, 1e-4 / 10), 3.0);
}

// The decimal product: digits of steps x mantissa, then the exponent.
double Decimal(std::int64_t steps, double dt) {
  const std::string shortest = fmt::format("{}", dt);  // e.g. "1e-05", "1.25e-06", "0.001"
  std::string digits;
  int exp10 = 0, frac = 0;
  bool point = false;
  std::size_t i = 0;
  for (; i < shortest.size() && shortest[i] != 'e'; ++i) {
    if (shortest[i] == '.')
      point = true;
    else {
      digits += shortest[i];
      if (point) ++frac;
    }
  }
  if (i < shortest.size()) exp10 = std::atoi(shortest.c_str() + i + 1);
  const long long m = std::stoll(digits);
  return std::strtod(fmt::format("{}e{}", static_cast<long long>(steps) * m, exp10 - frac).c_str(), nullptr);
}

TEST(StepTime, EqualsTheCorrectlyRoundedDecimalProduct) {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<std::int64_t> steps(1, 50'000'000);
  const double dts[] = {1e-5, 2e-6, 5e-5, 1.25e-6, 3e-7, 1e-4 / 10, 2.5e-5, 0.001, 7e-6};
  for (double dt : dts)
    for (int k = 0; k < 2000; ++k) {
      const std::int64_t n = steps(rng);
      ASSERT_EQ(StepTime(n, dt), Decimal(n, dt)) << n << " x " << dt;
    }
}

TEST(StepTime, LongDtFallsBackToTheProductOfDoubles) {
  const double dt = 1.0000000000000002e-05;  // 17 significant digits: no short decimal
  EXPECT_EQ(StepTime(123456789, dt), 123456789.0 * dt);
}

}  // namespace
}  // namespace tumbler
