// Statistics against independent truth: hand-checked bins and table t quantiles, exact
// polynomial recovery, closed-form straight-line covariance, the F-test (closed form for F(1,3)
// via Student t with 3 dof; reject a line on a cubic, accept the cubic), master curves.
#include "tumbler/core/stats.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"

namespace tumbler::core {
namespace {

TEST(StudentT, TableValues) {
  // Printed tables of Student's t: t_{0.975,4} = 2.776445, t_{0.975,1} = 12.706205,
  // t_{0.995,10} = 3.169273, t_{0.975,30} = 2.042272.
  EXPECT_NEAR(StudentTQuantile(0.95, 4), 2.776445, 1e-6);
  EXPECT_NEAR(StudentTQuantile(0.95, 1), 12.706205, 1e-6);
  EXPECT_NEAR(StudentTQuantile(0.99, 10), 3.169273, 1e-6);
  EXPECT_NEAR(StudentTQuantile(0.95, 30), 2.042272, 1e-6);
}

TEST(Bins, HandCheckedMeansAndIntervals) {
  // Bin [0,1): values 1..5; bin [2,3): 10, 12; bin [-1,0): 7 alone.
  const std::vector<double> z = {0.1, 0.2, 0.3, 0.4, 0.5, 2.2, 2.9, -0.5};
  const std::vector<double> v = {1, 2, 3, 4, 5, 10, 12, 7};
  BinOptions o;
  o.width = 1.0;
  const std::vector<Bin> bins = BinByPosition(z, v, o);
  ASSERT_EQ(bins.size(), 3u);
  EXPECT_EQ(bins[0].index, -1);
  EXPECT_EQ(bins[0].count, 1);
  EXPECT_DOUBLE_EQ(bins[0].mean, 7.0);
  EXPECT_TRUE(std::isinf(bins[0].ci_half_width));

  EXPECT_EQ(bins[1].index, 0);
  EXPECT_EQ(bins[1].count, 5);
  EXPECT_DOUBLE_EQ(bins[1].lower, 0.0);
  EXPECT_DOUBLE_EQ(bins[1].upper, 1.0);
  EXPECT_NEAR(bins[1].mean, 3.0, 1e-15);
  EXPECT_NEAR(bins[1].mean_position, 0.3, 1e-15);
  EXPECT_NEAR(bins[1].std_dev, std::sqrt(2.5), 1e-14);
  EXPECT_NEAR(bins[1].ci_half_width, 2.776445 * std::sqrt(2.5) / std::sqrt(5.0), 1e-6);

  EXPECT_EQ(bins[2].index, 2);
  EXPECT_EQ(bins[2].count, 2);
  EXPECT_NEAR(bins[2].mean, 11.0, 1e-14);
  EXPECT_NEAR(bins[2].std_error, 1.0, 1e-14);  // sd sqrt(2), n = 2
  EXPECT_NEAR(bins[2].ci_half_width, 12.706205, 1e-6);

  const std::vector<double> w = SamplingWeights(z, o);  // N = 8
  EXPECT_DOUBLE_EQ(w[0], 8.0 / 5.0);
  EXPECT_DOUBLE_EQ(w[5], 8.0 / 2.0);
  EXPECT_DOUBLE_EQ(w[7], 8.0);
}

TEST(Bins, OriginShiftsEdgesAndBadOptionsThrow) {
  BinOptions o;
  o.width = 0.0025;  // 1.25 d for d = 2 mm
  o.origin = -0.00125;
  EXPECT_EQ(BinIndex(0.0, o), 0);
  EXPECT_EQ(BinIndex(0.00126, o), 1);
  EXPECT_EQ(BinIndex(-0.0013, o), -1);
  const std::vector<double> z = {0.0}, v = {1.0};
  o.width = -1;
  EXPECT_THROW(BinByPosition(z, v, o), InputError);
  o.width = 1;
  o.confidence = 1.0;
  EXPECT_THROW(BinByPosition(z, v, o), InputError);
}

TEST(Polynomial, RecoveredExactlyFromNoiseFreeData) {
  const double b[4] = {1.0, -2.0, 0.5, 0.25};
  std::vector<double> x, y;
  for (int i = 0; i < 30; ++i) {
    const double xi = -3.0 + 8.0 * i / 29.0;
    x.push_back(xi);
    y.push_back(b[0] + b[1] * xi + b[2] * xi * xi + b[3] * xi * xi * xi);
  }
  const PolynomialFit f = FitPolynomial(x, y, 3);
  ASSERT_TRUE(f.full_rank);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(f.coefficients(k), b[k], 1e-12);
  EXPECT_LT(f.rss, 1e-20);
  EXPECT_NEAR(f.Derivative(2.0), b[1] + 2 * b[2] * 2 + 3 * b[3] * 4, 1e-12);
  const PolynomialFit f4 = FitPolynomial(x, y, 4);
  EXPECT_NEAR(f4.coefficients(4), 0.0, 1e-12);
  EXPECT_NEAR(f4.coefficients(3), b[3], 1e-12);
}

TEST(Polynomial, LargeOffsetStaysAccurateThanksToCentring) {
  // x = 1e6 + t: the power basis has condition number ~1e36 here; the centred QR does not care.
  const double c[4] = {3.0, 2.0, -1.0, 0.5};
  std::vector<double> x, y;
  for (int i = 0; i < 41; ++i) {
    const double t = 2.0 * i / 40.0;
    x.push_back(1e6 + t);
    y.push_back(c[0] + c[1] * t + c[2] * t * t + c[3] * t * t * t);
  }
  const PolynomialFit f = FitPolynomial(x, y, 3);
  const Eigen::VectorXd about = f.CoefficientsAbout(1e6);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(about(k), c[k], 1e-8) << k;
  for (int i = 0; i < 41; i += 5) EXPECT_NEAR(f.Evaluate(x[i]), y[i], 1e-9);
  EXPECT_NEAR(f.Derivative(1e6 + 1.0), c[1] + 2 * c[2] + 3 * c[3], 1e-8);
}

TEST(Polynomial, StraightLineCovarianceMatchesClosedForm) {
  std::mt19937 gen(4);
  std::normal_distribution<double> nd(0.0, 0.3);
  std::vector<double> x, y;
  for (int i = 0; i < 25; ++i) {
    x.push_back(0.5 * i);
    y.push_back(1.0 + 0.7 * x.back() + nd(gen));
  }
  const PolynomialFit f = FitPolynomial(x, y, 1);
  // Closed form: slope = Sxy/Sxx, Var(slope) = s^2/Sxx, Var(icpt) = s^2 (1/n + xbar^2/Sxx).
  const double n = x.size();
  double xb = 0, yb = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    xb += x[i] / n;
    yb += y[i] / n;
  }
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - xb) * (x[i] - xb);
    sxy += (x[i] - xb) * (y[i] - yb);
  }
  const double slope = sxy / sxx, icpt = yb - slope * xb;
  double sse = 0;
  for (size_t i = 0; i < x.size(); ++i) sse += std::pow(y[i] - icpt - slope * x[i], 2);
  const double s2 = sse / (n - 2);
  EXPECT_NEAR(f.coefficients(1), slope, 1e-12);
  EXPECT_NEAR(f.coefficients(0), icpt, 1e-12);
  EXPECT_NEAR(f.rss, sse, 1e-12);
  EXPECT_NEAR(f.covariance(1, 1), s2 / sxx, 1e-12);
  EXPECT_NEAR(f.covariance(0, 0), s2 * (1 / n + xb * xb / sxx), 1e-12);
  EXPECT_NEAR(f.covariance(0, 1), -s2 * xb / sxx, 1e-12);
}

