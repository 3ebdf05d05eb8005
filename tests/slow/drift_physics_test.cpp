// Issue 8 item 11: the physics the observers must see, on runs this machine can afford.
//
// Scene (both runs): D = 4 cm smooth sphere, d = 2 mm, 30 rpm, the paper's material (Table I;
// k_n, gamma_n from t_c = 1e-4 s and e = 0.87), dt = t_c / 10 (as tests/slow/repose_test.cpp:
// the one deviation from the paper's t_c / 50, to stay affordable).
//
// Drift (f = 30 %, 3 rotations, observers inline: passes every T/50, field every 100 steps):
//  - Dz(z) of surface particles at the wall (the paper's Sec. IV B, Fig. 8a) binned in 1.25 d;
//  - antisymmetric about the equator (asserted): the mean Dz sign(z) over 0.2 w < |z| < 0.8 w of
//    the two halves agree within their 99 % interval, and the equator bin (|z| < 0.625 d) holds
//    zero within its 95 % interval;
//  - poleward near the surface (the paper): mean Dz sign(z) > 0 over 0.2 w < |z| < 0.8 w, on
//    each side; equatorward deeper (Figs. 6, 7: the circulation): in the mean velocity field,
//    the flowing layer's bins (|<v> - omega x r| > 0.5 omega R, |z| > 1.5 d), split at their
//    median depth below the fitted free surface, carry <v_z sign z> > 0 in the upper half and
//    < 0 in the lower half.
//    DISABLED because it FAILS on this engine at D = 4 cm (D/d = 20; the paper: 10-14 cm): the
//    drift comes out with the OPPOSITE sign, consistently in both measures. Measured
//    (2026-12-14, seed 5, 3 rotations): 515 wall passes after the spin-up, Dz sign(z) =
//    -0.44 +- 0.09 d (z > 0) and -0.60 +- 0.09 d (z < 0), i.e. equatorward, growing toward the
//    poles; equator bin +0.18 +- 0.37 d; mean field <v_z sign z> -0.52 mm/s in the upper half
//    of the flowing layer, +0.45 mm/s in the lower half (beta 29.8 deg). (An earlier bed test,
//    velocity only, gave -0.31 / -0.35 d over 4 rotations.) Antisymmetry and the zero at the
//    equator hold.
//    CROSS-CHECK (2026-12-14, bench/drift_crosscheck.sh; seed 3, dt = t_c/10 = 1e-5 s in both
//    engines -- the machine was loaded, t_c/20 did not fit --, 2.5 rotations, snapshots every
//    T/50, passes after 0.5 T, both runs through the same `tumbler observe --passes --repose`
//    and through an independent numpy re-analysis of the snapshots): Dz sign(z) over
//    0.2 < |z|/w < 0.8 = tumbler -0.66 +- 0.15 d (268 passes; numpy -0.62 +- 0.14),
//    LIGGGHTS 3.8 (1 rank, same beads, contact numbers and settling via `tumbler export
//    liggghts`, mesh wall with surface_ang_vel) -0.57 +- 0.15 d (261; numpy -0.59 +- 0.14);
//    difference -0.09 +- 0.21 d; every |z|/w bin of 0.2 negative in both; angle of repose 30.5
//    vs 29.8 deg. Mean field from the same snapshots (this test's split): <v_z sign z> upper half
//    -0.74 (tumbler) / -0.83 (LIGGGHTS) mm/s, lower half -0.04 / +0.22 mm/s. So the equatorward
//    sign is neither our engine nor our observer: the model/scene gives it. Tumbler only:
//    D = 6 cm (D/d = 30, 4,860 beads): -0.70 +- 0.13 d (626 passes), 30.8 deg -- no trend
//    toward the paper's sign from D/d = 20 to 30; rough wall (frozen monolayer, D = 4 cm,
//    band measured from its inner surface): -0.53 +- 0.15 d, 34.7 deg. Selection variants
//    (numpy, D = 4 cm): the stay after the pass at the wall only: -0.18 / -0.24 +- 0.13 d
//    (tumbler / LIGGGHTS), still equatorward. Shared model choices that differ from the paper
//    and may matter: the tangential law (both engines: Cundall-Strack, F_t = -k_s zeta capped
//    at mu F_n; the paper's appendix B writes F_t = -min(mu |F_n|, k_s |zeta|) sign(V_s), along
//    the current slip velocity, weaker static friction -- compare its 23 deg with our 30 deg;
//    TRIED (2026-12-14, tangential_law = "slip-direction", D = 4 cm, seed 11, 2.5 rotations,
//    same analysis in numpy over n = 1 passes): Dz sign(z) = -0.53 +- 0.14 d (314 passes),
//    angle 31.9 deg, against Cundall-Strack's -0.48 +- 0.15 d (267), 29.9 deg on the same
//    scene: the law is not the cause);
//    k_n = 2.7e3 N/m from its t_c formula (Table I lists 7.32e4 N/m and gamma_n = 0.206 kg/s,
//    both 27x the formula's values); and D itself (the paper: 10-14 cm; D = 10 cm has 4.6x the beads of
//    the D = 6 cm run). Run it with --gtest_also_run_disabled_tests.
// Residence (f = 50 %, 3 rotations): the fixed-bed stays of the surface particles at the wall
// (table wall_residence): tau_fl/T well below tau/T (DISABLED: measured half of it, see below);
// tau/T > 0.5 (paper appendix A, Table II: 0.536, measured with a 3 mm tracer that rides at the
// wall) and within 0.05 of 0.536 (DISABLED: measured 0.440, see below). The 3 mm
// tracer's own cycles are printed: over 3 rotations (an earlier run of this test) it gave
// tau/T = 0.35 +- 0.02, tau_fl/T = 0.29 over 3 cycles -- it starts at the bed's centre, where
// the flowing layer (several d in a 4 cm sphere) takes a large part of each cycle, and had not
// migrated to the wall as the paper's tracer does.
// Passes before 0.5 T (the spin-up) are not used.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/geometry.h"
#include "tumbler/core/stats.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"
#include "tumbler/sim/velocity_field.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;
constexpr double kD = 0.04, kd = 0.002, kOmega = std::numbers::pi, kT = 2.0;

