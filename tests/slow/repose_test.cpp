// A small rotating sphere reaches continuous flow with a dynamic angle of
// repose near the paper's 23 degrees (Sec. IV: "the 23 deg repose angle of the tumbling
// particles", D = 14 cm, d = 2 mm, f = 30 %, 30 rpm).
//
// Scene: D = 4 cm smooth sphere, d = 2 mm beads, f = 30 % (1440 beads at phi = 0.6), 30 rpm,
// the paper's material (rho = 1308 kg/m^3, mu = 0.7, e = 0.87, t_c = 1e-4 s, k_n and gamma_n
// from appendix B, k_s = 2/7 k_n).
// Time step: dt = t_c / 10 = 1e-5 s instead of the paper's t_c / 50. This is the one deviation,
// to keep the test near a minute on one core; 10 steps per collision still resolve each contact
// (velocity Verlet is stable far beyond that, the two-sphere restitution at t_c/10 is within a
// few percent of e -- see the bench's dt table). The contact law itself is the paper's.
//
// What is measured: after settling, 0.6 s of rotation (0.3 turn; the first measured snapshot
// already flows) and then 11 snapshots over 1.0 s. In each snapshot the
// free-surface particles are the highest bead in each 2d x 2d column (x, z) of the central
// region |z| < R/2, |x| < 0.6 of the local surface half chord; a least-squares plane
// y = a + b x + c z is fitted to their centres and the angle of repose is atan(b), the slope in
// the xy projection (flow along x; rotation about +z raises the bed at +x). This is
// sim/free_surface.h FitFreeSurface, the one measurement the observers and benches use too.
//
// Continuous flow (asserted): in EVERY snapshot the surface beads move downhill, mean v_x below
// -0.02 m/s. In solid-body rotation (between avalanches) the surface at y = h < 0 moves with
// v_x = -omega y = +0.016 m/s, uphill, so one frozen snapshot fails this. And the angle is
// steady: its standard deviation over the snapshots below 3.5 deg; intermittent avalanching
// swings between the maximum angle of stability and the angle of rest, which differ by 5-10 deg
// for glass beads.
//
// The paper's 23 deg: Repose.DISABLED_AngleNearThePapers23Degrees asserts 23 +- 5 deg (the paper
// gives no error bar; 5 deg covers the fit scatter of ~2 deg per snapshot and the size
// difference, D/d = 20 here vs 70). It is DISABLED because it FAILS today: measured
// 30.4 +- 1.6 deg (this scene, engine of 2026-12-14 07:10), 29.8 +- 2.3 deg (an earlier engine
// build), 30.6 +- 2.2 deg (D = 6 cm, 4860 beads, dt = t_c/10): not a size effect; 30.6 +- 1.0
// deg (D = 4 cm at the paper's dt = t_c/50, 7 snapshots over 0.6 s): not the time step.
// LIGGGHTS 3.8 and LAMMPS on the same settled bed give the same 30-32 deg (bench/dem_vs_peers.sh):
// not our engine. Appendix B's tangential law read literally ([material] tangential_law =
// "slip-direction", force along the present slip) gives 31.9 +- 0.2 deg against Cundall-Strack's
// 29.9 +- 0.3 deg on the same 2.5-rotation D = 4 cm run (2026-12-14, 40 snapshots): not the
// friction law either. An open discrepancy with the paper (results/paper/README.md has the runs). Run
// it with --gtest_also_run_disabled_tests. ReachesContinuousFlow asserts continuous flow and
// the angle of the LIGGGHTS reference on this scene (29.92 deg, within the measured spread).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/geometry.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/free_surface.h"
#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

constexpr double kDiameter = 0.04;  // m
// The scene: tests/data/repose_scene.toml (seed 11), the file bench/repose_reference.sh runs.
const fs::path kScene = fs::path(TUMBLER_SOURCE_DIR) / "tests/data/repose_scene.toml";

struct SurfaceFit {
  double angle_deg = 0.0;
  int columns = 0;
  double mean_vx = 0.0;  // m/s, surface beads
};

