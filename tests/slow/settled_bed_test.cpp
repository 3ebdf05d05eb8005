// A settled bed without rotation stays at rest for 1e5 steps: no creep,
// no energy gain. 300 Table I beads in a sphere of D = 2.4 cm.
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "sim/engine_fixtures.h"

namespace tumbler::sim {
namespace {

using namespace testing;

TEST(SettledBedTest, StaysAtRestForOneHundredThousandSteps) {
  const double R = 0.012;
  const int n = 300;
  // jittered cubic lattice from the bottom up
  std::vector<std::array<double, 3>> sites;
  const double a = 1.1 * kD;
  for (int ix = -6; ix <= 6; ++ix)
    for (int iy = -6; iy <= 6; ++iy)
      for (int iz = -6; iz <= 6; ++iz) {
        const double p[3] = {ix * a, iy * a, iz * a};
        if (std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) < R - 0.6 * kD) sites.push_back({p[0], p[1], p[2]});
      }
  std::stable_sort(sites.begin(), sites.end(), [](auto& u, auto& v) { return u[1] < v[1]; });
  ASSERT_GE(sites.size(), static_cast<std::size_t>(n));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> j(-0.04 * kD, 0.04 * kD);
  std::vector<double> x;
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) x.push_back(sites[i][c] + j(rng));

  // settle with a strongly damped contact, then switch to the paper's material
  Model settle = MaterialModel(0.3, 0.7, kTc / 20);
  settle.gravity = Eigen::Vector3d(0, -9.81, 0);
  settle.walls.push_back(SphereWall(R));
  settle.container = 0;
  for (int i = 0; i < n; ++i) AddSphere(settle, kD, kRho);
  ValidateModel(settle);
  State s = MakeState(settle, x);
  StepN(settle, s, 60000);  // 0.3 s
  Model m = settle;
  const Model paper = MaterialModel(0.87, 0.7, kTc / 50);
  m.particle_particle = paper.particle_particle;
  m.particle_wall = paper.particle_wall;
  m.dt = paper.dt;
  ValidateModel(m);

  const std::vector<double> x0 = GatherById(s, s.x);
  const double ke0 = KineticEnergy(m, s);
  const double threshold = n * 0.5 * BeadMass() * 1e-4 * 1e-4;  // 0.1 mm/s per bead
  EXPECT_LT(ke0, threshold);
  double ke_max = ke0;
  for (int block = 0; block < 10; ++block) {
    StepN(m, s, 10000);
    ke_max = std::max(ke_max, KineticEnergy(m, s));
  }
  const std::vector<double> x1 = GatherById(s, s.x);
  double creep = 0.0;
  for (int i = 0; i < n; ++i) {
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c) d2 += std::pow(x1[3 * i + c] - x0[3 * i + c], 2);
    creep = std::max(creep, std::sqrt(d2));
  }
  EXPECT_LT(creep, 0.01 * kD) << "largest displacement over 1e5 steps";
  EXPECT_LT(ke_max, std::max(ke0, threshold)) << "kinetic energy grew";
  EXPECT_LE(KineticEnergy(m, s), std::max(ke0, threshold));
  EXPECT_EQ(s.warnings.total(), 0) << s.warnings.Describe();
  std::printf("[ settled bed ] KE start %.3g J, max %.3g J, end %.3g J; largest displacement %.3g d\n", ke0, ke_max,
              KineticEnergy(m, s), creep / kD);
}

}  // namespace
}  // namespace tumbler::sim