TEST(Polynomial, WeightsActAsReplication) {
  std::vector<double> x = {0, 1, 2, 3, 4, 5}, y = {1, 0, 2, 5, 4, 8}, w = {1, 3, 1, 2, 1, 1};
  std::vector<double> xr, yr;
  for (size_t i = 0; i < x.size(); ++i)
    for (int k = 0; k < w[i]; ++k) {
      xr.push_back(x[i]);
      yr.push_back(y[i]);
    }
  const PolynomialFit a = FitPolynomial(x, y, 2, w), b = FitPolynomial(xr, yr, 2);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.coefficients(k), b.coefficients(k), 1e-12);
  EXPECT_NEAR(a.rss, b.rss, 1e-12);
  EXPECT_THROW(FitPolynomial(std::vector<double>{1, 1, 1}, std::vector<double>{1, 2, 3}, 1), InputError);
  EXPECT_THROW(FitPolynomial(x, y, 5), InputError);
}

TEST(FisherF, TableValues) {
  // F tables: F_{0.99}(8, 40) = 2.99, F_{0.95}(2, 10) = 4.10, F_{0.99}(3, 20) = 4.94.
  EXPECT_NEAR(FisherFUpperTail(2.99, 8, 40), 0.01, 0.0003);
  EXPECT_NEAR(FisherFUpperTail(4.10, 2, 10), 0.05, 0.0003);
  EXPECT_NEAR(FisherFUpperTail(4.94, 3, 20), 0.01, 0.0002);
  // F(2, d2) has the closed form P(F >= f) = (1 + 2 f / d2)^(-d2/2).
  EXPECT_NEAR(FisherFUpperTail(3.3, 2, 7), std::pow(1 + 2 * 3.3 / 7, -3.5), 1e-12);
}

