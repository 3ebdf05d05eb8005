// report::Compare on synthetic observation files written through the store API. Every expected
// number is computed here, independently (plain loops, closed forms, Student-t table values).
#include "tumbler/report/compare.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "report/synthetic_stores.h"
#include "tumbler/core/error.h"
#include "tumbler/core/tumbler_keys.h"

namespace tumbler::testing {
namespace {

namespace fs = std::filesystem;
using report::Compare;
using report::Comparison;
using ::testing::HasSubstr;

// Sphere D = 14 cm at f = 50 %: the surface is the equatorial plane, w = R = 7 cm exactly.
constexpr double kD = 0.14, kFill = 0.5, kW = 0.07, kd = 0.002;
constexpr double kBin = 1.25 * kd / kW;     // bin width in z/w
constexpr double kZ95 = 1.959963984540054;  // two-sided 95 % normal quantile
constexpr double kT95_4 = 2.776445105;      // Student t_{0.975, 4} (table)

fs::path Dir(const std::string& name) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / ("report_compare_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Five values per bin for bins k = -6..5, all at the bin centre: base_k + s_k * {-2,-1,0,1,2}.
struct BinnedData {
  std::vector<double> z, dz;         // m
  std::vector<double> base, spread;  // per bin, dz/d
  std::vector<int> k;
};
BinnedData FiveEach(double base_scale, double spread_scale) {
  BinnedData b;
  for (int k = -6; k <= 5; ++k) {
    const double x = (k + 0.5) * kBin;
    const double base = base_scale * (3.0 * x - 2.778 * x * x * x) + 0.01 * k;
    const double s = spread_scale * (1.0 + 0.1 * (k + 6));
    b.k.push_back(k);
    b.base.push_back(base);
    b.spread.push_back(s);
    for (int j = -2; j <= 2; ++j) {
      b.z.push_back(x * kW);
      b.dz.push_back((base + s * j) * kd);
    }
  }
  return b;
}

TEST(Compare, BinMeansErrorsAndDifferencesMatchAnIndependentComputation) {
  const fs::path dir = Dir("bins");
  const BinnedData e = FiveEach(1.0, 0.5), s = FiveEach(4.0, 0.2);
  WriteStore(dir / "EXP.h5", SphereMeta(FileKind::kExperiment, kD, kFill, kd, 10), {PassesTable(e.z, e.dz)});
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, kD, kFill, kd, 10), {PassesTable(s.z, s.dz)});
  const Comparison c = Compare(dir / "EXP.h5", dir / "SIM.h5");
  EXPECT_NEAR(c.bin_width_over_w, kBin, 1e-12);
  EXPECT_NEAR(c.agreement_quantile, kZ95, 1e-9);
  ASSERT_EQ(c.experiment.bins.size(), e.k.size());
  ASSERT_EQ(c.bins.size(), e.k.size());
  std::size_t agree = 0;
  for (std::size_t i = 0; i < e.k.size(); ++i) {
    // Values base + s*{-2..2}: mean = base, sample sd = s * sqrt(10/4), SE = sd / sqrt(5).
    const double se_e = e.spread[i] * std::sqrt(10.0 / 4.0) / std::sqrt(5.0);
    const double se_s = s.spread[i] * std::sqrt(10.0 / 4.0) / std::sqrt(5.0);
    const auto& be = c.experiment.bins[i];
    EXPECT_NEAR(be.lo, e.k[i] * kBin, 1e-12);
    EXPECT_NEAR(be.hi, (e.k[i] + 1) * kBin, 1e-12);
    EXPECT_EQ(be.n, 5u);
    EXPECT_NEAR(be.mean, e.base[i], 1e-9);
    EXPECT_NEAR(be.std_error, se_e, 1e-9);
    EXPECT_NEAR(be.ci_half, kT95_4 * se_e, 1e-8);
    const auto& b = c.bins[i];
    const double diff = s.base[i] - e.base[i];
    const double comb = std::sqrt(se_e * se_e + se_s * se_s);
    EXPECT_NEAR(b.difference, diff, 1e-9);
    EXPECT_NEAR(b.combined_se, comb, 1e-9);
    EXPECT_NEAR(b.score, std::abs(diff) / comb, 1e-6);
    EXPECT_EQ(b.agree, std::abs(diff) <= kZ95 * comb) << "bin " << e.k[i];
    agree += std::abs(diff) <= kZ95 * comb;
  }
  EXPECT_EQ(c.bins_agree, agree);
  EXPECT_GT(agree, 0u);  // the data are built so that both verdicts occur
  EXPECT_LT(agree, e.k.size());
  EXPECT_THAT(c.summary, HasSubstr(std::to_string(agree) + " of 12 bins agree"));
  EXPECT_TRUE(c.same_tumbler);
}

// Replicates at the bin centres around an exact cubic: the weighted cubic recovers it, has no
// lack of fit; a straight line on the same data is rejected with the F computed here by hand.
TEST(Compare, WeightedCubicRecoveredAndStraightLineRejectedByLackOfFit) {
  const fs::path dir = Dir("fit");
  const double c0 = 0.05, c1 = 3.0, c2 = -0.2, c3 = -2.778, eps = 0.05;
  std::vector<double> z, dz, x, y;
  for (int k = -20; k < 20; ++k) {
    const double xc = (k + 0.5) * kBin;
    const double p = c0 + c1 * xc + c2 * xc * xc + c3 * xc * xc * xc;
    for (double r : {-eps, eps, -2 * eps, 2 * eps}) {  // 4 replicates, mean exactly p
      x.push_back(xc);
      y.push_back(p + r);
      z.push_back(xc * kW);
      dz.push_back((p + r) * kd);
    }
  }
  WriteStore(dir / "EXP.h5", SphereMeta(FileKind::kExperiment, kD, kFill, kd, 10), {PassesTable(z, dz)});
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, kD, kFill, kd, 10), {PassesTable(z, dz)});
  {
    const Comparison c = Compare(dir / "EXP.h5", dir / "SIM.h5");
    const auto& f = c.experiment.fit;
    ASSERT_TRUE(f.ok) << f.note;
    ASSERT_EQ(f.coefficients.size(), 4u);
    EXPECT_NEAR(f.coefficients[0], c0, 1e-9);
    EXPECT_NEAR(f.coefficients[1], c1, 1e-9);
    EXPECT_NEAR(f.coefficients[2], c2, 1e-8);
    EXPECT_NEAR(f.coefficients[3], c3, 1e-8);
    EXPECT_TRUE(f.accepted);
    EXPECT_NEAR(f.f_statistic, 0.0, 1e-6);
    EXPECT_EQ(f.df_lack_of_fit, 40 - 4);
    EXPECT_EQ(f.df_pure_error, 160 - 40);
    // Every side of an identical pair agrees everywhere.
    EXPECT_EQ(c.bins_agree, c.bins.size());
    // Master curve of the cubic: maximum where c1 + 2 c2 x + 3 c3 x^2 = 0, x > 0.
    const double xm = (-2 * c2 - std::sqrt(4 * c2 * c2 - 12 * c3 * c1)) / (6 * c3);
    const double ym = c0 + c1 * xm + c2 * xm * xm + c3 * xm * xm * xm;
    ASSERT_TRUE(c.experiment.master.ok) << c.experiment.master.note;
    EXPECT_NEAR(c.experiment.master.z_max_over_w, xm, 1e-6);
    EXPECT_NEAR(c.experiment.master.dz_max_over_d, ym, 1e-9);
    ASSERT_FALSE(c.experiment.master.x.empty());
    EXPECT_NEAR(c.experiment.master.x.front(), 0.5 * kBin / xm, 1e-9);
  }
  {
    report::CompareOptions o;
    o.fit_degree = 1;
    const Comparison c = Compare(dir / "EXP.h5", dir / "SIM.h5", o);
    // Ordinary least squares line (equal counts per bin => equal sampling weights).
    const double n = static_cast<double>(x.size());
    const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
    const double my = std::accumulate(y.begin(), y.end(), 0.0) / n;
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      sxy += (x[i] - mx) * (y[i] - my);
      sxx += (x[i] - mx) * (x[i] - mx);
    }
    const double b1 = sxy / sxx, b0 = my - b1 * mx;
    double sse = 0, sspe = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double r = y[i] - (b0 + b1 * x[i]);
      sse += r * r;
    }
    for (std::size_t g = 0; g < 40; ++g) {  // groups of 4, mean = p
      double m = 0;
      for (int j = 0; j < 4; ++j) m += y[4 * g + j] / 4.0;
      for (int j = 0; j < 4; ++j) sspe += (y[4 * g + j] - m) * (y[4 * g + j] - m);
    }
    // The sampling weights are all N/n = 40; F is a ratio, the common weight cancels.
    const double f = ((sse - sspe) / (40 - 2)) / (sspe / (160 - 40));
    const auto& fit = c.experiment.fit;
    ASSERT_TRUE(fit.ok);
    EXPECT_NEAR(fit.coefficients[0], b0, 1e-9);
    EXPECT_NEAR(fit.coefficients[1], b1, 1e-9);
    EXPECT_NEAR(fit.f_statistic / f, 1.0, 1e-8);
    EXPECT_LT(fit.p_value, 1e-10);
    EXPECT_FALSE(fit.accepted);
  }
}

