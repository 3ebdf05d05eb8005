// Mean velocity field and RK2 mean trajectories against solid-body rotation and uniform flow:
// the mean of v = omega x r over a bin is omega x (mean position), which lies in the bin; a
// linear field sampled symmetrically in each bin is interpolated exactly, so the midpoint rule's
// own error shows: the orbit closes with an error of order 2 in dt.
#include "tumbler/sim/velocity_field.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"

namespace tumbler::sim {
namespace {

struct Cloud {
  std::vector<double> x, v;
  std::vector<std::int32_t> species;
  FrameView view() const {
    FrameView f;
    f.position = x;
    f.velocity = v;
    f.species = species;
    return f;
  }
  void Push(const Eigen::Vector3d& p, const Eigen::Vector3d& vel, std::int32_t s = 0) {
    for (int a = 0; a < 3; ++a) {
      x.push_back(p[a]);
      v.push_back(vel[a]);
    }
    species.push_back(s);
  }
};

constexpr double kR = 0.05;      // m, radius of the sampled cylinder (axis z)
constexpr double kHalfZ = 0.03;  // m
constexpr double kBin = 0.0026;  // m (1.3 d for d = 2 mm)
constexpr double kOmega = 3.0;   // rad/s

VelocityFieldOptions Options() {
  VelocityFieldOptions o;
  o.box_min = Eigen::Vector3d(-kR, -kR, -kHalfZ);
  o.box_max = Eigen::Vector3d(kR, kR, kHalfZ);
  o.bin = kBin;
  return o;
}

Eigen::Vector3d Rotation(const Eigen::Vector3d& p) { return kOmega * Eigen::Vector3d(-p.y(), p.x(), 0.0); }

// 2 x 2 x 2 points per bin, symmetric about its centre, inside |(x, y)| < radius.
template <typename F>
Cloud SymmetricCloud(const VelocityField& grid, double radius, F velocity) {
  Cloud c;
  const double q = kBin / 4;
  for (int i = 0; i < grid.nx(); ++i)
    for (int j = 0; j < grid.ny(); ++j)
      for (int k = 0; k < grid.nz(); ++k) {
        const Eigen::Vector3d ctr = grid.BinCenter(i, j, k);
        for (int s = 0; s < 8; ++s) {
          const Eigen::Vector3d p = ctr + q * Eigen::Vector3d(s & 1 ? 1 : -1, s & 2 ? 1 : -1, s & 4 ? 1 : -1);
          if (std::hypot(p.x(), p.y()) < radius) c.Push(p, velocity(p));
        }
      }
  return c;
}

TEST(VelocityField, GridCentredOnTheBox) {
  VelocityField f(Options());
  EXPECT_EQ(f.nx(), static_cast<int>(std::ceil(2 * kR / kBin)));
  EXPECT_EQ(f.nz(), static_cast<int>(std::ceil(2 * kHalfZ / kBin)));
  // Symmetric about the origin.
  EXPECT_NEAR(f.origin().z() + f.nz() * kBin, -f.origin().z(), 1e-15);
  EXPECT_NEAR(f.origin().x() + f.nx() * kBin, -f.origin().x(), 1e-15);
}

TEST(VelocityField, RandomSolidBodyRotationMeanIsOmegaCrossABinPoint) {
  VelocityField f(Options());
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  Cloud c;
  while (c.species.size() < 200000) {
    const Eigen::Vector3d p(kR * u(rng), kR * u(rng), kHalfZ * u(rng));
    if (std::hypot(p.x(), p.y()) < kR) c.Push(p, Rotation(p));
  }
  // A fixed wall particle with a huge velocity must be ignored.
  c.Push(Eigen::Vector3d(0.001, 0.001, 0.001), Eigen::Vector3d(1e3, 1e3, 1e3), -1);
  f.Add(c.view());
  EXPECT_EQ(f.frames(), 1);
  EXPECT_EQ(f.samples() + f.outside_samples(), 200000);
  const Array mean = f.Mean(), counts = f.Counts();
  ASSERT_TRUE(mean.IsValid(nullptr));
  ASSERT_EQ(mean.shape, (std::vector<std::size_t>{std::size_t(f.nx()), std::size_t(f.ny()), std::size_t(f.nz()), 3}));
  ASSERT_EQ(counts.integer.size(), mean.real.size() / 3);
  // Mean of omega x r over the bin = omega x (mean position), and the mean position lies in the
  // bin: |mean - omega x centre| <= omega * bin / sqrt(2) (half the bin's xy diagonal).
  std::int64_t total = 0;
  int sampled = 0;
  double worst_interior = 0;
  for (int i = 0; i < f.nx(); ++i)
    for (int j = 0; j < f.ny(); ++j)
      for (int k = 0; k < f.nz(); ++k) {
        const std::int64_t n = f.Count(i, j, k);
        total += n;
        const Eigen::Vector3d m = f.MeanAt(i, j, k);
        ASSERT_TRUE(m.allFinite());
        if (n == 0) {
          EXPECT_EQ(m.norm(), 0.0);
          continue;
        }
        ++sampled;
        const Eigen::Vector3d err = m - Rotation(f.BinCenter(i, j, k));
        EXPECT_LE(err.norm(), kOmega * kBin / std::sqrt(2.0) * (1 + 1e-12));
        EXPECT_NEAR(err.z(), 0.0, 1e-15);
        // Full interior bins (~2.7 samples per bin here): the mean position scatters about
        // the centre by bin / sqrt(12 n) per axis.
        if (std::hypot(f.BinCenter(i, j, k).x(), f.BinCenter(i, j, k).y()) < kR - kBin && n >= 2)
          worst_interior = std::max(worst_interior, err.norm());
      }
  EXPECT_EQ(total, f.samples());
  EXPECT_GT(sampled, 1000);
  EXPECT_GT(worst_interior, 0.0);
}

TEST(VelocityField, SymmetricSamplesGiveTheLinearFieldExactly) {
  VelocityField f(Options());
  f.Add(SymmetricCloud(f, kR, Rotation).view());
  int full = 0;
  for (int i = 0; i < f.nx(); ++i)
    for (int j = 0; j < f.ny(); ++j)
      for (int k = 0; k < f.nz(); ++k)
        if (f.Count(i, j, k) == 8) {
          ++full;
          EXPECT_LT((f.MeanAt(i, j, k) - Rotation(f.BinCenter(i, j, k))).norm(), 1e-14);
        }
  EXPECT_GT(full, 1000);
  // Trilinear interpolation of a linear field is exact between full bins.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  for (int n = 0; n < 200; ++n) {
    const Eigen::Vector3d p(kR * u(rng), kR * u(rng), kHalfZ * u(rng));
    if (std::hypot(p.x(), p.y()) > kR - 2 * kBin) continue;  // all 8 corner bins full
    Eigen::Vector3d v;
    ASSERT_EQ(f.Interpolate(p, &v), InterpolationStatus::kOk);
    EXPECT_LT((v - Rotation(p)).norm(), 1e-13);
  }
  Eigen::Vector3d v(7, 7, 7);
  EXPECT_EQ(f.Interpolate(Eigen::Vector3d(2 * kR, 0, 0), &v), InterpolationStatus::kOutsideGrid);
  EXPECT_EQ(f.Interpolate(Eigen::Vector3d(0.99 * kR, 0.99 * kR, 0), &v), InterpolationStatus::kUnsampled);
  EXPECT_EQ(v, Eigen::Vector3d(7, 7, 7));  // untouched
}

TEST(VelocityField, StoredArraysRebuildTheSameField) {
  VelocityField f(Options());
  f.Add(SymmetricCloud(f, kR, Rotation).view());
  const VelocityField g = VelocityField::FromStored(f.Mean(), f.Counts(), f.GridTable());
  EXPECT_EQ(g.nx(), f.nx());
  EXPECT_EQ(g.samples(), f.samples());
  const Eigen::Vector3d p(0.011, -0.017, 0.004);
  Eigen::Vector3d a, b;
  ASSERT_EQ(f.Interpolate(p, &a), InterpolationStatus::kOk);
  ASSERT_EQ(g.Interpolate(p, &b), InterpolationStatus::kOk);
  EXPECT_LT((a - b).norm(), 1e-15);
  Array bad = f.Counts();
  bad.shape[0] += 1;
  EXPECT_THROW(VelocityField::FromStored(f.Mean(), bad, f.GridTable()), InputError);
}

// Closing error of one orbit of the midpoint rule through the interpolated rotation field.
double ClosingError(const VelocityField& f, const Eigen::Vector3d& start, int steps_per_period, Trajectory* out) {
  TrajectoryOptions o;
  o.max_time = 2 * M_PI / kOmega;
  o.dt = o.max_time / steps_per_period;
  Trajectory t = MeanTrajectory(f, start, o);
  EXPECT_EQ(t.stop, TrajectoryStop::kMaxTime) << t.message;
  EXPECT_NEAR(t.t.back(), o.max_time, 1e-12);
  EXPECT_EQ(t.steps, steps_per_period);
  const double e = (t.x.back() - start).norm();
  if (out) *out = std::move(t);
  return e;
}

TEST(MeanTrajectory, SolidBodyRotationClosesACircleAtSecondOrder) {
  VelocityField f(Options());
  f.Add(SymmetricCloud(f, kR, Rotation).view());
  const double r0 = 0.6 * kR;
  const Eigen::Vector3d start(r0, 0.0, 0.01);
  Trajectory fine;
  const double e1 = ClosingError(f, start, 50, nullptr);
  const double e2 = ClosingError(f, start, 100, nullptr);
  const double e3 = ClosingError(f, start, 200, &fine);
  const double order1 = std::log2(e1 / e2), order2 = std::log2(e2 / e3);
  EXPECT_NEAR(order1, 2.0, 0.1) << e1 << " " << e2;
  EXPECT_NEAR(order2, 2.0, 0.1) << e2 << " " << e3;
  // Leading error of the midpoint rule for rotation: phase error per step (omega dt)^3 / 6, so
  // after one period the closing error is r0 * 2 pi (omega dt)^2 / 6.
  const double h = 2 * M_PI / 200;
  EXPECT_NEAR(e3, r0 * 2 * M_PI * h * h / 6, 0.05 * e3);
  // The orbit is a circle of radius r0 in the plane z = 0.01, visited all around.
  double rmin = 1, rmax = 0, ymin = 1, ymax = -1;
  for (const Eigen::Vector3d& p : fine.x) {
    const double r = std::hypot(p.x(), p.y());
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
    EXPECT_NEAR(p.z(), 0.01, 1e-15);
  }
  // Radius: the midpoint rule multiplies it by sqrt(1 + h^4/4) per step (h = omega dt), so it
  // grows by 2 pi h^3 / 8 per period and never shrinks.
  EXPECT_NEAR(rmin, r0, 1e-12 * r0);
  EXPECT_NEAR(rmax / r0 - 1, 2 * M_PI * h * h * h / 8, 0.05 * 2 * M_PI * h * h * h / 8);
  EXPECT_NEAR(ymax, r0, 1e-3 * r0);
  EXPECT_NEAR(ymin, -r0, 1e-3 * r0);
  const ObservationTable tab = fine.ToTable();
  EXPECT_TRUE(tab.IsValid(nullptr));
  EXPECT_EQ(tab.name, "trajectory");
  EXPECT_EQ(tab.rows(), fine.x.size());
  EXPECT_EQ(tab.attributes.at("stop"), "max time");
}

TEST(MeanTrajectory, StopsCleanlyAtTheEdgeOfTheSampledRegion) {
  VelocityField f(Options());
  const double U = 0.1;  // m/s along +x
  f.Add(SymmetricCloud(f, kR, [&](const Eigen::Vector3d&) { return Eigen::Vector3d(U, 0, 0); }).view());
  TrajectoryOptions o;
  o.dt = 0.01;  // 1 mm steps
  o.max_time = 10;
  const Trajectory t = MeanTrajectory(f, Eigen::Vector3d(0, 0.002, 0), o);
  EXPECT_EQ(t.stop, TrajectoryStop::kLeftSampled) << t.message;
  EXPECT_NE(t.last_status, InterpolationStatus::kOk);
  for (const auto& p : t.x) ASSERT_TRUE(p.allFinite());
  // The samples reach |(x, y)| < R: the trajectory ends within a bin of that edge.
  EXPECT_NEAR(t.x.back().x(), kR, kBin);
  EXPECT_LE(t.t.back(), (kR + kBin) / U);
  // Uniform flow: x(t) = U t exactly.
  for (std::size_t i = 0; i < t.x.size(); ++i) EXPECT_NEAR(t.x[i].x(), U * t.t[i], 1e-12);
}

TEST(MeanTrajectory, StopsCleanlyAtTheTumblerWall) {
  VelocityField f(Options());
  const double U = 0.1;
  f.Add(SymmetricCloud(f, kR, [&](const Eigen::Vector3d&) { return Eigen::Vector3d(U, 0, 0); }).view());
  TrajectoryOptions o;
  o.dt = 0.01;
  o.max_time = 10;
  o.tumbler = TumblerGeometry{TumblerShape::kCylinder, 0.06, 0, 0, 0.05};  // radius 0.03 m
  o.boundary_refinements = 12;
  const Trajectory t = MeanTrajectory(f, Eigen::Vector3d(0, 0, 0), o);
  EXPECT_EQ(t.stop, TrajectoryStop::kLeftTumbler) << t.message;
  const double r = t.x.back().x();
  EXPECT_LE(r, 0.03);
  EXPECT_GT(r, 0.03 - 4 * U * o.dt / 4096);
  // Start outside the tumbler: no points, a reason, no NaN.
  const Trajectory out = MeanTrajectory(f, Eigen::Vector3d(0.04, 0, 0), o);
  EXPECT_EQ(out.stop, TrajectoryStop::kStartOutside);
  EXPECT_TRUE(out.x.empty());
  o.dt = -1;
  EXPECT_THROW(MeanTrajectory(f, Eigen::Vector3d(0, 0, 0), o), InputError);
}

TEST(VelocityField, EmptyAndBadInput) {
  VelocityField f(Options());
  Cloud empty;
  f.Add(empty.view());
  EXPECT_EQ(f.frames(), 1);
  EXPECT_EQ(f.samples(), 0);
  for (double m : f.Mean().real) ASSERT_EQ(m, 0.0);
  Eigen::Vector3d v;
  EXPECT_EQ(f.Interpolate(Eigen::Vector3d::Zero(), &v), InterpolationStatus::kUnsampled);
  TrajectoryOptions o;
  o.dt = 0.01;
  o.max_time = 1;
  const Trajectory t = MeanTrajectory(f, Eigen::Vector3d::Zero(), o);
  EXPECT_EQ(t.stop, TrajectoryStop::kStartOutside);
  // A frame without velocities.
  Cloud c;
  c.Push(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  FrameView noval = c.view();
  noval.velocity = {};
  EXPECT_THROW(f.Add(noval), InputError);
  VelocityFieldOptions bad = Options();
  bad.bin = 0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("bin"), std::string::npos);
  EXPECT_THROW(VelocityField{bad}, InputError);
  bad = Options();
  bad.bin = 1e-6;
  EXPECT_FALSE(bad.IsValid(&why));
}

}  // namespace
}  // namespace tumbler::sim