TEST(LackOfFit, HandComputedSmallSet) {
  // x = 0,0,1,1,2,2; y = 0,2,5,7,0,2. The line fit is flat at 8/3 (by symmetry),
  // SSE = 118/3, SSPE = 6 (each replicate 1 from its group mean), SSLF = 100/3,
  // df_LF = 3 - 2 = 1, df_PE = 6 - 3 = 3, F = (100/3) / 2 = 50/3.
  const std::vector<double> x = {0, 0, 1, 1, 2, 2}, y = {0, 2, 5, 7, 0, 2};
  const std::vector<long> g = {0, 0, 1, 1, 2, 2};
  const PolynomialFit f = FitPolynomial(x, y, 1);
  EXPECT_NEAR(f.coefficients(1), 0.0, 1e-14);
  const LackOfFitTest t = TestLackOfFit(f, x, y, {}, g, 0.01);
  ASSERT_TRUE(t.valid) << t.message;
  EXPECT_NEAR(t.sse, 118.0 / 3.0, 1e-12);
  EXPECT_NEAR(t.ss_pure_error, 6.0, 1e-12);
  EXPECT_EQ(t.df_lack_of_fit, 1);
  EXPECT_EQ(t.df_pure_error, 3);
  EXPECT_NEAR(t.f_statistic, 50.0 / 3.0, 1e-12);
  // F(1,3) = T^2 with T ~ t_3, whose CDF is closed form: P(|T| >= s) = 1 - (2/pi)(th + sin th
  // cos th), th = atan(s / sqrt 3).
  const double s = std::sqrt(50.0 / 3.0), th = std::atan(s / std::sqrt(3.0));
  const double p = 1.0 - (2.0 / std::numbers::pi) * (th + std::sin(th) * std::cos(th));
  EXPECT_NEAR(t.p_value, p, 1e-10);
  EXPECT_TRUE(t.fit_accepted);  // p ~ 0.027 > 0.01
  const LackOfFitTest t5 = TestLackOfFit(f, x, y, {}, g, 0.05);
  EXPECT_FALSE(t5.fit_accepted);  // ... but < 0.05
}

TEST(LackOfFit, RejectsALineOnACubicAndAcceptsTheCubic) {
  std::mt19937 gen(2026);
  std::normal_distribution<double> nd(0.0, 0.5);
  std::vector<double> x, y;
  std::vector<long> g;
  BinOptions bins;
  bins.width = 1.0;
  bins.origin = -0.5;
  for (int level = 0; level < 10; ++level)
    for (int rep = 0; rep < 5; ++rep) {
      const double xi = level + 0.05 * (rep - 2);  // repeated x within a bin
      x.push_back(xi);
      const double u = xi - 4.5;
      y.push_back(0.5 * u - 0.1 * u * u * u + nd(gen));
      g.push_back(BinIndex(xi, bins));
    }
  const std::vector<double> w = SamplingWeights(x, bins);
  const PolynomialFit line = FitPolynomial(x, y, 1, w);
  const LackOfFitTest tl = TestLackOfFit(line, x, y, w, g, 0.01);
  ASSERT_TRUE(tl.valid) << tl.message;
  EXPECT_EQ(tl.groups, 10);
  EXPECT_EQ(tl.df_lack_of_fit, 8);
  EXPECT_EQ(tl.df_pure_error, 40);
  EXPECT_LT(tl.p_value, 1e-6);
  EXPECT_FALSE(tl.fit_accepted) << tl.BriefReport();
  const PolynomialFit cubic = FitPolynomial(x, y, 3, w);
  const LackOfFitTest tc = TestLackOfFit(cubic, x, y, w, g, 0.01);
  ASSERT_TRUE(tc.valid);
  EXPECT_EQ(tc.df_lack_of_fit, 6);
  EXPECT_TRUE(tc.fit_accepted) << tc.BriefReport();
}

