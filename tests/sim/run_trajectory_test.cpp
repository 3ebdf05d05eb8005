// The Fig. 9 trajectory of a run (sim/run_trajectory.h) on a stored field with a known answer:
// a circulation loop below the axis (the fixed bed turning with the wall at its bottom, a
// "flowing layer" running the other way at its top) with a constant axial velocity in its upper
// half only. Each loop is one pass, crossing x = 0 against the solid body at its top, and moves
// the trajectory by a * T/2 along the axis.
#include "tumbler/sim/run_trajectory.h"

#include <cmath>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/core/tumbler_keys.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

constexpr double kR = 0.04;                  // sphere D = 8 cm
constexpr double kD = 0.002;                 // d
constexpr double kOmega = std::numbers::pi;  // 30 rpm: T = 2 s
constexpr double kCy = -0.02;                // the loop's centre, m below the axis
constexpr double kAxial = 0.001;             // m/s in the loop's upper half
constexpr double kBin = 1.3 * kD;

Eigen::Vector3d Loop(const Eigen::Vector3d& p) {
  return Eigen::Vector3d(-kOmega * (p.y() - kCy), kOmega * p.x(), p.y() > kCy ? kAxial : 0.0);
}

// A run file holding the loop's field (one sample at each bin centre inside the sphere), the
// sphere's /meta keys and, if `surface`, a free_surface table at height -5 mm.
fs::path WriteRun(const std::string& name, bool field, bool surface) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "run_trajectory";
  fs::create_directories(dir);
  const fs::path file = dir / (name + ".h5");
  fs::remove(file);
  VelocityFieldOptions vo;
  vo.box_min = Eigen::Vector3d(-kR, -kR, -kR);
  vo.box_max = Eigen::Vector3d(kR, kR, kR);
  vo.bin = kBin;
  VelocityField f(vo);
  std::vector<double> x, v;
  for (int i = 0; i < f.nx(); ++i)
    for (int j = 0; j < f.ny(); ++j)
      for (int k = 0; k < f.nz(); ++k) {
        const Eigen::Vector3d c = f.BinCenter(i, j, k);
        if (c.norm() > kR) continue;
        const Eigen::Vector3d u = Loop(c);
        for (int a = 0; a < 3; ++a) x.push_back(c[a]), v.push_back(u[a]);
      }
  FrameView frame;
  frame.position = x;
  frame.velocity = v;
  f.Add(frame);
  StoreWriter w(file);
  FileMeta meta;
  TumblerKeys keys;
  keys.tumbler.shape = TumblerShape::kSphere;
  keys.tumbler.diameter = 2 * kR;
  keys.fill = 0.4;
  keys.rpm = 30.0;
  keys.particle_diameter = kD;
  WriteTumblerKeys(keys, &meta);
  w.WriteMeta(meta);
  if (field) {
    w.WriteArray(kFieldVelocityPath, f.Mean());
    w.WriteArray(kFieldCountsPath, f.Counts());
    w.WriteTable(f.GridTable());
  }
  if (surface) {
    ObservationTable t;
    t.name = "free_surface";
    t.AddReal("time", "s", {0.0, 1.0, 2.0, 3.0});
    t.AddReal("height", "m", {0.0, -0.005, -0.005, -0.005});  // the first frame is the spin-up
    t.AddBool("ok", {1, 1, 1, 1});
    w.WriteTable(t);
  }
  w.Commit();
  return file;
}

TEST(RunTrajectory, OnePassPerLoopAndTheAxialStepOfItsUpperHalf) {
  RunTrajectoryOptions o;
  o.start = Eigen::Vector3d(0.0, kCy - 0.012, 0.005);  // the loop's bottom: with the solid body
  o.rotations = 10.0;
  const RunTrajectory t = TraceRunTrajectory(WriteRun("loop", true, false), o);
  EXPECT_EQ(t.trajectory.stop, TrajectoryStop::kMaxTime) << t.trajectory.message;
  EXPECT_DOUBLE_EQ(t.period, 2.0);
  EXPECT_TRUE(std::isnan(t.level));
  ASSERT_EQ(t.pass_t.size(), 10u);  // at t = 1, 3, ..., 19 s: the loop's top
  for (std::size_t k = 0; k < t.pass_t.size(); ++k) EXPECT_NEAR(t.pass_t[k], 1.0 + 2.0 * k, 0.02) << k;
  // a * T/2 = 1 mm = 0.5 d per loop (the interpolation smooths the step at y = kCy symmetrically)
  EXPECT_NEAR(t.drift_per_pass_d, 0.5, 0.03);
  EXPECT_NEAR(t.pass_z.front(), 0.005 + 0.5 * kAxial * 1.0, 2e-4);  // half the upper half by the first pass
}

TEST(RunTrajectory, DefaultStartIsUnderTheAxisBelowTheMeanSurface) {
  RunTrajectoryOptions o;
  o.rotations = 1.0;
  const RunTrajectory t = TraceRunTrajectory(WriteRun("surface", true, true), o);
  EXPECT_DOUBLE_EQ(t.level, -0.005);  // the spin-up frame (t < T/4) is left out
  EXPECT_NEAR(t.start.x(), 0.0, 1e-15);
  EXPECT_NEAR(t.start.y(), -0.0056, 1e-12);
  EXPECT_NEAR(t.start.z(), 0.53 * kR, 1e-12);
}

TEST(RunTrajectory, ClearErrorsForARunWithoutWhatItNeeds) {
  try {
    TraceRunTrajectory(WriteRun("nofield", false, true), {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("[observe] field"), std::string::npos) << e.what();
  }
  try {
    TraceRunTrajectory(WriteRun("nosurface", true, false), {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("free_surface"), std::string::npos) << e.what();
  }
  RunTrajectoryOptions bad;
  bad.rotations = -1;
  EXPECT_THROW(TraceRunTrajectory(WriteRun("bad", true, true), bad), InputError);
}

TEST(RunTrajectory, StoreHoldsTheTrajectoryAndItsPasses) {
  RunTrajectoryOptions o;
  o.start = Eigen::Vector3d(0.0, kCy - 0.012, 0.005);
  o.rotations = 3.0;
  const RunTrajectory t = TraceRunTrajectory(WriteRun("store", true, false), o);
  const fs::path out = fs::path(TUMBLER_TEST_TMP) / "run_trajectory" / "traj.h5";
  fs::remove(out);
  WriteTrajectoryStore(out, t, "test");
  const StoreReader rd(out);
  ASSERT_TRUE(rd.has_table("trajectory"));
  EXPECT_EQ(rd.ReadTable("trajectory").rows(), t.trajectory.t.size());
  const ObservationTable p = rd.ReadTable("trajectory_passes");
  ASSERT_EQ(p.rows(), 3u);
  EXPECT_NEAR(p.Real("z_over_W")[0], t.pass_z[0] / kR, 1e-15);
  EXPECT_TRUE(ReadTumblerKeys(rd.meta()).has_value());
}

}  // namespace
}  // namespace tumbler::sim