TEST(Compare, PolewardPeakWithABootstrapIntervalThatHoldsTheTruth) {
  // Folded passes from a parabola with its peak +0.3 d at z/w = 0.3 and -0.45 d at the pole (the
  // cones' shape), noise 0.5 d, 4000 passes uniform in z/w: the fitted extremum is the pole end,
  // the peak is interior, and its bootstrap interval holds the truth.
  const fs::path dir = Dir("peak");
  std::mt19937 gen(5);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_real_distribution<double> where(0.0, 1.0);
  std::vector<double> z, dz;
  for (int i = 0; i < 4000; ++i) {
    const double x = where(gen);
    z.push_back(x * kW);
    dz.push_back((0.3 - 1.5 * (x - 0.3) * (x - 0.3) + noise(gen)) * kd);
  }
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, kD, kFill, kd, 10), {PassesTable(z, dz)});
  report::CompareOptions o;
  o.fit_degree = 2;
  o.peak_replicas = 300;
  const report::SideAnalysis s = report::AnalyzeSide({dir / "SIM.h5"}, "simulation", o);
  const report::DriftPeak& p = s.peak;
  ASSERT_TRUE(p.found) << p.note;
  EXPECT_EQ(p.replicas, 300);
  EXPECT_GT(p.replicas_with_peak, 290);
  EXPECT_LE(p.z_lo, 0.3);
  EXPECT_GE(p.z_hi, 0.3);
  EXPECT_LE(p.dz_lo, 0.3);
  EXPECT_GE(p.dz_hi, 0.3);
  EXPECT_LT(p.z_hi - p.z_lo, 0.15);  // informative: the parabola's curvature pins it
  EXPECT_LT(p.dz_hi - p.dz_lo, 0.15);
  EXPECT_TRUE(p.z_lo < p.z_over_w && p.z_over_w < p.z_hi);
  EXPECT_LT(s.master.dz_max_over_d, 0.0);  // the fitted extremum: the pole end, as before
  // Without replicas: the peak, no interval; the same peak.
  o.peak_replicas = 0;
  const report::SideAnalysis s0 = report::AnalyzeSide({dir / "SIM.h5"}, "simulation", o);
  EXPECT_DOUBLE_EQ(s0.peak.z_over_w, p.z_over_w);
  EXPECT_TRUE(std::isnan(s0.peak.z_lo));
}

