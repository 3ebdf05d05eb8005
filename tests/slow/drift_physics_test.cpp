// The axial drift the passes observer must see, on a run this machine can afford, with checks
// that fail when the drift is wrong.
//
// Scene: scenes.h kDriftScene, the scene of bench/drift_crosscheck.sh with its defaults (D = 4 cm
// smooth sphere, f = 30 %, d = 2 mm, 30 rpm, the paper's material, dt = t_c / 10 -- the one
// deviation from the paper's t_c / 50, to stay affordable --, seed 3, 2.5 rotations), the
// passes (every T/50), free-surface and mean-field observers inline. One run, shared by the tests
// here (shared_run.h). Passes before 0.5 T (the spin-up) are not used.
//
// Measured: Dz(z) of surface particles at the wall (Sec. III B, Fig. 8a) binned in 1.25 d, and
// D = <dz sign(z)> over 0.2 w < |z| < 0.8 w on each side (> 0: poleward).
//
// DriftPhysics.AntisymmetricNonzeroAndZeroAtTheEquator (EvaluateDrift):
//  - nonzero: on each side |D| > 3 of its standard errors, with the same sign on both (dz is an
//    odd function of z). A run without drift fails here: shown by
//    ChecksFailOnTheRunWithItsDriftZeroed, which feeds the same checks this run's passes with the
//    odd part of dz removed (dz - sign(z) D_side: the same scatter, no drift);
//  - antisymmetric: the two sides' D agree within their 99 % interval;
//  - zero at the equator: the equator bin (|z| < 0.625 d) holds zero within its 95 % interval.
// DriftPhysics.MatchesLiggghtsOnTheSameScene: D (both sides pooled) against LIGGGHTS 3.8 on this
// scene, measured by bench/drift_crosscheck.sh with its defaults (the same beads, contact numbers
// and settling through `tumbler export liggghts`, the same `tumbler observe --passes`):
// kLiggghtsDrift = -0.57 d (261 passes; 95 % half width 0.15 d, so a standard error of 0.077 d;
// 2026-12-14). Tolerance: 3 x sqrt(s_run^2 + se_L^2), with s_run = kRunSpread the
// run-to-run standard deviation of one run's D measured over seeds (see kRunSpread). The zeroed
// run (D = 0) is 0.57 d away: it fails this check too.
//
// DISABLED_PolewardAtTheSurfaceEquatorwardDeeper: the paper's sign (poleward at the surface,
// equatorward deeper; Figs. 6-8). It FAILS on this engine at D = 4 cm (D/d = 20; the paper:
// 10-14 cm): the drift comes out EQUATORWARD at the wall, consistently in tumbler and in
// LIGGGHTS (bench/drift_crosscheck.sh, 2026-12-14: tumbler -0.66 +- 0.15 d (268 passes),
// LIGGGHTS -0.57 +- 0.15 d (261), difference -0.09 +- 0.21 d, every |z|/w bin of 0.2 negative in
// both; angle of repose 30.5 vs 29.8 deg; mean field <v_z sign z> in the upper half of the
// flowing layer -0.74 / -0.83 mm/s, lower half -0.04 / +0.22 mm/s). So the equatorward sign is
// neither our engine nor our observer: the model/scene gives it. Tumbler only: D = 6 cm (D/d =
// 30): -0.70 +- 0.13 d (626 passes), no trend toward the paper's sign; rough wall: -0.53 +- 0.15 d;
// appendix B's tangential law read literally (tangential_law = "slip-direction"): -0.53 +- 0.14 d;
// the stay after the pass at the wall only (passes wall = "after"): -0.18 / -0.24 +- 0.13 d
// (tumbler / LIGGGHTS), still equatorward. Open: k_n = 2.7e3 N/m from the t_c formula (Table I
// lists 7.32e4 N/m and gamma_n = 0.206 kg/s, both 27x the formula's values) and D itself
// (10-14 cm: the lead's paper-scale runs). Run it with --gtest_also_run_disabled_tests.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "slow/scenes.h"
#include "slow/shared_run.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/stats.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/velocity_field.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;
constexpr double kD = 0.04, kd = 0.002, kOmega = std::numbers::pi, kT = 2.0;

