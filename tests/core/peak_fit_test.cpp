// Peak fitter: NIST StRD Gauss1/Gauss2 (certified values parsed from the .dat files), synthetic
// truths, derivative check, and the hard cases (finite results or a flagged failure).
#include "tumbler/core/peak_fit.h"

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"

namespace tumbler::core {
namespace {

struct NistSet {
  std::vector<double> x, y;
  double start1[8], start2[8], cert[8], sd[8];
  double rss = 0;
};

// Parses a NIST StRD nonlinear regression file: "bK = start1 start2 certified sd" lines,
// "Residual Sum of Squares:" and the data block after "Data:   y   x" (columns y then x).
NistSet ReadNist(const std::string& name) {
  NistSet s;
  std::ifstream f(std::string(TUMBLER_SOURCE_DIR) + "/tests/data/nist/" + name);
  EXPECT_TRUE(f.good()) << name;
  std::string line;
  bool data = false;
  int got = 0;
  while (std::getline(f, line)) {
    if (data) {
      std::istringstream ss(line);
      double yv, xv;
      if (ss >> yv >> xv) {
        s.y.push_back(yv);
        s.x.push_back(xv);
      }
      continue;
    }
    if (line.find("Data:") != std::string::npos && line.find(" y") != std::string::npos &&
        line.find(" x") != std::string::npos) {
      data = true;
      continue;
    }
    int k;
    char eq;
    std::istringstream ss(line);
    std::string b;
    if (ss >> b && b.size() == 2 && b[0] == 'b' && (k = b[1] - '1') >= 0 && k < 8) {
      if (ss >> eq && eq == '=' && ss >> s.start1[k] >> s.start2[k] >> s.cert[k] >> s.sd[k]) ++got;
    }
    const std::string key = "Residual Sum of Squares:";
    if (line.find(key) != std::string::npos) s.rss = std::stod(line.substr(line.find(key) + key.size()));
  }
  EXPECT_EQ(got, 8);
  EXPECT_EQ(s.x.size(), 250u);
  return s;
}

// NIST b-vector -> our packed order (scale, rate, A1, mu1, sigma1, A2, mu2, sigma2).
std::vector<double> ToOurs(const double* b) {
  const double r2 = std::sqrt(2.0);
  return {b[0], b[1], b[2], b[3], b[4] / r2, b[5], b[6], b[7] / r2};
}

void ExpectCertified(const NistSet& s, const PeakFitResult& r, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(r.converged) << r.BriefReport();
  ASSERT_TRUE(r.covariance_ok) << r.covariance_message;
  const std::vector<double> cert = ToOurs(s.cert), sd = ToOurs(s.sd);
  ASSERT_EQ(r.parameters.size(), 8u);
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(r.parameters[i], cert[i], 1e-6 * std::abs(cert[i])) << "parameter " << i;
    EXPECT_NEAR(std::sqrt(r.covariance(i, i)), sd[i], 0.01 * sd[i]) << "std dev " << i;
  }
  EXPECT_NEAR(r.rss, s.rss, 1e-6 * s.rss);
  // The structured view agrees with the packed one.
  EXPECT_DOUBLE_EQ(r.baseline[0], r.parameters[0]);
  EXPECT_DOUBLE_EQ(r.peaks[1].sigma, r.parameters[7]);
  EXPECT_NEAR(r.peak_errs[0].center, sd[3], 0.01 * sd[3]);
}

PeakFitOptions NistOptions() {
  PeakFitOptions o;
  o.num_peaks = 2;
  o.baseline = Baseline::kExponential;
  return o;
}

class NistTest : public ::testing::TestWithParam<const char*> {};

TEST_P(NistTest, CertifiedFromAutomaticStart) {
  const NistSet s = ReadNist(GetParam());
  ExpectCertified(s, FitPeaks(s.x, s.y, NistOptions()), "automatic start");
}

TEST_P(NistTest, CertifiedFromStart1AndStart2) {
  const NistSet s = ReadNist(GetParam());
  for (const double* st : {s.start1, s.start2}) {
    PeakFitOptions o = NistOptions();
    o.start = ToOurs(st);
    const PeakFitResult r = FitPeaks(s.x, s.y, o);
    ExpectCertified(s, r, st == s.start1 ? "start 1" : "start 2");
  }
}

TEST_P(NistTest, AutomaticDerivativesGiveTheSameAnswer) {
  const NistSet s = ReadNist(GetParam());
  PeakFitOptions o = NistOptions();
  o.derivatives = Derivatives::kAutomatic;
  o.start = ToOurs(s.start1);
  ExpectCertified(s, FitPeaks(s.x, s.y, o), "autodiff, start 1");
}

INSTANTIATE_TEST_SUITE_P(Gauss, NistTest, ::testing::Values("Gauss1.dat", "Gauss2.dat"));

TEST(PeakFit, AnalyticJacobianMatchesAutomatic) {
  std::vector<double> xs;
  for (int i = -20; i <= 20; ++i) xs.push_back(0.37 * i);
  const std::vector<double> two = {1.3, -0.4, 2.0, 0.5, 0.8, -1.5, 1.7, 0.3};
  EXPECT_LT(MaxJacobianMismatch(Baseline::kExponential, 2, two, xs), 1e-12);
  EXPECT_LT(MaxJacobianMismatch(Baseline::kLinear, 2, two, xs), 1e-12);
  const std::vector<double> one = {0.7, 2.0, -1.0, 0.9};
  EXPECT_LT(MaxJacobianMismatch(Baseline::kConstant, 1, one, xs), 1e-12);
  const std::vector<double> none = {-3.0, 0.2, 1.1};
  EXPECT_LT(MaxJacobianMismatch(Baseline::kNone, 1, none, xs), 1e-12);
}

// A band profile: Gaussian on a linear baseline with noise.
struct Synthetic {
  std::vector<double> x, y;
};
Synthetic Band(double c0, double c1, double a, double mu, double sigma, double noise, unsigned seed, int n = 200,
               double x0 = 0.0, double dx = 1.0) {
  Synthetic s;
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const double x = x0 + dx * i, u = (x - mu) / sigma;
    s.x.push_back(x);
    s.y.push_back(c0 + c1 * (x - x0) + a * std::exp(-0.5 * u * u) + noise * nd(gen));
  }
  return s;
}