TEST(Compare, SurfaceSpeedOverTheReposeFramesWhenTheTableHasIt) {
  // surface_vx (m/s, < 0 downhill) beside the angle: the downhill speed's mean and standard error
  // over the frames the angle uses (after 0.25 T = 0.5 s at 30 rpm, a fitted angle, a finite
  // speed); a table without the column (photos) has no speed.
  const fs::path dir = Dir("speed");
  std::vector<double> t, a, vx;
  for (int k = 0; k <= 8; ++k) {
    t.push_back(0.25 * k);
    a.push_back(0.5);
    vx.push_back(k < 2 ? -1.0 : (k == 5 ? std::nan("") : -(0.04 + 0.002 * (k % 3))));
  }
  ObservationTable surface = FreeSurfaceTable(t, a);
  surface.AddReal("surface_vx", "m s-1", vx);
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, kD, kFill, kd, 30.0), {surface});
  WriteStore(dir / "PHOTO.h5", SphereMeta(FileKind::kExperiment, kD, kFill, kd, 30.0), {FreeSurfaceTable(t, a)});
  const report::SideAnalysis s = report::AnalyzeSide({dir / "SIM.h5"}, "simulation", {});
  ASSERT_TRUE(s.repose.has_value());
  EXPECT_EQ(s.repose->frames, 7u);
  // k = 2, 3, 4, 6, 7, 8: speeds 0.044, 0.040, 0.042, 0.040, 0.042, 0.044
  std::vector<double> v = {0.044, 0.040, 0.042, 0.040, 0.042, 0.044};
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  double ss = 0.0;
  for (double x : v) ss += (x - mean) * (x - mean);
  EXPECT_EQ(s.repose->speed_frames, 6u);
  EXPECT_NEAR(s.repose->speed_mean, mean, 1e-12);
  EXPECT_NEAR(s.repose->speed_se, std::sqrt(ss / 5.0 / 6.0), 1e-12);
  const report::SideAnalysis p = report::AnalyzeSide({dir / "PHOTO.h5"}, "experiment", {});
  ASSERT_TRUE(p.repose.has_value());
  EXPECT_EQ(p.repose->speed_frames, 0u);
}