std::string SceneText(double fill, double rotations, const std::string& particles, const std::string& observe) {
  return "seed = 5\n[material]\ndensity = 1308.0\nfriction = 0.7\nrestitution = 0.87\ncollision_time = 1e-4\n"
         "[tumbler]\nshape = \"sphere\"\ndiameter = 0.04\nwall = \"smooth\"\nrpm = 30.0\nfill = " +
         std::to_string(fill) + "\n[particles]\ndiameter = 0.002\n" + particles +
         "[fill]\nsettle_speed = 0.01\nsettle_max_time = 0.5\n[integration]\nsteps_per_collision = 10\n"
         "rotations = " + std::to_string(rotations) + "\n[observe]\n" + observe + "[output]\nsnapshot_interval = 1.0\n";
}

fs::path RunDem(const std::string& name, const std::string& text, RunSummary* sum) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunOptions opt;
  opt.output = dir / "run.h5";
  opt.threads = 1;
  const auto t0 = std::chrono::steady_clock::now();
  *sum = RunScene(ParseScene(text, name + ".toml"), opt);
  std::printf("%s: %d beads, %lld steps, %.0f s wall, %.3g particle-steps/s rotating, observe %.2f s, warnings %s\n",
              name.c_str(), sum->particles, static_cast<long long>(sum->steps),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
              sum->particle_steps_per_second, sum->timing.observe, sum->warnings.Describe().c_str());
  for (const std::string& m : sum->warning_messages) std::printf("  %s\n", m.c_str());
  return opt.output;
}

struct Mean {
  double mean = 0, se = 0;
  int n = 0;
};
Mean MeanOf(const std::vector<double>& v) {
  Mean m;
  m.n = static_cast<int>(v.size());
  for (double x : v) m.mean += x / m.n;
  double ss = 0;
  for (double x : v) ss += (x - m.mean) * (x - m.mean);
  m.se = m.n > 1 ? std::sqrt(ss / (m.n - 1) / m.n) : INFINITY;
  return m;
}