TEST(PeakFit, NoiseFreeBandIsRecoveredExactly) {
  const Synthetic s = Band(5.0, 0.02, 40.0, 83.3, 9.5, 0.0, 1);
  PeakFitOptions o;
  o.baseline = Baseline::kLinear;
  const PeakFitResult r = FitPeaks(s.x, s.y, o);
  ASSERT_TRUE(r.converged) << r.BriefReport();
  EXPECT_NEAR(r.baseline[0], 5.0, 1e-7);
  EXPECT_NEAR(r.baseline[1], 0.02, 1e-9);
  EXPECT_NEAR(r.peaks[0].amplitude, 40.0, 1e-7);
  EXPECT_NEAR(r.peaks[0].center, 83.3, 1e-8);
  EXPECT_NEAR(r.peaks[0].sigma, 9.5, 1e-8);
  EXPECT_LT(r.rss, 1e-12);
}

TEST(PeakFit, NoisyBandWithinErrorsAndErrorsMatchScatter) {
  // Over several seeds the truth lies within ~3 standard errors, and the standard error of the
  // center matches the scatter of the fitted centers.
  std::vector<double> centers;
  double mean_err = 0;
  const int seeds = 12;
  for (int seed = 1; seed <= seeds; ++seed) {
    const Synthetic s = Band(5.0, 0.02, 40.0, 83.3, 9.5, 2.0, seed);
    PeakFitOptions o;
    o.baseline = Baseline::kLinear;
    const PeakFitResult r = FitPeaks(s.x, s.y, o);
    ASSERT_TRUE(r.converged && r.covariance_ok) << r.BriefReport();
    EXPECT_LT(std::abs(r.peaks[0].center - 83.3), 4 * r.peak_errs[0].center);
    EXPECT_LT(std::abs(r.peaks[0].sigma - 9.5), 4 * r.peak_errs[0].sigma);
    EXPECT_LT(std::abs(r.peaks[0].amplitude - 40.0), 4 * r.peak_errs[0].amplitude);
    centers.push_back(r.peaks[0].center);
    mean_err += r.peak_errs[0].center / seeds;
  }
  double m = 0, v = 0;
  for (double c : centers) m += c / seeds;
  for (double c : centers) v += (c - m) * (c - m) / (seeds - 1);
  EXPECT_NEAR(std::sqrt(v), mean_err, 0.5 * mean_err);
}

