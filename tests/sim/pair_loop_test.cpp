// The optimised pair and wall loops against the plain O(n^2) reference (STYLE.md, HOOMD):
// random packings with overlaps, spins and contact histories; swapping two particles in memory
// swaps their forces; any number of threads gives the same bits.
#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "engine_fixtures.h"
#include "tumbler/sim/rough_wall.h"

namespace tumbler::sim {
namespace {

using namespace testing;

struct Packing {
  Model model;
  std::vector<double> x, v, w;
};

// n beads in a rotating sphere of radius R, a few touching the wall, random v and w, friction.
// With `rough`, a monolayer of fixed particles lines the wall.
Packing RandomPacking(int n, double R, unsigned seed, bool rough = false, double mu = 0.5) {
  Packing p;
  p.model = MaterialModel(0.87, mu, kTc / 50);
  p.model.gravity = Eigen::Vector3d(0, -9.81, 0);
  p.model.omega = 2.0;
  if (rough) {
    Wall wall = SphereWall(R + 0.5 * kD);
    RoughWallOptions ro;
    ro.diameter = kD;
    for (const Eigen::Vector3d& c : RoughWallPositions(wall, ro)) AddFixedSphere(p.model, kD, c);
    p.model.walls.push_back(BackstopWall(wall, 0.5 * kD));
  } else {
    p.model.walls.push_back(SphereWall(R));
  }
  p.model.container = 0;
  // Centres at least 0.95 d apart, every 7th bead 1.2 d: overlaps up to 0.05 d between two 1 d
  // beads and up to 0.21 d where a 1.2 d bead stands (0.25 d of 1.2 d). Dense on purpose (many
  // contacts to compare); the warning guard (WarningFree) is set just above that, so whatever the
  // stepping adds is still caught.
  p.model.overlap_warn_fraction = 0.22;
  std::vector<double> xm = RandomInSphere(n, R, 0.45 * kD, seed, 0.95 * kD);
  std::mt19937_64 rng(seed + 1);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n_fixed = p.model.n;
  p.x.assign(3 * n_fixed, 0.0);
  for (int i = 0; i < n_fixed; ++i)
    for (int c = 0; c < 3; ++c) p.x[3 * i + c] = p.model.x_ref[3 * i + c];
  for (int i = 0; i < n; ++i) AddSphere(p.model, kD * (i % 7 == 0 ? 1.2 : 1.0), kRho);
  p.x.insert(p.x.end(), xm.begin(), xm.end());
  p.v.resize(p.x.size());
  p.w.resize(p.x.size());
  for (double& c : p.v) c = 0.05 * g(rng);
  for (double& c : p.w) c = 50.0 * g(rng);
  return p;
}

void ExpectForcesMatchReference(const Model& m, const State& s, double rel) {
  std::vector<double> fr, tr;
  ReferenceForces(m, s, fr, tr);
  State t = s;
  ComputeForces(m, t);
  double fscale = 0.0, tscale = 0.0;
  for (double c : fr) fscale = std::max(fscale, std::fabs(c));
  for (double c : tr) tscale = std::max(tscale, std::fabs(c));
  EXPECT_LT(MaxAbsDiff(t.force, fr), rel * fscale);
  EXPECT_LT(MaxAbsDiff(t.torque, tr), rel * std::max(tscale, 1e-30));
}

TEST(PairLoopTest, MatchesReferenceOnRandomPackings) {
  for (unsigned seed : {1u, 2u, 3u}) {
    Packing p = RandomPacking(300, 0.011, seed);
    ValidateModel(p.model);
    State s = MakeState(p.model, p.x, p.v, p.w);
    const WarningFree guard(s, "seed " + std::to_string(seed));
    ASSERT_GT(CountContacts(p.model, s), 50);
    ExpectForcesMatchReference(p.model, s, 1e-12);
    // after some steps the springs carry history (and the lists were rebuilt/re-sorted)
    StepN(p.model, s, 300);
    ExpectForcesMatchReference(p.model, s, 1e-12);
    EXPECT_TRUE(std::any_of(s.pairs.zeta.begin(), s.pairs.zeta.end(), [](double z) { return z != 0.0; }));
  }
}

TEST(PairLoopTest, MatchesReferenceWithRoughWallAndFrictionless) {
  Packing rough = RandomPacking(200, 0.011, 5, true);
  ValidateModel(rough.model);
  State s = MakeState(rough.model, rough.x, rough.v, rough.w);
  const WarningFree guard_rough(s, "rough");
  StepN(rough.model, s, 200);
  ExpectForcesMatchReference(rough.model, s, 1e-12);

  Packing smooth = RandomPacking(200, 0.011, 6, false, 0.0);
  State t = MakeState(smooth.model, smooth.x, smooth.v, smooth.w);
  const WarningFree guard_smooth(t, "frictionless");
  EXPECT_TRUE(t.pairs.zeta.empty());  // mu = 0: no history allocated
  EXPECT_TRUE(t.wall_contacts.zeta.empty());
  StepN(smooth.model, t, 100);
  ExpectForcesMatchReference(smooth.model, t, 1e-12);
}

TEST(PairLoopTest, SwappingTwoParticlesInMemorySwapsTheirForces) {
  Packing p = RandomPacking(300, 0.011, 9);
  State s = MakeState(p.model, p.x, p.v, p.w);
  // find two touching particles of the same size
  int a = -1, b = -1;
  for (int i = 0; i < s.n_moving && a < 0; ++i)
    for (int k = s.pairs.start[i]; k < s.pairs.start[i + 1]; ++k) {
      const int j = s.pairs.partner[k];
      if (s.radius[i] == s.radius[j] && j < s.n_moving) {
        a = s.id[i];
        b = s.id[j];
        break;
      }
    }
  ASSERT_GE(a, 0);
  Packing q = p;
  for (int c = 0; c < 3; ++c) {
    std::swap(q.x[3 * a + c], q.x[3 * b + c]);
    std::swap(q.v[3 * a + c], q.v[3 * b + c]);
    std::swap(q.w[3 * a + c], q.w[3 * b + c]);
  }
  State t = MakeState(q.model, q.x, q.v, q.w);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(ById(s, s.force, a)[c], ById(t, t.force, b)[c], 1e-12 * ById(s, s.force, a).norm());
    EXPECT_NEAR(ById(s, s.force, b)[c], ById(t, t.force, a)[c], 1e-12 * ById(s, s.force, b).norm());
    EXPECT_NEAR(ById(s, s.torque, a)[c], ById(t, t.torque, b)[c], 1e-12 * ById(s, s.torque, a).norm() + 1e-30);
  }
  // and the reference agrees on the swapped layout
  ExpectForcesMatchReference(q.model, t, 1e-12);
}

// The force sums follow the blocks (neighbor.h ForceBlocks), not the threads: one, two and three
// threads give the same bits, smooth and rough wall (fixed beads: the last block's slots), and
// the forces summed across blocks agree with the plain reference.
TEST(PairLoopTest, AnyThreadCountGivesTheSameBits) {
  for (const bool rough : {false, true}) {
    Packing p = RandomPacking(2400, 0.02, 11, rough);
    State one = MakeState(p.model, p.x, p.v, p.w);
    const WarningFree guard(one, rough ? "rough" : "smooth");
    StepN(p.model, one, 200);
    ASSERT_GE(one.blocks.count(), 3) << "the test needs several blocks";
    EXPECT_GT(one.blocks.fold_slot.size(), 100u) << "and forces across blocks";
    ExpectForcesMatchReference(p.model, one, 1e-12);
    for (const int threads : {2, 3}) {
      Model mt = p.model;
      mt.execution.threads = threads;
      State a = MakeState(mt, p.x, p.v, p.w);
      StepN(mt, a, 200);
      ASSERT_EQ(a.x.size(), one.x.size());
      EXPECT_EQ(std::memcmp(a.x.data(), one.x.data(), a.x.size() * sizeof(double)), 0) << threads << rough;
      EXPECT_EQ(std::memcmp(a.v.data(), one.v.data(), a.v.size() * sizeof(double)), 0) << threads << rough;
      EXPECT_EQ(std::memcmp(a.omega.data(), one.omega.data(), a.omega.size() * sizeof(double)), 0) << threads << rough;
      EXPECT_EQ(std::memcmp(a.force.data(), one.force.data(), a.force.size() * sizeof(double)), 0) << threads << rough;
    }
  }
}

// The laws four contacts at a time (AVX2) and two at a time (SSE2) give the same bits: a rough
// wall mixes the two contact kinds within batches, the 1.2 d beads the radii.
TEST(PairLoopTest, AvxAndSseLanesGiveTheSameBits) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this processor has no AVX2";
  for (const bool rough : {false, true}) {
    Packing p = RandomPacking(400, 0.011, 12, rough);
    Model sse = p.model;
    sse.execution.avx2 = false;
    State a = MakeState(p.model, p.x, p.v, p.w);
    State b = MakeState(sse, p.x, p.v, p.w);
    const WarningFree guard_a(a, "AVX2"), guard_b(b, "SSE2");
    StepN(p.model, a, 300);
    StepN(sse, b, 300);
    ASSERT_EQ(a.x.size(), b.x.size());
    EXPECT_EQ(std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(double)), 0) << rough;
    EXPECT_EQ(std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(double)), 0) << rough;
    EXPECT_EQ(std::memcmp(a.omega.data(), b.omega.data(), a.omega.size() * sizeof(double)), 0) << rough;
    EXPECT_EQ(std::memcmp(a.torque.data(), b.torque.data(), a.torque.size() * sizeof(double)), 0) << rough;
    EXPECT_GT(CountContacts(p.model, a), 50);  // the lanes had work (82 and more)
  }
}

}  // namespace
}  // namespace tumbler::sim