TEST(Compare, BandAndResidenceDifferencesWithCombinedUncertainty) {
  const fs::path dir = Dir("band");
  const std::vector<double> tau_e = {0.53, 0.54, 0.535, 0.545, 0.525};
  const std::vector<double> tau_s = {0.56, 0.57, 0.565};
  WriteStore(dir / "EXP.h5", SphereMeta(FileKind::kExperiment, kD, kFill, kd, 10),
             {BandTable({0, 4, 10}, {-0.0305, -0.0386, -0.0300}, {0.001, 0.001, 0.002}),
              ResidenceTable(tau_e, {0.06, 0.07, 0.065, 0.066, 0.064})});
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, kD, kFill, kd, 10),
             {BandTable({0, 4, 25}, {-0.0305, -0.0416, -0.0235}, {0.001, 0.001, 0.001}),
              ResidenceTable(tau_s, {0.1, 0.1, 0.1})});
  const Comparison c = Compare(dir / "EXP.h5", dir / "SIM.h5");
  ASSERT_EQ(c.band.size(), 2u);  // rotations 0 and 4 on both sides
  EXPECT_EQ(c.band[1].rotations, 4.0);
  EXPECT_NEAR(c.band[1].difference, -0.0416 + 0.0386, 1e-12);
  EXPECT_NEAR(c.band[1].combined_err, std::sqrt(2.0) * 0.001, 1e-12);
  EXPECT_TRUE(c.band[0].agree);
  EXPECT_FALSE(c.band[1].agree);  // 3 mm apart, 1.4 mm combined: 2.1 sigma
  ASSERT_TRUE(c.experiment.residence && c.simulation.residence);
  auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
  auto sd = [&](const std::vector<double>& v) {
    const double m = mean(v);
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / (v.size() - 1));
  };
  EXPECT_NEAR(c.experiment.residence->tau_mean, mean(tau_e), 1e-12);
  EXPECT_NEAR(c.experiment.residence->tau_sd, sd(tau_e), 1e-12);
  EXPECT_EQ(c.experiment.residence->passes, 5u);
  ASSERT_TRUE(c.residence);
  EXPECT_NEAR(c.residence->tau_difference, mean(tau_s) - mean(tau_e), 1e-12);
  EXPECT_NEAR(c.residence->tau_combined_se, std::hypot(sd(tau_e) / std::sqrt(5.0), sd(tau_s) / std::sqrt(3.0)), 1e-12);
  EXPECT_FALSE(c.residence->tau_agree);
}