TEST(PeakFit, RobustLossResistsOutliers) {
  Synthetic s = Band(5.0, 0.0, 40.0, 100.0, 8.0, 1.0, 7);
  for (int i : {20, 60, 95, 130, 170}) s.y[i] += 60.0;  // gross outliers
  PeakFitOptions o;
  o.baseline = Baseline::kConstant;
  const PeakFitResult plain = FitPeaks(s.x, s.y, o);
  o.loss = RobustLoss::kCauchy;
  const PeakFitResult robust = FitPeaks(s.x, s.y, o);
  ASSERT_TRUE(robust.converged) << robust.BriefReport();
  EXPECT_NEAR(robust.peaks[0].center, 100.0, 0.3);
  EXPECT_NEAR(robust.peaks[0].sigma, 8.0, 0.3);
  EXPECT_NEAR(robust.peaks[0].amplitude, 40.0, 1.5);
  EXPECT_LT(std::abs(robust.peaks[0].amplitude - 40.0), std::abs(plain.peaks[0].amplitude - 40.0));
  o.loss = RobustLoss::kHuber;
  const PeakFitResult huber = FitPeaks(s.x, s.y, o);
  EXPECT_NEAR(huber.peaks[0].center, 100.0, 0.3);
}

TEST(PeakFit, WeightsActAsReplication) {
  // Weight 2 on a point = that point given twice.
  const Synthetic s = Band(1.0, 0.0, 10.0, 30.0, 5.0, 0.5, 3, 60);
  std::vector<double> w(s.x.size(), 1.0);
  std::vector<double> x2 = s.x, y2 = s.y;
  for (size_t i = 0; i < s.x.size(); i += 3) {
    w[i] = 2.0;
    x2.push_back(s.x[i]);
    y2.push_back(s.y[i]);
  }
  PeakFitOptions o;
  const PeakFitResult a = FitPeaks(s.x, s.y, o, w), b = FitPeaks(x2, y2, o);
  ASSERT_TRUE(a.converged && b.converged);
  for (size_t i = 0; i < a.parameters.size(); ++i)
    EXPECT_NEAR(a.parameters[i], b.parameters[i], 1e-7 * (1 + std::abs(b.parameters[i])));
  EXPECT_NEAR(a.rss, b.rss, 1e-9 * b.rss);
}

TEST(PeakFit, NegativePeakAndUnsortedInput) {
  Synthetic s = Band(100.0, 0.0, -30.0, 55.0, 6.0, 0.5, 11, 120);
  std::reverse(s.x.begin(), s.x.end());
  std::reverse(s.y.begin(), s.y.end());
  PeakFitOptions o;
  const PeakFitResult r = FitPeaks(s.x, s.y, o);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.peaks[0].center, 55.0, 0.2);
  EXPECT_NEAR(r.peaks[0].amplitude, -30.0, 1.0);
}

TEST(PeakFit, UserStartIsUsed) {
  const Synthetic s = Band(0.0, 0.0, 1.0, 10.0, 2.0, 0.0, 1, 40);
  PeakFitOptions o;
  o.baseline = Baseline::kNone;
  o.start = {0.8, 11.0, 3.0};
  const PeakFitResult r = FitPeaks(s.x, s.y, o);
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.start_used, o.start);
  EXPECT_NEAR(r.peaks[0].center, 10.0, 1e-9);
}