// LIGGGHTS 3.8 on this scene (bench/drift_crosscheck.sh defaults, 2026-12-14), in d, and its
// standard error.
constexpr double kLiggghtsDrift = -0.57, kLiggghtsSe = 0.15 / 1.96;
// Run-to-run spread of one run's D, in d: the sample standard deviation of D over five tumbler
// runs of this scene that differ only in the seed (the initial lattice jitter; `tumbler sim` on
// scenes.h kDriftScene with seed = 3..7, D from each run's passes table exactly as here;
// 2026-12-21). It is twice a run's own standard error (0.08 d): the passes of one run are not
// independent (the same beads, one flow), so the spread between runs is the honest yardstick.
constexpr double kRunSpread = 0.15;  // seeds 3-7: -0.653, -0.388, -0.325, -0.442, -0.644 d (each +- 0.08)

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

// The checks of the file comment on one set of passes (z, dz in m); w: the surface half width.
struct DriftChecks {
  Mean pos, neg, both;  // dz sign(z) over 0.2 w < |z| < 0.8 w: z > 0, z < 0, pooled (m)
  bool have_equator = false;
  core::Bin equator;
  std::vector<core::Bin> bins;
  bool nonzero = false, antisymmetric = false, equator_zero = false, matches_liggghts = false;
};

DriftChecks EvaluateDrift(const std::vector<double>& z, const std::vector<double>& dz, double w) {
  DriftChecks c;
  core::BinOptions bo;
  bo.width = 1.25 * kd;
  bo.origin = -0.625 * kd;
  c.bins = core::BinByPosition(z, dz, bo);
  for (const core::Bin& b : c.bins)
    if (b.index == 0) c.have_equator = true, c.equator = b;
  std::vector<double> pos, neg, both;
  for (std::size_t i = 0; i < z.size(); ++i) {
    const double a = std::abs(z[i]) / w;
    if (a < 0.2 || a > 0.8) continue;
    const double s = z[i] > 0 ? dz[i] : -dz[i];
    (z[i] > 0 ? pos : neg).push_back(s);
    both.push_back(s);
  }
  c.pos = MeanOf(pos);
  c.neg = MeanOf(neg);
  c.both = MeanOf(both);
  c.nonzero = std::abs(c.pos.mean) > 3 * c.pos.se && std::abs(c.neg.mean) > 3 * c.neg.se &&
              (c.pos.mean > 0) == (c.neg.mean > 0);
  c.antisymmetric = std::abs(c.pos.mean - c.neg.mean) < 2.576 * std::hypot(c.pos.se, c.neg.se);
  c.equator_zero = c.have_equator && std::abs(c.equator.mean) < c.equator.ci_half_width;
  const double tol = 3.0 * std::hypot(kRunSpread, kLiggghtsSe);
  c.matches_liggghts = std::abs(c.both.mean / kd - kLiggghtsDrift) <= tol;
  return c;
}

void Print(const char* what, const DriftChecks& c, double w) {
  std::printf("%s:\n| z/w | n | mean dz/d | 95%% CI half width /d |\n|---|---|---|---|\n", what);
  for (const core::Bin& b : c.bins)
    std::printf("| %+.2f | %d | %+.3f | %.3f |\n", b.mean_position / w, b.count, b.mean / kd, b.ci_half_width / kd);
  std::printf(
      "dz sign(z) over 0.2 w < |z| < 0.8 w (> 0: poleward): z > 0: %+.3f +- %.3f d (n %d); z < 0: %+.3f +- "
      "%.3f d (n %d); both %+.3f +- %.3f d\n",
      c.pos.mean / kd, c.pos.se / kd, c.pos.n, c.neg.mean / kd, c.neg.se / kd, c.neg.n, c.both.mean / kd,
      c.both.se / kd);
  if (c.have_equator)
    std::printf("equator bin: %+.3f +- %.3f d (n %d)\n", c.equator.mean / kd, c.equator.ci_half_width / kd,
                c.equator.count);
  std::printf("checks: nonzero %d, antisymmetric %d, zero at the equator %d, LIGGGHTS %+.2f d within %.2f d: %d\n",
              c.nonzero, c.antisymmetric, c.equator_zero, kLiggghtsDrift, 3.0 * std::hypot(kRunSpread, kLiggghtsSe),
              c.matches_liggghts);
}

struct DriftRun {
  testing::SharedRun run;
  double w = 0;
  std::vector<double> z, dz;
  std::size_t layer_bins = 0;
  double upper = 0, lower = 0;  // <v_z sign z> in the flowing layer's upper / lower half, m/s
};