TEST(Compare, SeveralFilesMakeOneSideTablesConcatenated) {
  const fs::path dir = Dir("multi");
  // Experiment side: two videos' passes (one file each), a band file without tumbler keys.
  FileMeta no_keys;
  no_keys.kind = FileKind::kExperiment;
  WriteStore(dir / "video1.h5", SphereMeta(FileKind::kExperiment, kD, kFill, kd, 10),
             {PassesTable({-0.01, 0.0}, {0.001, 0.0})});
  WriteStore(dir / "video2.h5", SphereMeta(FileKind::kExperiment, kD, kFill, kd, 10),
             {PassesTable({0.01, 0.02, 0.03}, {-0.001, -0.002, -0.003})});
  WriteStore(dir / "band.h5", no_keys, {BandTable({0, 4}, {-0.0305, -0.0386}, {0.001, 0.001})});
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, kD, kFill, kd, 10),
             {BandTable({0, 4}, {-0.0305, -0.0386}, {0.001, 0.001})});
  const Comparison c = Compare(std::vector<fs::path>{dir / "band.h5", dir / "video1.h5", dir / "video2.h5"},
                               std::vector<fs::path>{dir / "SIM.h5"});
  EXPECT_EQ(c.experiment.paths.size(), 3u);
  ASSERT_TRUE(c.experiment.tumbler.known);  // from video1.h5, the first file with keys
  EXPECT_EQ(c.experiment.tumbler.tumbler.diameter, kD);
  ASSERT_EQ(c.experiment.z_over_w.size(), 5u);  // 2 + 3 passes, in file order
  EXPECT_NEAR(c.experiment.z_over_w[0], -0.01 / kW, 1e-12);
  EXPECT_NEAR(c.experiment.dz_over_d[4], -0.003 / kd, 1e-12);
  EXPECT_EQ(c.band.size(), 2u);
  EXPECT_TRUE(c.same_tumbler);

  // A file describing another tumbler is named; mismatched columns are an InputError naming it.
  WriteStore(dir / "other.h5", SphereMeta(FileKind::kExperiment, 0.10, kFill, kd, 10), {PassesTable({0.0}, {0.0})});
  const Comparison c2 =
      Compare(std::vector<fs::path>{dir / "video1.h5", dir / "other.h5"}, std::vector<fs::path>{dir / "SIM.h5"});
  std::string all;
  for (const auto& w : c2.warnings) all += w + "\n";
  EXPECT_THAT(all, HasSubstr("other.h5: describes another tumbler"));
  ObservationTable odd;
  odd.name = tables::kPasses;
  odd.AddReal("z", "m", {0.0});
  odd.AddReal("dz", "m", {0.0});
  WriteStore(dir / "odd.h5", SphereMeta(FileKind::kExperiment, kD, kFill, kd, 10), {odd});
  // (like any malformed table: the report says what is missing instead of failing)
  const Comparison c3 =
      Compare(std::vector<fs::path>{dir / "video1.h5", dir / "odd.h5"}, std::vector<fs::path>{dir / "SIM.h5"});
  EXPECT_TRUE(c3.experiment.z_over_w.empty());
  all.clear();
  for (const auto& m : c3.missing) all += m + "\n";
  EXPECT_THAT(all, HasSubstr("odd.h5: /observations/passes: 2 columns, but the side's first file has 6"));
}

