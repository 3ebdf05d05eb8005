// Sub-pixel localisation on analytic spots of known centre.
#include "tumbler/imaging/localize.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace tumbler::imaging {
namespace {

// Pixel-integrated Gaussian spot (erf), peak amplitude A of the continuous profile.
std::vector<float> Spot(int w, int h, double x0, double y0, double s, double A, double b) {
  std::vector<float> im(static_cast<std::size_t>(w) * h);
  const double s2 = std::sqrt(2.0) * s;
  for (int y = 0; y < h; ++y) {
    const double py = 0.5 * (std::erf((y + 0.5 - y0) / s2) - std::erf((y - 0.5 - y0) / s2));
    for (int x = 0; x < w; ++x) {
      const double px = 0.5 * (std::erf((x + 0.5 - x0) / s2) - std::erf((x - 0.5 - x0) / s2));
      im[y * w + x] = static_cast<float>(b + A * 2 * M_PI * s * s * px * py);
    }
  }
  return im;
}

struct Case {
  LocalizeMethod method;
  double tol;  // px, clean spot
};

class LocalizeClean : public ::testing::TestWithParam<Case> {};

TEST_P(LocalizeClean, RecoversSubPixelCentre) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  LocalizeOptions o;
  o.method = GetParam().method;
  o.half_window = 6;
  o.sigma_guess = 1.5;
  double worst = 0;
  for (int k = 0; k < 50; ++k) {
    const double x0 = 15 + u(rng), y0 = 14 + u(rng);
    const std::vector<float> im = Spot(31, 29, x0, y0, 1.6, 1.0, 0.2);
    const SpotEstimate e = LocalizeSpot({31, 29, 31, im.data()}, {15, 14}, o);
    ASSERT_TRUE(e.ok);
    worst = std::max(worst, std::hypot(e.position.x() - x0, e.position.y() - y0));
  }
  EXPECT_LT(worst, GetParam().tol) << ToString(GetParam().method);
}

INSTANTIATE_TEST_SUITE_P(Methods, LocalizeClean,
                         ::testing::Values(Case{LocalizeMethod::kCentroid, 0.1}, Case{LocalizeMethod::kGaussian, 0.01},
                                           Case{LocalizeMethod::kRadialSymmetry, 0.05}));

TEST(Localize, GaussianFitRecoversWidthAndAmplitudeOfAPointSampledSpot) {
  // Point-sampled Gaussian = the fitted model exactly: parameters come back to 1e-6.
  const int w = 25, h = 25;
  std::vector<float> im(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      im[y * w + x] = static_cast<float>(
          0.1 + 2.0 * std::exp(-((x - 12.3) * (x - 12.3) + (y - 11.8) * (y - 11.8)) / (2 * 1.7 * 1.7)));
  LocalizeOptions o;
  o.method = LocalizeMethod::kGaussian;
  const SpotEstimate e = LocalizeSpot({w, h, w, im.data()}, {12, 12}, o);
  ASSERT_TRUE(e.ok);
  EXPECT_NEAR(e.position.x(), 12.3, 1e-5);
  EXPECT_NEAR(e.position.y(), 11.8, 1e-5);
  EXPECT_NEAR(e.sigma, 1.7, 1e-5);
  EXPECT_NEAR(e.amplitude, 2.0, 1e-4);
  EXPECT_NEAR(e.background, 0.1, 1e-4);
}

TEST(Localize, SpotOnTheBorderKeepsTheVisiblePixels) {
  const std::vector<float> im = Spot(30, 30, 1.2, 15.4, 1.5, 1.0, 0.0);
  for (LocalizeMethod m : {LocalizeMethod::kGaussian, LocalizeMethod::kRadialSymmetry}) {
    LocalizeOptions o;
    o.method = m;
    const SpotEstimate e = LocalizeSpot({30, 30, 30, im.data()}, {1, 15}, o);
    ASSERT_TRUE(e.ok) << ToString(m);
    EXPECT_NEAR(e.position.y(), 15.4, 0.05) << ToString(m);
    EXPECT_NEAR(e.position.x(), 1.2, m == LocalizeMethod::kGaussian ? 0.05 : 0.5) << ToString(m);
  }
}

TEST(Localize, NoiseErrorIsNearTheCramerRaoBound) {
  // White noise sigma_n on a spot of amplitude A: CRB std per axis ~ sigma_n sqrt(2/pi)/A
  // for a pixel-integrated spot much wider than... here computed from the Fisher matrix of
  // x0 alone (the other parameters decouple by symmetry), s = 1.6 px, SNR = A / sigma_n = 10.
  const double s = 1.6, A = 1.0, sn = 0.1;
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, sn);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  double fisher = 0;
  {
    const double x0 = 15.0, y0 = 15.0, h = 1e-5;
    const std::vector<float> a = Spot(31, 31, x0 + h, y0, s, A, 0), b = Spot(31, 31, x0 - h, y0, s, A, 0);
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double d = (double(a[i]) - double(b[i])) / (2 * h);
      fisher += d * d / (sn * sn);
    }
  }
  const double crb = 1 / std::sqrt(fisher);
  LocalizeOptions o;
  o.method = LocalizeMethod::kGaussian;
  o.sigma_guess = 1.5;
  double se = 0;
  const int trials = 300;
  for (int k = 0; k < trials; ++k) {
    const double x0 = 15 + u(rng), y0 = 15 + u(rng);
    std::vector<float> im = Spot(31, 31, x0, y0, s, A, 0.3);
    for (float& v : im) v += static_cast<float>(n(rng));
    const SpotEstimate e = LocalizeSpot({31, 31, 31, im.data()}, {15, 15}, o);
    ASSERT_TRUE(e.ok);
    se += (e.position.x() - x0) * (e.position.x() - x0);
  }
  const double rms = std::sqrt(se / trials);
  EXPECT_LT(rms, 1.5 * crb) << "rms " << rms << " crb " << crb;
  EXPECT_GT(rms, 0.7 * crb) << "rms " << rms << " crb " << crb;  // not below the bound
}

TEST(Localize, ParseMethodNames) {
  LocalizeMethod m;
  EXPECT_TRUE(ParseLocalizeMethod("radial-symmetry", &m));
  EXPECT_EQ(m, LocalizeMethod::kRadialSymmetry);
  EXPECT_TRUE(ParseLocalizeMethod("centroid", &m));
  EXPECT_FALSE(ParseLocalizeMethod("foo", &m));
}

}  // namespace
}  // namespace tumbler::imaging
