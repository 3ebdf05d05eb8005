// Walls: geometry of the primitives against closed forms, a bead dragged by a rotating sphere
// (the belt result v = 2/7 U), rough-wall placement, model validation (dt >= t_c/5 refused).
#include "tumbler/sim/walls.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "engine_fixtures.h"
#include "tumbler/core/error.h"
#include "tumbler/sim/rough_wall.h"

namespace tumbler::sim {
namespace {

using namespace testing;

TEST(WallsTest, DoubleConeAndCylinderGapsMatchClosedForms) {
  Model m;
  Wall cone;
  cone.geometry = WallGeometry::kDoubleCone;
  cone.radius = 0.06;
  cone.pole_radius = 0.0125;
  cone.half_width = 0.075;
  m.walls.push_back(cone);
  WallPrimitive p[kMaxPrimitives];
  ASSERT_EQ(BuildPrimitives(m, p), 4);
  // point in the meridian plane at (rho, z) = (0.04, 0.02): distance to the line through
  // (R_e, 0) and (R_p, W)
  const double s = (0.06 - 0.0125) / 0.075;
  const double x[3] = {0.0, 0.04, 0.02};
  double n[3];
  const double expected = (0.06 - s * 0.02 - 0.04) / std::sqrt(1 + s * s);
  EXPECT_NEAR(WallGap(p[0], x, n), expected, 1e-15);
  EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-15);
  EXPECT_LT(n[1], 0.0);                                   // points back toward the axis
  EXPECT_LT(n[2], 0.0);                                   // and toward the equator (the z > 0 nappe narrows with z)
  EXPECT_NEAR(WallGap(p[2], x, n), 0.075 - 0.02, 1e-15);  // endwall z = W
  EXPECT_NEAR(WallGap(p[3], x, n), 0.075 + 0.02, 1e-15);  // endwall z = -W