TEST(LackOfFit, NotTestableIsFlagged) {
  const std::vector<double> x = {0, 1, 2, 3}, y = {0, 1, 4, 9};
  const std::vector<long> g = {0, 1, 2, 3};  // no replicates
  const PolynomialFit f = FitPolynomial(x, y, 1);
  const LackOfFitTest t = TestLackOfFit(f, x, y, {}, g);
  EXPECT_FALSE(t.valid);
  EXPECT_FALSE(t.fit_accepted);
  EXPECT_FALSE(t.message.empty());
}

TEST(MasterCurve, MaximumOfTheFittedCurve) {
  // dz = 3 z - z^3 on [0, 2] has its maximum 2 at z = 1.
  std::vector<double> z, dz;
  for (int i = 0; i <= 20; ++i) {
    z.push_back(0.1 * i);
    dz.push_back(3 * z.back() - std::pow(z.back(), 3));
  }
  const PolynomialFit f = FitPolynomial(z, dz, 3);
  const MasterCurve m = NormaliseByMaximum(f, 0.0, 2.0, z, dz);
  ASSERT_TRUE(m.valid) << m.message;
  EXPECT_FALSE(m.at_boundary);
  EXPECT_NEAR(m.z_max, 1.0, 1e-7);
  EXPECT_NEAR(m.dz_max, 2.0, 1e-12);
  EXPECT_NEAR(m.z_normalised[15], 1.5, 1e-7);
  EXPECT_NEAR(m.dz_normalised[10], 1.0, 1e-12);
  // A rising line has its maximum at the end of the range: flagged.
  const PolynomialFit l = FitPolynomial(z, z, 1);
  const MasterCurve ml = NormaliseByMaximum(l, 0.0, 2.0, z, z);
  EXPECT_TRUE(ml.at_boundary);
  EXPECT_NEAR(ml.z_max, 2.0, 1e-12);
  EXPECT_FALSE(ml.by_minimum);
  // A curve below zero (drift the other way): dz = -(3 z - z^3) has its minimum -2 at z = 1;
  // normalising by it keeps the master curve's shape (+1 at z/z_max = 1).
  // (on [0, 1.5], where it stays below zero).
  std::vector<double> zn, neg;
  for (int i = 0; i <= 15; ++i) {
    zn.push_back(0.1 * i);
    neg.push_back(-(3 * zn.back() - std::pow(zn.back(), 3)));
  }
  const MasterCurve mn = NormaliseByMaximum(FitPolynomial(zn, neg, 3), 0.0, 1.5, zn, neg);
  ASSERT_TRUE(mn.valid) << mn.message;
  EXPECT_TRUE(mn.by_minimum);
  EXPECT_FALSE(mn.at_boundary);
  EXPECT_NEAR(mn.z_max, 1.0, 1e-7);
  EXPECT_NEAR(mn.dz_max, -2.0, 1e-12);
  EXPECT_NEAR(mn.dz_normalised[10], 1.0, 1e-12);
  // The paper's shape: a maximum (1.2 at z ~ 0.8) and a weaker reversal near the end of the
  // range (-0.7 at z = 2): the maximum is used.
  std::vector<double> paper;
  for (double zi : z) paper.push_back(1.2 * std::sin(1.9 * zi));
  const PolynomialFit pf = FitPolynomial(z, paper, 3);
  const MasterCurve mp = NormaliseByMaximum(pf, 0.0, 2.0, z, paper);
  EXPECT_FALSE(mp.by_minimum);
  EXPECT_GT(mp.dz_max, 1.0);
}

