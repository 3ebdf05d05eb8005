#pragma once
// Tiny inline scenes for the engine tests (independent of the scene loader): the paper's
// Table I bead (d = 2 mm, rho = 1308 kg/m^3) and appendix B's coefficients from t_c and e.
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/sim/contact_params.h"
#include "tumbler/sim/model.h"
#include "tumbler/sim/state.h"
#include "tumbler/sim/step.h"

namespace tumbler::sim::testing {

constexpr double kD = 0.002;     // m
constexpr double kRho = 1308.0;  // kg/m^3
constexpr double kTc = 1e-4;     // s

// state.h's promise, "a test fixture fails on any nonzero counter": an engine test that steps a
// State keeps a WarningFree guard on it, and when the guard leaves scope the test fails if any of
// the state's warning counters is nonzero, naming them. Only the tests of the counters themselves
// (walls_test's overlap and outside cases, state_guard_test) step without one.
class WarningFree {
 public:
  explicit WarningFree(const State& state, std::string what = "") : state_(state), what_(std::move(what)) {}
  ~WarningFree() { EXPECT_EQ(state_.warnings.total(), 0) << what_ << " " << state_.warnings.Describe(); }
  WarningFree(const WarningFree&) = delete;
  WarningFree& operator=(const WarningFree&) = delete;

 private:
  const State& state_;
  std::string what_;
};

inline double BeadMass(double d = kD) { return kRho * std::numbers::pi * d * d * d / 6.0; }

// Appendix B through the library (gamma = -ln e / t_c, k_n = m_eff [(pi/t_c)^2 + gamma^2]); k_s = 2/7 k_n.
inline ContactCoefficients Coefficients(double m_eff, double tc, double e, double mu) {
  const NormalPair n = NormalFromCollision(m_eff, tc, e);  // appendix B (contact_params.h)
  ContactCoefficients c;
  c.k_n = n.stiffness;
  c.gamma_n = n.damping;
  c.k_s = 2.0 / 7.0 * c.k_n;
  c.mu = mu;
  return c;
}

// A model with the given material, no particles, no walls, no gravity.
inline Model MaterialModel(double e, double mu, double dt, double tc = kTc) {
  Model m;
  const double mass = BeadMass();
  m.particle_particle = Coefficients(0.5 * mass, tc, e, mu);
  m.particle_wall = Coefficients(mass, tc, e, mu);
  m.dt = dt;
  m.skin = 0.2 * kD;
  m.gravity.setZero();
  return m;
}

inline Wall Plane(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  Wall w;
  w.geometry = WallGeometry::kPlane;
  w.point = p;
  w.normal = n;
  w.rotates = false;
  return w;
}

inline Wall SphereWall(double radius) {
  Wall w;
  w.geometry = WallGeometry::kSphere;
  w.radius = radius;
  return w;
}

// n beads of diameter kD at random non-overlapping positions inside a sphere of radius R
// (centres at least `margin` from the wall), in particle-id order (n x 3).
inline std::vector<double> RandomInSphere(int n, double R, double margin, unsigned seed, double min_dist = kD) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-R, R);
  std::vector<double> x;
  int tries = 0;
  while (static_cast<int>(x.size()) < 3 * n && tries < 1000000) {
    ++tries;
    const double p[3] = {u(rng), u(rng), u(rng)};
    if (std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) > R - margin) continue;
    bool ok = true;
    for (std::size_t k = 0; k < x.size() && ok; k += 3) {
      const double dx = p[0] - x[k], dy = p[1] - x[k + 1], dz = p[2] - x[k + 2];
      ok = dx * dx + dy * dy + dz * dz >= min_dist * min_dist;
    }
    if (ok) x.insert(x.end(), p, p + 3);
  }
  return x;
}

inline double MaxAbsDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, std::fabs(a[k] - b[k]));
  return m;
}

}  // namespace tumbler::sim::testing