struct DriftResult {
  RunSummary sum;
  std::size_t passes = 0;
  std::vector<core::Bin> bins;
  Mean pos, neg;             // dz sign(z) over 0.2 w < |z| < 0.8 w, z > 0 and z < 0, m
  bool have_equator = false;
  core::Bin equator;
  std::size_t layer_bins = 0;
  double upper = 0, lower = 0;  // <v_z sign z> in the flowing layer's upper / lower half, m/s
};

const DriftResult& Drift() {
  static const DriftResult r = [] {
    DriftResult out;
    const fs::path run =
        RunDem("drift30", SceneText(0.30, 3.0, "", "passes = true\nrepose = true\nfield = { bin = 1.3, every = 100 }\n"), &out.sum);
    const StoreReader rd(run);
    const ObservationTable p = rd.ReadTable("passes");
    const Tumbler tumbler = Tumbler::Sphere(kD);
    FreeSurfaceOptions fo;
    fo.fill = 0.30;
    const double level = SolveFreeSurface(tumbler, fo).level, w = SurfaceHalfWidth(tumbler, level);
    std::vector<double> z, dz;
    for (std::size_t i = 0; i < p.rows(); ++i) {
      if (p.Real("t_first")[i] < 0.5 * kT) continue;
      z.push_back(p.Real("z")[i]);
      dz.push_back(p.Real("dz")[i]);
    }
    out.passes = z.size();
    std::printf("passes: %zu after the spin-up (of %zu); w = %.4f m, level %.4f m\n", z.size(), p.rows(), w, level);
    core::BinOptions bo;
    bo.width = 1.25 * kd;
    bo.origin = -0.625 * kd;
    out.bins = core::BinByPosition(z, dz, bo);
    std::printf("| z/w | n | mean dz/d | 95%% CI half width /d |\n|---|---|---|---|\n");
    for (const core::Bin& b : out.bins) {
      std::printf("| %+.2f | %d | %+.3f | %.3f |\n", b.mean_position / w, b.count, b.mean / kd, b.ci_half_width / kd);
      if (b.index == 0) out.have_equator = true, out.equator = b;
    }
    std::vector<double> pos, neg;
    for (std::size_t i = 0; i < z.size(); ++i) {
      const double a = std::abs(z[i]) / w;
      if (a < 0.2 || a > 0.8) continue;
      (z[i] > 0 ? pos : neg).push_back(z[i] > 0 ? dz[i] : -dz[i]);
    }
    out.pos = MeanOf(pos);
    out.neg = MeanOf(neg);
    std::printf("dz sign(z) over 0.2 w < |z| < 0.8 w (> 0: poleward): z > 0: %+.3f +- %.3f d (n %d); z < 0: %+.3f "
                "+- %.3f d (n %d)\n",
                out.pos.mean / kd, out.pos.se / kd, out.pos.n, out.neg.mean / kd, out.neg.se / kd, out.neg.n);
    if (out.have_equator)
      std::printf("equator bin: %+.3f +- %.3f d (n %d)\n", out.equator.mean / kd, out.equator.ci_half_width / kd,
                  out.equator.count);

    // Deeper: the mean field's flowing layer, upper vs lower half.
    const VelocityField f = VelocityField::FromStored(rd.ReadArray(kFieldVelocityPath),
                                                      rd.ReadArray(kFieldCountsPath), rd.ReadTable(kFieldGridTable));
    const ObservationTable fs_t = rd.ReadTable("free_surface");
    std::vector<double> ang, hgt;
    for (std::size_t i = 0; i < fs_t.rows(); ++i)
      if (fs_t.Real("time")[i] >= 0.5 * kT && fs_t.Integer("ok")[i]) {
        ang.push_back(fs_t.Real("angle")[i]);
        hgt.push_back(fs_t.Real("height")[i]);
      }
    const double beta = MeanOf(ang).mean, h0 = MeanOf(hgt).mean;
    struct Cell {
      double depth, vz_pole;
      std::int64_t n;
    };
    std::vector<Cell> layer;
    const double R = 0.5 * kD, min_count = 0.2 * static_cast<double>(f.frames());
    for (int i = 0; i < f.nx(); ++i)
      for (int j = 0; j < f.ny(); ++j)
        for (int k = 0; k < f.nz(); ++k) {
          const std::int64_t n = f.Count(i, j, k);
          if (n < min_count) continue;
          const Eigen::Vector3d c = f.BinCenter(i, j, k), v = f.MeanAt(i, j, k);
          const Eigen::Vector3d sb(-kOmega * c.y(), kOmega * c.x(), 0.0);
          if ((v - sb).norm() < 0.5 * kOmega * R || std::abs(c.z()) < 1.5 * kd) continue;
          const double depth = (h0 + std::tan(beta) * c.x() - c.y()) * std::cos(beta);
          layer.push_back({depth, v.z() * (c.z() > 0 ? 1.0 : -1.0), n});
        }
    out.layer_bins = layer.size();
    if (layer.empty()) return out;
    std::vector<double> depths;
    for (const Cell& c : layer) depths.push_back(c.depth);
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
    const double median = depths[depths.size() / 2];
    double up = 0, upn = 0, lo = 0, lon = 0;
    for (const Cell& c : layer) {
      if (c.depth < median) up += c.vz_pole * c.n, upn += c.n;
      else lo += c.vz_pole * c.n, lon += c.n;
    }
    out.upper = up / upn;
    out.lower = lo / lon;
    std::printf("mean field: beta %.1f deg, %zu flowing-layer bins, median depth %.2f d; <v_z sign z> upper half "
                "%+.2f mm/s, lower half %+.2f mm/s (> 0: poleward)\n",
                beta * 180 / std::numbers::pi, layer.size(), median / kd, 1e3 * out.upper, 1e3 * out.lower);
    return out;
  }();
  return r;
}