  Model c;
  Wall cyl;
  cyl.geometry = WallGeometry::kCylinder;
  cyl.radius = 0.03;
  cyl.half_width = 0.02;
  c.walls.push_back(cyl);
  ASSERT_EQ(BuildPrimitives(c, p), 3);
  const double y[3] = {0.01, 0.01, 0.0};
  EXPECT_NEAR(WallGap(p[0], y, n), 0.03 - std::sqrt(2e-4), 1e-15);
}

TEST(WallsTest, RotatingSphereDragsARestingBeadToTwoSeventhsOfTheWallSpeed) {
  // A bead at rest on the bottom of a sphere that starts turning at omega: the wall slides
  // under it with U = omega R; Coulomb friction mu m g accelerates it (a = mu g) and spins it
  // up (alpha = 5 mu g / 2r) until rolling, after t* = 2U / (7 mu g), at v = 2U/7 and spin
  // 5U/(7r) (the classic ball-on-a-belt result; the bead climbs < 1e-3 rad meanwhile).
  const double R = 0.02, omega = 3.0, mu = 0.7;
  Model m = MaterialModel(0.87, mu, kTc / 50);
  m.gravity = Eigen::Vector3d(0, -9.81, 0);
  m.walls.push_back(SphereWall(R));
  m.container = 0;
  AddSphere(m, kD, kRho);
  ValidateModel(m);
  const double r = 0.5 * kD;
  const double sink = BeadMass() * 9.81 / m.particle_wall.k_n;  // static overlap
  State s = MakeState(m, {0.0, -(R - r + sink), 0.0});
  const WarningFree guard(s);
  StepN(m, s, 2000);  // rest (no rotation yet)
  EXPECT_LT(ById(s, s.v, 0).norm(), 1e-4);
  Model turning = m;
  turning.omega = omega;
  const double U = omega * R;
  const double t_star = 2 * U / (7 * mu * 9.81);
  StepN(turning, s, static_cast<int>(1.5 * t_star / m.dt));
  const Eigen::Vector3d v = ById(s, s.v, 0);
  const Eigen::Vector3d w = ById(s, s.omega, 0);
  std::printf("[ rotating wall ] v %.5f m/s (2U/7 = %.5f), spin %.3f rad/s (5U/7r = %.3f)\n", v.x(), 2 * U / 7, w.z(),
              5 * U / (7 * r));
  EXPECT_NEAR(v.x(), 2.0 * U / 7.0, 0.03 * 2.0 * U / 7.0);
  EXPECT_NEAR(w.z(), 5.0 * U / (7.0 * r), 0.03 * 5.0 * U / (7.0 * r));
}

TEST(WallsTest, ParticleOnTheAxisAndAtAPoleStayFinite) {
  Model m = MaterialModel(0.87, 0.7, kTc / 50);
  m.gravity = Eigen::Vector3d(0, -9.81, 0);
  m.omega = 3.0;
  const double R = 0.02, r = 0.5 * kD;
  m.walls.push_back(SphereWall(R));
  m.container = 0;
  AddSphere(m, kD, kRho);
  AddSphere(m, kD, kRho);
  State s = MakeState(m, {0.0, 0.0, 0.0, 0.0, 0.0, R - r});  // centre; touching the pole
  const WarningFree guard(s);
  StepN(m, s, 5000);
  for (double c : s.x) EXPECT_TRUE(std::isfinite(c));
  // both fell toward the bottom, inside the sphere
  for (int id = 0; id < 2; ++id) EXPECT_LT(ById(s, s.x, id).norm(), R - r + 1e-4);
}

TEST(WallsTest, HalfDiameterInitialOverlapIsWarnedAndStaysFinite) {
  Model m = MaterialModel(0.87, 0.7, kTc / 50);
  AddSphere(m, kD, kRho);
  AddSphere(m, kD, kRho);
  State s = MakeState(m, {0.0, 0.0, 0.0, 0.5 * kD, 0.0, 0.0});
  StepN(m, s, 2000);
  EXPECT_GT(s.warnings.overlap, 0);
  EXPECT_NEAR(s.warnings.max_overlap_fraction, 0.5, 0.05);
  for (double c : s.x) EXPECT_TRUE(std::isfinite(c));
  for (double c : s.v) EXPECT_TRUE(std::isfinite(c));
  // released spring energy 1/2 k (d/2)^2 bounds the kinetic energy (damping only removes)
  const double e_spring = 0.5 * m.particle_particle.k_n * 0.25 * kD * kD;
  EXPECT_LE(KineticEnergy(m, s), e_spring);
  EXPECT_GT(KineticEnergy(m, s), 0.0);
}

TEST(WallsTest, ParticleOutsideTheTumblerIsCounted) {
  Model m = MaterialModel(0.87, 0.7, kTc / 50);
  m.walls.push_back(SphereWall(0.02));
  m.container = 0;
  AddSphere(m, kD, kRho);
  AddSphere(m, kD, kRho);
  State s = MakeState(m, {0.0, 0.0, 0.0, 0.0, 0.05, 0.0});
  EXPECT_EQ(s.warnings.outside, 1);
}

TEST(WallsTest, NoFrictionNoHistory) {
  Model m = MaterialModel(0.87, 0.0, kTc / 50);
  m.walls.push_back(SphereWall(0.02));
  AddSphere(m, kD, kRho);
  AddSphere(m, kD, kRho);
  State s = MakeState(m, {0.0, 0.0, 0.0, 0.0019, 0.0, 0.0});
  EXPECT_FALSE(m.HasFriction());
  EXPECT_TRUE(s.pairs.zeta.empty());
  EXPECT_EQ(s.pairs.partner.size(), 1u);
}

TEST(WallsTest, RoughWallMonolayerSitsOnTheSurfaceWithoutOverlaps) {
  Wall w = SphereWall(0.02);
  RoughWallOptions o;
  o.diameter = kD;
  const auto c = RoughWallPositions(w, o);
  // a monolayer covers ~ 4 pi R^2 / (sqrt(3)/2 d^2) sites of a triangular lattice
  const double ideal = 4 * std::numbers::pi * 0.02 * 0.02 / (0.5 * std::sqrt(3.0) * kD * kD);
  EXPECT_GT(c.size(), 0.8 * ideal);
  EXPECT_LT(c.size(), 1.05 * ideal);
  double min_d = 1.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_NEAR(c[i].norm(), 0.02, 1e-8);  // meridian polyline of 2000 chords
    for (std::size_t j = i + 1; j < c.size(); ++j) min_d = std::min(min_d, (c[i] - c[j]).norm());
  }
  EXPECT_GT(min_d, 0.85 * kD);
  Wall plane = Plane({0, 0, 0}, {0, 1, 0});
  EXPECT_THROW(RoughWallPositions(plane, o), InputError);
}

TEST(WallsTest, ValidationRefusesDtAboveAFifthOfTheCollisionTime) {
  Model m = MaterialModel(0.87, 0.7, kTc / 4);
  AddSphere(m, kD, kRho);
  try {
    ValidateModel(m);
    FAIL() << "dt = t_c/4 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t_c / 5"), std::string::npos) << e.what();
  }
  m.dt = kTc / 5.01;
  EXPECT_NO_THROW(ValidateModel(m));
  m.dt = kTc / 10;
  m.radius[0] = -1.0;
  EXPECT_THROW(ValidateModel(m), InputError);
}

}  // namespace
}  // namespace tumbler::sim