TEST(Compare, TumblerFromMetaKeys) {
  FileMeta a = SphereMeta(FileKind::kExperiment, kD, kFill, kd, 10);
  const report::TumblerInfo ta = report::TumblerFromMeta(a);
  ASSERT_TRUE(ta.known);
  EXPECT_NEAR(ta.half_width, kW, 1e-9);
  EXPECT_NEAR(ta.level, 0.0, 1e-9);
  EXPECT_EQ(ta.particle_diameter, kd);

  FileMeta b;
  b.kind = FileKind::kSimulation;
  TumblerKeys keys;
  keys.tumbler.shape = TumblerShape::kSphere;
  keys.tumbler.diameter = 0.1;
  keys.fill = 0.3;
  keys.rpm = 30;
  keys.particle_diameter = 0.002;
  keys.band_z1 = -0.010;
  keys.band_z2 = -0.004;
  WriteTumblerKeys(keys, &b);
  ASSERT_TRUE(ReadTumblerKeys(b));
  EXPECT_EQ(ReadTumblerKeys(b)->band_z2, -0.004);  // 17 digits: exact round trip
  const report::TumblerInfo tb = report::TumblerFromMeta(b);
  ASSERT_TRUE(tb.known);
  // Closed form: a spherical cap of height R + h holds 30 % of the sphere; w = sqrt(R^2 - h^2).
  const double R = 0.05;
  double lo = -R, hi = R;
  for (int i = 0; i < 200; ++i) {
    const double h = 0.5 * (lo + hi), cap = R + h;
    const double v = M_PI * cap * cap * (3 * R - cap) / 3.0;
    (v < 0.3 * 4.0 / 3.0 * M_PI * R * R * R ? lo : hi) = h;
  }
  EXPECT_NEAR(tb.level, lo, 1e-9);
  EXPECT_NEAR(tb.half_width, std::sqrt(R * R - lo * lo), 1e-9);
  EXPECT_EQ(tb.rpm, 30.0);
  EXPECT_EQ(tb.band_z1, -0.010);
  EXPECT_EQ(tb.band_z2, -0.004);

  std::string why;
  EXPECT_FALSE(report::SameTumbler(ta, tb, 1e-3, &why));
  EXPECT_THAT(why, HasSubstr("diameter 14 cm vs 10 cm"));
  EXPECT_TRUE(report::SameTumbler(ta, ta, 1e-3, &why));

  FileMeta none;  // a scene text alone is not read: only the keys are
  none.source = "[tumbler]\nshape = \"sphere\"\ndiameter = 0.1\nfill = 0.3\n";
  EXPECT_FALSE(report::TumblerFromMeta(none).known);
  FileMeta bad = b;
  bad.extra["tumbler.diameter"] = "ten";
  EXPECT_FALSE(report::TumblerFromMeta(bad).known);
  EXPECT_THAT(report::TumblerFromMeta(bad).from, HasSubstr("tumbler.diameter"));
}