const DriftRun& Drift() {
  static const DriftRun r = [] {
    DriftRun out;
    out.run = testing::GetSharedRun(testing::kDriftName, testing::kDriftScene);
    const StoreReader rd(out.run.file);
    const ObservationTable p = rd.ReadTable("passes");
    const Tumbler tumbler = Tumbler::Sphere(kD);
    FreeSurfaceOptions fo;
    fo.fill = 0.30;
    const double level = SolveFreeSurface(tumbler, fo).level;
    out.w = SurfaceHalfWidth(tumbler, level);
    for (std::size_t i = 0; i < p.rows(); ++i) {
      if (p.Real("t_first")[i] < 0.5 * kT) continue;
      out.z.push_back(p.Real("z")[i]);
      out.dz.push_back(p.Real("dz")[i]);
    }
    std::printf("passes: %zu after the spin-up (of %zu); w = %.4f m, level %.4f m\n", out.z.size(), p.rows(), out.w,
                level);

    // Deeper: the mean field's flowing layer, upper vs lower half.
    const VelocityField f = VelocityField::FromStored(rd.ReadArray(kFieldVelocityPath), rd.ReadArray(kFieldCountsPath),
                                                      rd.ReadTable(kFieldGridTable));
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
      if (c.depth < median)
        up += c.vz_pole * c.n, upn += c.n;
      else
        lo += c.vz_pole * c.n, lon += c.n;
    }
    out.upper = up / upn;
    out.lower = lo / lon;
    std::printf(
        "mean field: beta %.1f deg, %zu flowing-layer bins, median depth %.2f d; <v_z sign z> upper half "
        "%+.2f mm/s, lower half %+.2f mm/s (> 0: poleward)\n",
        beta * 180 / std::numbers::pi, layer.size(), median / kd, 1e3 * out.upper, 1e3 * out.lower);
    return out;
  }();
  return r;
}

TEST(DriftPhysics, AntisymmetricNonzeroAndZeroAtTheEquator) {
  const DriftRun& r = Drift();
  EXPECT_EQ(r.run.warnings, 0) << r.run.warnings_text;
  ASSERT_GT(r.z.size(), 200u);
  const DriftChecks c = EvaluateDrift(r.z, r.dz, r.w);
  Print("this run", c, r.w);
  ASSERT_GT(c.pos.n, 50);
  ASSERT_GT(c.neg.n, 50);
  EXPECT_TRUE(c.nonzero) << "no drift";
  EXPECT_TRUE(c.antisymmetric) << "not antisymmetric";
  EXPECT_TRUE(c.equator_zero) << "drift at the equator";
}

TEST(DriftPhysics, MatchesLiggghtsOnTheSameScene) {
  const DriftRun& r = Drift();
  const DriftChecks c = EvaluateDrift(r.z, r.dz, r.w);
  std::printf("D = %+.3f +- %.3f d (n %d); LIGGGHTS %+.2f +- %.3f d; run-to-run spread %.3f d; tolerance %.3f d\n",
              c.both.mean / kd, c.both.se / kd, c.both.n, kLiggghtsDrift, kLiggghtsSe, kRunSpread,
              3.0 * std::hypot(kRunSpread, kLiggghtsSe));
  EXPECT_TRUE(c.matches_liggghts);
}

// The same checks must fail on a run without drift: this run's passes with the odd part of dz
// removed on each side (dz - sign(z) D_side over the whole side: the same scatter, zero drift).
TEST(DriftPhysics, ChecksFailOnTheRunWithItsDriftZeroed) {
  const DriftRun& r = Drift();
  const DriftChecks c = EvaluateDrift(r.z, r.dz, r.w);
  std::vector<double> zeroed = r.dz;
  for (std::size_t i = 0; i < zeroed.size(); ++i) zeroed[i] -= r.z[i] > 0 ? c.pos.mean : -c.neg.mean;
  const DriftChecks z = EvaluateDrift(r.z, zeroed, r.w);
  Print("drift zeroed", z, r.w);
  EXPECT_FALSE(z.nonzero);
  EXPECT_FALSE(z.matches_liggghts);
}

TEST(DriftPhysics, DISABLED_PolewardAtTheSurfaceEquatorwardDeeper) {
  const DriftRun& r = Drift();
  const DriftChecks c = EvaluateDrift(r.z, r.dz, r.w);
  EXPECT_GT(c.pos.mean, 1.96 * c.pos.se) << "no poleward drift at z > 0";
  EXPECT_GT(c.neg.mean, 1.96 * c.neg.se) << "no poleward drift at z < 0";
  ASSERT_GT(r.layer_bins, 10u);
  EXPECT_GT(r.upper, 0.0) << "upper flowing layer not poleward";
  EXPECT_LT(r.lower, 0.0) << "lower flowing layer not equatorward";
}

}  // namespace
}  // namespace tumbler::sim