// The project's one free-surface fit (sim/free_surface.h), with its defaults: the central
// region |z| < R/2, |x| < 0.6 of the local half chord, columns of 2d x 2d.
SurfaceFit FitSurface(const Frame& f, double R, double d, double level) {
  FreeSurfaceFitOptions o;
  o.tumbler = Tumbler::Sphere(2 * R).geometry();
  o.particle_diameter = d;
  o.level = level;
  const FreeSurfaceFit fit = FitFreeSurface(f.view(), o);
  SurfaceFit out;
  out.angle_deg = fit.angle * 180.0 / kPi;
  out.columns = fit.columns;
  out.mean_vx = fit.mean_vx;
  return out;
}

struct ReposeResult {
  RunSummary summary;
  double wall_seconds = 0.0;
  std::vector<double> times, angles, surface_vx;
  double mean = 0.0, sd = 0.0;
};

// The run, once per process (both tests share it).
const ReposeResult& Result() {
  static const ReposeResult r = [] {
    ReposeResult out;
    const Scene scene = LoadScene(kScene);
    const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "repose";
    fs::remove_all(dir);
    fs::create_directories(dir);
    RunOptions opt;
    opt.output = dir / "repose.h5";
    const auto t0 = std::chrono::steady_clock::now();
    out.summary = RunScene(scene, opt);
    out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    StoreReader rd(opt.output);
    const std::vector<double> times = rd.times();
    const double R = kDiameter / 2, d = 0.002;
    for (std::size_t i = 0; i < rd.frame_count(); ++i) {
      if (times[i] < 0.6 - 1e-9) continue;
      const SurfaceFit fit = FitSurface(rd.ReadFrame(i), R, d, out.summary.predicted_level);
      std::printf("t = %.2f s: angle %.2f deg over %d columns, surface v_x %.3f m/s\n", times[i], fit.angle_deg,
                  fit.columns, fit.mean_vx);
      out.times.push_back(times[i]);
      out.angles.push_back(fit.angle_deg);
      out.surface_vx.push_back(fit.mean_vx);
    }
    for (double a : out.angles) out.mean += a;
    out.mean /= std::max<std::size_t>(1, out.angles.size());
    for (double a : out.angles) out.sd += (a - out.mean) * (a - out.mean);
    out.sd = std::sqrt(out.sd / std::max<std::size_t>(1, out.angles.size() - 1));
    std::printf(
        "dynamic angle of repose %.2f +- %.2f deg (sd over %zu snapshots); settled level "
        "%.4f m vs predicted %.4f m; %d beads; %.0f s wall (%.3g particle-steps/s "
        "rotating)\n",
        out.mean, out.sd, out.angles.size(), out.summary.settled_level, out.summary.predicted_level,
        out.summary.particles, out.wall_seconds, out.summary.particle_steps_per_second);
    return out;
  }();
  return r;
}

TEST(Repose, ReachesContinuousFlow) {
  const ReposeResult& r = Result();
  ASSERT_TRUE(r.summary.completed);
  EXPECT_EQ(r.summary.warnings.total(), 0) << r.summary.warnings.Describe();
  EXPECT_TRUE(r.summary.settle_converged);
  ASSERT_EQ(r.angles.size(), 11u);
  for (std::size_t i = 0; i < r.angles.size(); ++i)
    EXPECT_LT(r.surface_vx[i], -0.02) << "surface not flowing downhill at t = " << r.times[i];
  EXPECT_LT(r.sd, 3.5) << "angle not steady: not continuous flow";
  // The independent reference (bench/repose_reference.sh, 2026-12-21): LIGGGHTS 3.8 on this
  // scene, 29.75 and 30.10 deg (seeds 11, 12; mean 29.92); tumbler over seeds 11-15 29.31-30.87,
  // run-to-run sd 0.57 deg. Tolerance 2.0 deg = 3 x sqrt(0.57^2 + 0.25^2 / 2), the spread of one
  // run's mean around the reference's: an engine whose angle moved by a third of the gap to the
  // paper's 23 deg fails.
  EXPECT_NEAR(r.mean, 29.92, 2.0) << "the LIGGGHTS reference on this scene";
}

TEST(Repose, DISABLED_AngleNearThePapers23Degrees) {
  const ReposeResult& r = Result();
  ASSERT_EQ(r.angles.size(), 11u);
  EXPECT_NEAR(r.mean, 23.0, 5.0);
}

}  // namespace
}  // namespace tumbler::sim