TEST(DriftPhysics, AntisymmetricAboutTheEquatorAndZeroThere) {
  const DriftResult& r = Drift();
  ASSERT_TRUE(r.sum.completed);
  EXPECT_EQ(r.sum.warnings.total(), 0) << r.sum.warnings.Describe();
  ASSERT_GT(r.passes, 200u);
  ASSERT_GT(r.pos.n, 50);
  ASSERT_GT(r.neg.n, 50);
  EXPECT_LT(std::abs(r.pos.mean - r.neg.mean), 2.576 * std::hypot(r.pos.se, r.neg.se)) << "not antisymmetric";
  ASSERT_TRUE(r.have_equator);
  EXPECT_LT(std::abs(r.equator.mean), r.equator.ci_half_width) << "drift at the equator";
}

TEST(DriftPhysics, DISABLED_PolewardAtTheSurfaceEquatorwardDeeper) {
  const DriftResult& r = Drift();
  EXPECT_GT(r.pos.mean, 1.96 * r.pos.se) << "no poleward drift at z > 0";
  EXPECT_GT(r.neg.mean, 1.96 * r.neg.se) << "no poleward drift at z < 0";
  ASSERT_GT(r.layer_bins, 10u);
  EXPECT_GT(r.upper, 0.0) << "upper flowing layer not poleward";
  EXPECT_LT(r.lower, 0.0) << "lower flowing layer not equatorward";
}

struct ResidenceResult {
  RunSummary sum;
  Mean tau, tau_fl;
};

