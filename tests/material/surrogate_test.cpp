// The quadratic response surface: exact on a quadratic, and its residual scatter measures the
// noise it is fitted through.
#include "tumbler/material/surrogate.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace tumbler::material {
namespace {

double Truth(const Eigen::VectorXd& u) {
  return 1.5 - 0.7 * u(0) + 0.2 * u(1) + 0.9 * u(0) * u(0) - 0.4 * u(0) * u(1) + 0.05 * u(1) * u(1);
}

std::vector<Eigen::VectorXd> Grid(int levels) {
  std::vector<Eigen::VectorXd> u;
  for (int i = 0; i < levels; ++i)
    for (int j = 0; j < levels; ++j)
      u.push_back(Eigen::Vector2d(-1.0 + 2.0 * i / (levels - 1), -1.0 + 2.0 * j / (levels - 1)));
  return u;
}

TEST(Surrogate, TermsOfAQuadratic) {
  EXPECT_EQ(QuadraticTerms(1), 3);
  EXPECT_EQ(QuadraticTerms(2), 6);
  EXPECT_EQ(QuadraticTerms(3), 10);
  const Eigen::VectorXd row = QuadraticRow(Eigen::Vector2d(2.0, 3.0));
  ASSERT_EQ(row.size(), 6);
  EXPECT_DOUBLE_EQ(row(4), 6.0);  // u1 u2
  EXPECT_DOUBLE_EQ(row(5), 9.0);  // u2^2
}

TEST(Surrogate, RecoversAQuadraticExactly) {
  const std::vector<Eigen::VectorXd> u = Grid(3);
  std::vector<double> y;
  for (const auto& p : u) y.push_back(Truth(p));
  const QuadraticSurface s = FitQuadratic(u, y);
  ASSERT_TRUE(s.ok);
  EXPECT_EQ(s.dof, 3);
  EXPECT_LT(s.residual_sd, 1e-12);
  const Eigen::Vector2d at(0.3, -0.8);
  EXPECT_NEAR(s.Predict(at), Truth(at), 1e-12);
}

TEST(Surrogate, ResidualScatterEstimatesTheNoise) {
  const std::vector<Eigen::VectorXd> u = Grid(9);  // 81 runs, 75 dof
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<double> y;
  for (const auto& p : u) y.push_back(Truth(p) + noise(rng));
  const QuadraticSurface s = FitQuadratic(u, y);
  ASSERT_TRUE(s.ok);
  EXPECT_NEAR(s.residual_sd, 0.3, 0.06);  // chi(75) spread: ~8 %
  // the fitted mean is much better known than one run
  EXPECT_LT(std::sqrt(s.PredictionVariance(Eigen::Vector2d(0.0, 0.0))), 0.3 / 2);
}

TEST(Surrogate, RefusesAnUnderdeterminedDesign) {
  std::vector<Eigen::VectorXd> u = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1),
                                    Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 0)};
  EXPECT_FALSE(FitQuadratic(u, {1, 2, 3, 4, 5}).ok);  // 5 runs, 6 coefficients
  // six runs on one line cannot give the cross and second terms of the other variable
  u.clear();
  std::vector<double> y;
  for (int i = 0; i < 6; ++i) u.push_back(Eigen::Vector2d(-1 + 0.4 * i, 0.0)), y.push_back(i);
  EXPECT_FALSE(FitQuadratic(u, y).ok);
}

}  // namespace
}  // namespace tumbler::material