TEST(Compare, MissingTablesColumnsAndGeometryAreNamed) {
  const fs::path dir = Dir("missing");
  FileMeta bare;
  bare.kind = FileKind::kExperiment;
  ObservationTable empty = PassesTable({}, {});
  WriteStore(dir / "EXP.h5", bare, {empty});
  std::vector<double> z = {0.01, 0.02}, dz = {0.001, 0.002};
  ObservationTable no_dz;
  no_dz.name = tables::kPasses;
  no_dz.AddReal("z", "m", z);
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, kD, kFill, kd, 10), {no_dz});
  const Comparison c = Compare(dir / "EXP.h5", dir / "SIM.h5");
  auto has = [&](const std::string& s) {
    for (const auto& m : c.missing) {
      if (m.find(s) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("experiment: EXP.h5: /observations/passes: the table is empty"));
  EXPECT_TRUE(has("simulation: SIM.h5: /observations/passes/dz: no such dataset"));
  EXPECT_TRUE(has("EXP.h5: /observations/band: no such table"));
  EXPECT_TRUE(has("SIM.h5: /observations/residence: no such table"));
  EXPECT_TRUE(c.bins.empty());
  EXPECT_THAT(c.summary, HasSubstr("no bin compared"));
  // The experiment gave no geometry: it borrows the simulation's, with a warning.
  EXPECT_TRUE(c.experiment.tumbler.known);
  bool warned = false;
  for (const auto& w : c.warnings) warned = warned || w.find("using the other side's") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Compare, NoGeometryOnEitherSideIsMissingNotFatal) {
  const fs::path dir = Dir("nogeom");
  FileMeta e, s;
  e.kind = FileKind::kExperiment;
  s.kind = FileKind::kSimulation;
  WriteStore(dir / "EXP.h5", e, {PassesTable({0.01}, {0.001})});
  WriteStore(dir / "SIM.h5", s, {PassesTable({0.01}, {0.001})});
  const Comparison c = Compare(dir / "EXP.h5", dir / "SIM.h5");
  bool named = false;
  for (const auto& m : c.missing) named = named || m.find("no tumbler geometry") != std::string::npos;
  EXPECT_TRUE(named);
  EXPECT_TRUE(c.experiment.z_over_w.empty());
}

// The seed-spread null: replica - simulation gives the chance ratio, and the verdicts with the
// null widen the criterion by it. Every number below is worked out by hand.
TEST(Compare, SeedReplicaGivesTheChanceRatioAndTheVerdictsWithTheNull) {
  const fs::path dir = Dir("seed");
  const double u = 1e-4;  // every band centre's fit error, m
  auto meta = [](FileKind kind, const std::string& seed) {
    FileMeta m = SphereMeta(kind, kD, kFill, kd, 30.0);  // T = 2 s
    if (!seed.empty()) m.extra["seed"] = seed;
    return m;
  };
  const double deg = M_PI / 180.0;
  // Free surface: frames at 0, 0.25, ..., 2 s; the first (t < 0.25 T = 0.5 s) are spin-up.
  std::vector<double> t, a_sim, a_rep;
  for (int k = 0; k <= 8; ++k) {
    t.push_back(0.25 * k);
    a_sim.push_back((k < 2 ? 5.0 : 24.0 + (k % 2 ? 0.5 : -0.5)) * deg);
    a_rep.push_back((k < 2 ? 5.0 : 25.0 + (k % 2 ? 0.5 : -0.5)) * deg);
  }
  WriteStore(dir / "EXP.h5", meta(FileKind::kExperiment, ""),
             {BandTable({0, 1, 2}, {-0.0050, -0.0060, -0.0070}, {u, u, u})});
  WriteStore(dir / "SIM.h5", meta(FileKind::kSimulation, "11"),
             {BandTable({0, 1, 2}, {-0.0050, -0.0066, -0.0078}, {u, u, u}), FreeSurfaceTable(t, a_sim)});
  WriteStore(dir / "REP.h5", meta(FileKind::kSimulation, "12"),
             {BandTable({0, 1, 2}, {-0.0052, -0.0058, -0.0085}, {u, u, u}), FreeSurfaceTable(t, a_rep)});
  report::CompareOptions o;
  o.simulation_replicas = {dir / "REP.h5"};
  const Comparison c = Compare(dir / "EXP.h5", dir / "SIM.h5", o);
  ASSERT_EQ(c.replicas.size(), 1u);
  ASSERT_TRUE(c.spread.has_value());
  // Band: sim - exp = 0, -0.6, -0.8 mm with u_c = sqrt(2) 1e-4: |d|/u_c = 0, 4.24, 5.66, so
  // 1 of 3 agree by the errors. Replica - sim = -0.2, +0.8, -0.7 mm: (d/u_c)^2 = 2, 32, 24.5,
  // R = sqrt(58.5 / 3) = 4.416; with the null |d| <= 1.96 * 4.416 * 1.414e-4 = 1.22 mm: 3 of 3.
  const report::SpreadFamily* band = c.spread->Find("band");
  ASSERT_NE(band, nullptr);
  EXPECT_EQ(band->pairs, 3u);
  EXPECT_NEAR(band->chance_ratio, std::sqrt(58.5 / 3.0), 1e-9);
  EXPECT_NEAR(band->inflation, std::sqrt(58.5 / 3.0), 1e-9);
  EXPECT_EQ(band->compared, 3u);
  EXPECT_EQ(band->agree, 1u);
  EXPECT_EQ(band->agree_null, 3u);
  EXPECT_NEAR(band->rms_sim_sim, std::sqrt((0.04 + 0.64 + 0.49) / 3.0) * 1e-3, 1e-12);
  EXPECT_NEAR(band->rms_exp_sim, std::sqrt((0.0 + 0.36 + 0.64) / 3.0) * 1e-3, 1e-12);
  ASSERT_EQ(c.band.size(), 3u);
  EXPECT_FALSE(c.band[2].agree);
  EXPECT_TRUE(c.band[2].agree_null);
  // Repose: frames from t = 0.5 s on (7 of them) average 24 - 0.5/7 deg (sim) and 25 - 0.5/7
  // (replica): replica - sim = 1 deg; the experiment has no free surface.
  ASSERT_TRUE(c.simulation.repose.has_value());
  EXPECT_EQ(c.simulation.repose->frames, 7u);
  EXPECT_NEAR(c.simulation.repose->mean_deg, 24.0 - 0.5 / 7, 1e-9);
  const report::SpreadRow* repose = nullptr;
  for (const auto& r : c.spread->rows) repose = r.family == "repose" ? &r : repose;
  ASSERT_NE(repose, nullptr);
  EXPECT_NEAR(repose->sim_sim[0], 1.0, 1e-9);
  EXPECT_TRUE(std::isnan(repose->exp_sim));
  EXPECT_EQ(c.spread->Find("repose")->compared, 0u);
  EXPECT_THAT(c.summary, HasSubstr("3 of 3 within the seed spread"));

  // Control: a replica equal to the simulation (and with its seed) has R = 0, so the verdicts
  // with the null are the verdicts by the errors, and the report warns about the seed.
  WriteStore(dir / "SAME.h5", meta(FileKind::kSimulation, "11"),
             {BandTable({0, 1, 2}, {-0.0050, -0.0066, -0.0078}, {u, u, u})});
  o.simulation_replicas = {dir / "SAME.h5"};
  const Comparison same = Compare(dir / "EXP.h5", dir / "SIM.h5", o);
  const report::SpreadFamily* b0 = same.spread->Find("band");
  EXPECT_DOUBLE_EQ(b0->chance_ratio, 0.0);
  EXPECT_DOUBLE_EQ(b0->inflation, 1.0);
  EXPECT_EQ(b0->agree_null, 1u);
  bool warned = false;
  for (const auto& w : same.warnings) warned = warned || w.find("has the simulation's seed") != std::string::npos;
  EXPECT_TRUE(warned);

  // Without a replica nothing changes: agree_null = agree, no spread.
  const Comparison none = Compare(dir / "EXP.h5", dir / "SIM.h5");
  EXPECT_FALSE(none.spread.has_value());
  for (const auto& b : none.band) EXPECT_EQ(b.agree_null, b.agree);
}

TEST(Compare, UnreadableFileThrowsInputErrorNamingIt) {
  const fs::path dir = Dir("bad");
  std::ofstream(dir / "text.h5") << "plain text";
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, kD, kFill, kd, 10), {});
  try {
    Compare(dir / "text.h5", dir / "SIM.h5");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("text.h5"));
  }
  report::CompareOptions o;
  o.confidence = 1.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("confidence"));
}

}  // namespace
}  // namespace tumbler::testing