const ResidenceResult& Residence() {
  static const ResidenceResult out = [] {
    ResidenceResult r;
    const fs::path run =
        RunDem("residence50", SceneText(0.50, 3.0, "tracer_diameter = 0.003\n", "passes = true\nresidence = true\n"), &r.sum);
    const StoreReader rd(run);
    // Surface particles at the wall (the paper's tracer rides there): every stay after the spin-up.
    const ObservationTable w = rd.ReadTable("wall_residence");
    std::vector<double> tau, tau_fl, tau_strict;
    int short_gaps = 0;
    for (std::size_t i = 0; i < w.rows(); ++i) {
      if (w.Real("t_begin")[i] < 0.5 * kT) continue;
      tau.push_back(w.Real("tau_over_T")[i]);
      if (w.Real("wall_fraction")[i] == 1.0) tau_strict.push_back(tau.back());
      const double fl = w.Real("tau_fl_over_T")[i];
      if (std::isnan(fl)) continue;  // no stay after it within the run
      tau_fl.push_back(fl);
      if (fl < 0.03) ++short_gaps;  // one or two samples (T/50): a split stay?
    }
    const Mean ts = MeanOf(tau_strict);
    r.tau = MeanOf(tau);
    r.tau_fl = MeanOf(tau_fl);
    std::printf("wall stays within the band throughout: tau/T = %.3f +- %.3f over %d; flowing gaps < 0.03 T: %d of "
                "%zu\n",
                ts.mean, ts.se, ts.n, short_gaps, tau_fl.size());
    std::printf("wall particles: tau/T = %.3f +- %.3f over %d stays (paper 0.536), tau_fl/T = %.3f +- %.3f over %d\n",
                r.tau.mean, r.tau.se, r.tau.n, r.tau_fl.mean, r.tau_fl.se, r.tau_fl.n);
    // The tracer itself (reported; few cycles in 3 rotations, and a 3 mm bead placed at the
    // bed's centre has not yet migrated to the wall and the top of the layer as in the paper).
    const ObservationTable t = rd.ReadTable("residence");
    for (std::size_t i = 0; i < t.rows(); ++i)
      std::printf("tracer cycle %zu: tau/T %.3f, tau_fl/T %.3f, z %.4f m, t %.2f s\n", i, t.Real("tau_over_T")[i],
                  t.Real("tau_fl_over_T")[i], t.Real("z")[i], t.Real("t_begin")[i]);
    return r;
  }();
  return out;
}

// DISABLED: FAILS. Measured (2026-12-14, 3 rotations): tau_fl/T = 0.222 +- 0.001 over 1307 gaps
// against tau/T = 0.440 +- 0.002, a ratio of 0.5, not the paper's "about an order of magnitude".
// The engine's summation order of session 4 gave 0.214 +- 0.002 over 1322. It passed before on
// 1.5 rotations only because that window censored the gaps: only a gap short enough to end in
// a new stay before the run ended was counted (17 to 38 of them, 0.09 to 0.16 depending on the
// trajectory). The gap starts where the bead leaves solid-body rotation, below the free surface
// (see TauOverTAboveOneHalfAtHalfFill), so it holds part of the bed. Open, with that test.
TEST(DriftPhysics, DISABLED_FlowingLayerPassageShortAgainstTheStay) {
  const ResidenceResult& r = Residence();
  ASSERT_TRUE(r.sum.completed);
  EXPECT_EQ(r.sum.warnings.total(), 0) << r.sum.warnings.Describe();
  ASSERT_GT(r.tau.n, 100);
  ASSERT_GT(r.tau_fl.n, 3);
  EXPECT_LT(r.tau_fl.mean, 0.3 * r.tau.mean);  // appendix A: "about an order of magnitude less"
}

// DISABLED: FAILS. Measured (2026-12-14, 3 rotations): tau/T = 0.440 +- 0.002 over 1915 wall
// stays, below the geometric 1/2 and the paper's 0.536. The stay's end is where the bead's
// velocity leaves solid-body rotation by 0.25 omega R, which at the bed's upper end (a smooth
// wall, a 4 cm sphere) happens before the bead reaches the free surface; the paper measured a
// tracer seen at the wall. Open.
TEST(DriftPhysics, DISABLED_TauOverTAboveOneHalfAtHalfFill) {
  const ResidenceResult& r = Residence();
  EXPECT_GT(r.tau.mean - 1.96 * r.tau.se, 0.5);
  EXPECT_NEAR(r.tau.mean, 0.536, 0.05);
}

}  // namespace
}  // namespace tumbler::sim
