// The null test of the whole drift measurement (the paper's premise, Sec. IV: in a cylinder the
// axial drift is negligible away from the endwalls). A cylinder's wall has no axial slope, so
// surface passes in its middle half must show no mean drift: an observer or pass-definition
// bug that makes drift out of nothing shows up here first. The same check run on the same
// passes with a known drift of 1 d added must fail, so the check can see a drift of that size.
//
// Scene: a smooth cylinder D = 3 cm, length 4 cm, flat endwalls, f = 50 % of d = 2 mm Table I
// beads (fill matched), 30 rpm, 2.5 rotations at dt = t_c/10, passes inline; passes that start
// before 0.5 T (the spin-up) are left out. Middle half: |z| < L/4 = 1 cm.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/stats.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;
constexpr double kd = 0.002, kLength = 0.04, kT = 2.0;

const char* kScene = R"(seed = 7
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "cylinder"
diameter = 0.03
width = 0.04
wall = "smooth"
rpm = 30.0
fill = 0.5
[particles]
diameter = 0.002
[fill]
packing_fraction = 0.58
settle_speed = 0.02
settle_max_time = 0.5
match_level = true
[integration]
steps_per_collision = 10
rotations = 2.5
[observe]
passes = true
[output]
snapshot_interval = 1.0
)";

struct Drift {
  double mean = 0.0, half_99 = 0.0;  // d, and the 99 % Student-t half width
  int n = 0;
  bool zero() const { return std::abs(mean) <= half_99; }
};

// Mean of dz (in d) over the passes, with its 99 % interval.
Drift MeanDrift(const std::vector<double>& dz) {
  Drift r;
  r.n = static_cast<int>(dz.size());
  if (r.n < 3) return r;
  for (double v : dz) r.mean += v / kd / r.n;
  double ss = 0.0;
  for (double v : dz) ss += (v / kd - r.mean) * (v / kd - r.mean);
  r.half_99 = core::StudentTQuantile(0.99, r.n - 1) * std::sqrt(ss / (r.n - 1) / r.n);
  return r;
}

TEST(CylinderNull, NoDriftInTheMiddleHalf) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "cylinder_null";
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunOptions opt;
  opt.output = dir / "run.h5";
  opt.threads = 1;  // ctest runs tests side by side: two threads would wait on each other's core
  const RunSummary sum = RunScene(ParseScene(kScene, "cylinder.toml"), opt);
  EXPECT_EQ(sum.warnings.total(), 0) << sum.warnings.Describe();
  const ObservationTable t = StoreReader(opt.output).ReadTable("passes");
  const std::vector<double>& z = t.Real("z");
  const std::vector<double>& dz = t.Real("dz");
  const std::vector<double>& t1 = t.Real("t_first");
  // Poleward drift is dz sign(z) > 0; both the signed and the plain mean must vanish.
  std::vector<double> signed_dz, plain_dz, end_dz;
  for (std::size_t i = 0; i < z.size(); ++i) {
    if (t1[i] < 0.5 * kT) continue;
    const double s = z[i] < 0 ? -1.0 : 1.0;
    if (std::abs(z[i]) < kLength / 4) {
      signed_dz.push_back(s * dz[i]);
      plain_dz.push_back(dz[i]);
    } else if (std::abs(z[i]) > kLength / 2 - 2.5 * kd) {
      end_dz.push_back(s * dz[i]);
    }
  }
  const Drift mid = MeanDrift(signed_dz), plain = MeanDrift(plain_dz), ends = MeanDrift(end_dz);
  std::printf(
      "cylinder: %d beads (achieved fill %.3f), %zu passes; middle half: dz sign(z) = %+.3f +- %.3f d (99 %%, "
      "%d passes), dz = %+.3f +- %.3f d; within 2.5 d of the endwalls: dz sign(z) = %+.3f +- %.3f d (%d)\n",
      sum.particles, sum.achieved_fill, z.size(), mid.mean, mid.half_99, mid.n, plain.mean, plain.half_99, ends.mean,
      ends.half_99, ends.n);
  ASSERT_GE(mid.n, 60) << "too few passes in the middle half for the test to see a drift";
  EXPECT_TRUE(mid.zero()) << mid.mean << " +- " << mid.half_99;
  EXPECT_TRUE(plain.zero()) << plain.mean << " +- " << plain.half_99;

  // The same passes with a poleward drift of 1 d per pass added (the paper's drift is 1-2 d per
  // pass): the check must see it. (Measured here: 126 middle-half passes, -0.20 +- 0.34 d at 99 %;
  // a 0.5 d drift would not be resolved by a run this short.)
  std::vector<double> shifted = signed_dz;
  for (double& v : shifted) v += 1.0 * kd;
  const Drift seen = MeanDrift(shifted);
  EXPECT_FALSE(seen.zero()) << "a 1 d drift would pass as none: " << seen.mean << " +- " << seen.half_99;
}

}  // namespace
}  // namespace tumbler::sim