TEST(MasterCurve, InteriorMaximumIsThePeakNotTheLargerNegativeEnd) {
  // The cones' shape (Fig. 10): up to +0.25 at z = 0.3, down to -0.5 at z = 1. The largest
  // excursion is the negative end (NormaliseByMaximum normalises by it); the peak is interior.
  const double k = 0.75 / 0.49;
  std::vector<double> z, dz;
  for (int i = 0; i <= 20; ++i) {
    z.push_back(0.05 * i);
    dz.push_back(0.25 - k * std::pow(z.back() - 0.3, 2));
  }
  const PolynomialFit f = FitPolynomial(z, dz, 2);
  EXPECT_TRUE(NormaliseByMaximum(f, 0.0, 1.0, z, dz).by_minimum);
  const InteriorPeak p = InteriorMaximum(f, 0.0, 1.0);
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.z, 0.3, 1e-7);
  EXPECT_NEAR(p.value, 0.25, 1e-12);
  // A rising line and a curve with only an interior minimum have no peak.
  EXPECT_FALSE(InteriorMaximum(FitPolynomial(z, z, 1), 0.0, 1.0).found);
  std::vector<double> bowl;
  for (double zi : z) bowl.push_back(std::pow(zi - 0.5, 2));
  EXPECT_FALSE(InteriorMaximum(FitPolynomial(z, bowl, 2), 0.0, 1.0).found);
  // Two local maxima (a quartic): the higher one.
  std::vector<double> twin;
  for (double zi : z) twin.push_back(-std::pow(zi - 0.2, 2) * std::pow(zi - 0.8, 2) + 0.01 * zi);
  const InteriorPeak t = InteriorMaximum(FitPolynomial(z, twin, 4), -0.2, 1.2);
  ASSERT_TRUE(t.found);
  EXPECT_NEAR(t.z, 0.8, 0.02);
  EXPECT_THROW(InteriorMaximum(f, 1.0, 0.0), InputError);
}

TEST(DriftAnalysis, PaperRecipeOnASyntheticCubicDrift) {
  // dz(z) = 1.2 d * g(z/w) with g(s) = (3 sqrt(3)/2) s (1 - s^2), whose maximum 1 is at
  // s = 1/sqrt(3); 6000 samples spread over the axis as in the paper's simulation, noise 1 d.
  // Expected precision (from the fit's covariance): z_max/w ~ 0.006, dz_max/peak ~ 0.02.
  const double d = 0.002, w = 0.06, peak = 1.2 * d;
  const double k = peak * 3.0 * std::sqrt(3.0) / 2.0;
  std::mt19937 gen(77);
  std::normal_distribution<double> nd(0.0, d);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  std::vector<double> z, dz;
  for (int i = 0; i < 6000; ++i) {
    const double s = ud(gen);
    z.push_back(s * w);
    dz.push_back(k * s * (1 - s * s) + nd(gen));
  }
  DriftAnalysisOptions o;
  o.bins.width = 1.25 * d;
  const DriftAnalysis a = AnalyzeDrift(z, dz, o);
  EXPECT_EQ(a.bins.size(), 24u);
  int total = 0;
  for (const Bin& b : a.bins) total += b.count;
  EXPECT_EQ(total, 6000);
  ASSERT_TRUE(a.fit_ok) << a.fit_message;
  ASSERT_TRUE(a.lack_of_fit.valid) << a.lack_of_fit.message;
  EXPECT_TRUE(a.lack_of_fit.fit_accepted) << a.BriefReport();
  const auto [lo, hi] = std::minmax_element(z.begin(), z.end());
  const MasterCurve master = NormaliseByMaximum(a.fit, *lo, *hi, z, dz);
  ASSERT_TRUE(master.valid);
  EXPECT_NEAR(master.z_max / w, 1.0 / std::sqrt(3.0), 0.03);
  EXPECT_NEAR(master.dz_max / peak, 1.0, 0.08);
  // A straight line through the same data is rejected.
  o.degree = 1;
  EXPECT_FALSE(AnalyzeDrift(z, dz, o).lack_of_fit.fit_accepted);
}

TEST(DriftAnalysis, TooFewPositionsKeepTheBinsAndSayWhyThereIsNoFit) {
  // Three passes at two positions cannot carry a cubic: the bins stay, the fit says why not.
  const std::vector<double> z{0.1, 0.1, 0.3}, dz{1.0, 2.0, 3.0};
  DriftAnalysisOptions o;
  o.bins.width = 0.1;
  const DriftAnalysis a = AnalyzeDrift(z, dz, o);
  EXPECT_EQ(a.bins.size(), 2u);
  EXPECT_FALSE(a.fit_ok);
  EXPECT_FALSE(a.fit_message.empty());
  EXPECT_TRUE(a.weights.empty());
  EXPECT_NE(a.BriefReport().find("no fit"), std::string::npos) << a.BriefReport();
  const DriftAnalysis none = AnalyzeDrift({}, {}, o);
  EXPECT_TRUE(none.bins.empty());
  EXPECT_FALSE(none.fit_ok);
  o.degree = 7;
  EXPECT_THROW(AnalyzeDrift(z, dz, o), InputError);
}

}  // namespace
}  // namespace tumbler::core
