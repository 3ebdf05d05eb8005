// Elastic frictionless particles in a box of planes conserve energy.
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "engine_fixtures.h"
#include "tumbler/sim/walls.h"

namespace tumbler::sim {
namespace {

using namespace testing;

// Spring energy of all overlaps (pairs 1/2 k delta^2, walls likewise), computed here directly.
double SpringEnergy(const Model& m, const State& s) {
  double e = 0.0;
  for (int i = 0; i < s.n; ++i)
    for (int j = i + 1; j < s.n; ++j) {
      const double r = (ById(s, s.x, s.id[i]) - ById(s, s.x, s.id[j])).norm();
      const double delta = s.radius[i] + s.radius[j] - r;
      if (delta > 0) e += 0.5 * m.particle_particle.k_n * delta * delta;
    }
  for (int i = 0; i < s.n; ++i)
    for (const Wall& w : m.walls) {
      const double gap = (Eigen::Vector3d(&s.x[3 * i]) - w.point).dot(w.normal.normalized());
      const double delta = s.radius[i] - gap;
      if (delta > 0) e += 0.5 * m.particle_wall.k_n * delta * delta;
    }
  return e;
}

TEST(EnergyTest, ElasticGasInABoxConservesEnergyOver50ms) {
  Model m = MaterialModel(1.0, 0.0, kTc / 50);
  const double L = 0.012;  // box edge, m
  m.walls.push_back(Plane({0, 0, 0}, {1, 0, 0}));
  m.walls.push_back(Plane({L, 0, 0}, {-1, 0, 0}));
  m.walls.push_back(Plane({0, 0, 0}, {0, 1, 0}));
  m.walls.push_back(Plane({0, L, 0}, {0, -1, 0}));
  m.walls.push_back(Plane({0, 0, 0}, {0, 0, 1}));
  m.walls.push_back(Plane({0, 0, L}, {0, 0, -1}));
  const int n = 40;
  std::vector<double> x = RandomInSphere(n, 0.5 * L, 0.6 * kD, 7, 1.05 * kD);
  for (std::size_t k = 0; k < x.size(); ++k) x[k] += 0.5 * L;
  ASSERT_EQ(x.size(), 3u * n);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.3);
  std::vector<double> v(3 * n);
  for (double& c : v) c = g(rng);
  for (int i = 0; i < n; ++i) AddSphere(m, kD, kRho);
  ValidateModel(m);
  State s = MakeState(m, x, v);
  const double e0 = KineticEnergy(m, s) + SpringEnergy(m, s);
  double worst = 0.0;
  const int steps = static_cast<int>(std::lround(0.05 / m.dt));
  for (int k = 1; k <= steps; ++k) {
    Step(m, s);
    if (k % 2500 == 0) {
      const double e = KineticEnergy(m, s) + SpringEnergy(m, s);
      worst = std::max(worst, std::fabs(e - e0) / e0);
    }
  }
  EXPECT_LT(worst, 1e-3);
  std::printf("[ elastic box ] worst relative energy error over 0.05 s: %.3g\n", worst);
  EXPECT_GT(s.rebuilds, 10);  // the lists were rebuilt and re-sorted along the way
  EXPECT_EQ(s.warnings.total(), 0) << s.warnings.Describe();
  // nobody escaped the box
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      EXPECT_GT(s.x[3 * i + c], 0.0);
      EXPECT_LT(s.x[3 * i + c], L);
    }
}

}  // namespace
}  // namespace tumbler::sim