TEST(PeakFit, MultiStartEscapesABadUserStart) {
  // Two separated peaks; the user start puts both on the left one. The first solve lands on a
  // poor minimum; an extra start must find the right one.
  std::mt19937 gen(5);
  std::normal_distribution<double> nd(0.0, 0.5);
  std::vector<double> x, y;
  for (int i = 0; i < 200; ++i) {
    const double u1 = (i - 50.0) / 6.0, u2 = (i - 140.0) / 9.0;
    x.push_back(i);
    y.push_back(2.0 + 30.0 * std::exp(-0.5 * u1 * u1) + 20.0 * std::exp(-0.5 * u2 * u2) + nd(gen));
  }
  PeakFitOptions o;
  o.num_peaks = 2;
  o.start = {2.0, 15.0, 48.0, 5.0, 15.0, 52.0, 5.0};
  o.max_extra_starts = 0;
  const PeakFitResult single = FitPeaks(x, y, o);
  o.max_extra_starts = 6;
  const PeakFitResult multi = FitPeaks(x, y, o);
  ASSERT_TRUE(multi.converged) << multi.BriefReport();
  EXPECT_GT(multi.starts_tried, 1);
  EXPECT_LT(multi.rss, single.rss);
  EXPECT_NEAR(multi.peaks[0].center, 50.0, 0.2);
  EXPECT_NEAR(multi.peaks[1].center, 140.0, 0.3);
  EXPECT_NEAR(multi.peaks[1].amplitude, 20.0, 0.5);
}

// ---- hard cases: finite results, or a flagged failure; never NaN, never a crash ----------

void ExpectFinite(const PeakFitResult& r) {
  EXPECT_TRUE(std::isfinite(r.rss));
  for (double v : r.parameters) EXPECT_TRUE(std::isfinite(v)) << r.BriefReport();
  for (const auto& e : r.peak_errs) {
    EXPECT_FALSE(std::isnan(e.amplitude) || std::isnan(e.center) || std::isnan(e.sigma));
    if (r.covariance_ok) {
      EXPECT_TRUE(std::isfinite(e.center));
    }
  }
  EXPECT_FALSE(r.covariance.hasNaN());
  EXPECT_FALSE(r.message.empty());
}

TEST(PeakFitHard, FlatData) {
  std::vector<double> x, y;
  for (int i = 0; i < 50; ++i) {
    x.push_back(i);
    y.push_back(3.0);
  }
  PeakFitOptions o;
  const PeakFitResult r = FitPeaks(x, y, o);
  ExpectFinite(r);
  EXPECT_NEAR(r.Evaluate(10.0), 3.0, 1e-6);
  EXPECT_FALSE(r.covariance_ok);  // the peak is not determined: flagged
  EXPECT_FALSE(r.covariance_message.empty());
}

// No peak in the data (amplitude 0, noise 0.1): finite, and the fit must not claim one. Either
// the amplitude is undetermined (covariance flagged) or it is within 3 of its standard errors
// of zero; the baseline is the data's level, and the residual variance the noise's (0.01).
TEST(PeakFitHard, FlatNoisyData) {
  const Synthetic s = Band(3.0, 0.0, 0.0, 25.0, 3.0, 0.1, 5, 50);
  const PeakFitResult r = FitPeaks(s.x, s.y, PeakFitOptions{});
  ExpectFinite(r);
  ASSERT_EQ(r.peaks.size(), 1u);
  if (r.covariance_ok) {
    EXPECT_LT(std::abs(r.peaks[0].amplitude), 3.0 * r.peak_errs[0].amplitude + 1e-12)
        << "a peak claimed in flat data: A = " << r.peaks[0].amplitude << " +- " << r.peak_errs[0].amplitude;
  } else {
    EXPECT_FALSE(r.covariance_message.empty());
  }
  EXPECT_NEAR(r.Evaluate(0.0), 3.0, 0.1);
  EXPECT_NEAR(r.Evaluate(49.0), 3.0, 0.1);
  EXPECT_GT(r.residual_variance, 0.5 * 0.01);
  EXPECT_LT(r.residual_variance, 2.0 * 0.01);
}

TEST(PeakFitHard, PeakNarrowerThanSamplingStep) {
  const Synthetic s = Band(1.0, 0.0, 10.0, 20.3, 0.2, 0.0, 1, 40);
  const PeakFitResult r = FitPeaks(s.x, s.y, PeakFitOptions{});
  ExpectFinite(r);
  EXPECT_NEAR(r.Evaluate(20.0), s.y[20], 1e-3);
  EXPECT_NEAR(r.Evaluate(5.0), 1.0, 1e-3);
}

TEST(PeakFitHard, PeakPartlyOutsideTheData) {
  const Synthetic s = Band(2.0, 0.0, 20.0, 105.0, 8.0, 0.2, 9, 100);  // data 0..99
  const PeakFitResult r = FitPeaks(s.x, s.y, PeakFitOptions{});
  ExpectFinite(r);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.peaks[0].center, 105.0, 1.0);
  EXPECT_NEAR(r.peaks[0].sigma, 8.0, 0.5);
}

TEST(PeakFitHard, OneSamplePerPeakAndPointsEqualParameters) {
  // Two peaks, each covered by one sample, constant baseline: 7 parameters, 7 points.
  std::vector<double> x = {0, 1, 2, 3, 4, 5, 6}, y = {1, 1, 9, 1, 1, 6, 1};
  PeakFitOptions o;
  o.num_peaks = 2;
  const PeakFitResult r = FitPeaks(x, y, o);
  ExpectFinite(r);
  EXPECT_FALSE(r.covariance_ok);  // no degrees of freedom: flagged
}

TEST(PeakFitHard, LargeXOffset) {
  const Synthetic s = Band(5.0, 0.3, 40.0, 1e6 + 1.2345, 0.05, 0.0, 1, 100, 1e6, 0.025);
  PeakFitOptions o;
  o.baseline = Baseline::kLinear;
  const PeakFitResult r = FitPeaks(s.x, s.y, o);
  ExpectFinite(r);
  ASSERT_TRUE(r.converged) << r.BriefReport();
  EXPECT_NEAR(r.peaks[0].center, 1e6 + 1.2345, 1e-8);
  EXPECT_NEAR(r.peaks[0].sigma, 0.05, 1e-9);
  EXPECT_NEAR(r.peaks[0].amplitude, 40.0, 1e-6);
  EXPECT_NEAR(r.baseline[1], 0.3, 1e-5);
  EXPECT_NEAR(r.Evaluate(1e6), 5.0, 1e-6);
}

TEST(PeakFitHard, LargeYOffset) {
  const Synthetic s = Band(1e6, 0.0, 10.0, 50.0, 4.0, 0.01, 2, 100);
  const PeakFitResult r = FitPeaks(s.x, s.y, PeakFitOptions{});
  ExpectFinite(r);
  ASSERT_TRUE(r.converged && r.covariance_ok) << r.BriefReport();
  EXPECT_NEAR(r.baseline[0], 1e6, 0.01);
  EXPECT_NEAR(r.peaks[0].center, 50.0, 0.02);
  EXPECT_NEAR(r.peaks[0].amplitude, 10.0, 0.02);
}

TEST(PeakFitErrors, BadInputThrowsClearly) {
  std::vector<double> x = {0, 1, 2}, y = {1, 2, 1};
  PeakFitOptions o;  // constant + 1 peak = 4 parameters
  try {
    FitPeaks(x, y, o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("3 data points"), std::string::npos) << e.what();
  }
  std::vector<double> ybad = {1, NAN, 1, 1, 1};
  std::vector<double> x5 = {0, 1, 2, 3, 4};
  EXPECT_THROW(FitPeaks(x5, ybad, o), InputError);
  EXPECT_THROW(FitPeaks(x5, y, o), InputError);  // size mismatch
  o.start = {1.0, 2.0};
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("start"), std::string::npos);
  o.start = {1.0, 2.0, 1.0, -1.0};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("sigma"), std::string::npos);
}

}  // namespace
}  // namespace tumbler::core
