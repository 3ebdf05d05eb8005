// The band rule shared by both band measurements (core/band_peak.h), on fits of synthetic
// profiles with known answers.
#include "tumbler/core/band_peak.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace tumbler::core {
namespace {

struct Profile {
  std::vector<double> x, y;
};

// A Gaussian band (amplitude a, centre c, width s) on a baseline b over x in [0, 100].
Profile Band(double a, double c, double s, double b = 0.1) {
  Profile p;
  for (int i = 0; i <= 100; ++i) {
    p.x.push_back(i);
    p.y.push_back(b + a * std::exp(-0.5 * (i - c) * (i - c) / (s * s)) + 0.003 * std::sin(7.3 * i));
  }
  return p;
}

TEST(BandPeak, ABandInsideTheProfileIsTheLargestPeak) {
  const Profile p = Band(0.8, 42.0, 6.0);
  const PeakFitResult f = FitPeaks(p.x, p.y, PeakFitOptions{});
  const BandPeak b = SelectBandPeak(f, p.x);
  ASSERT_TRUE(b.ok) << b.message;
  EXPECT_NEAR(b.center, 42.0, 0.05);
  EXPECT_NEAR(b.sigma, 6.0, 0.05);
  EXPECT_NEAR(b.amplitude, 0.8, 0.01);
  EXPECT_TRUE(std::isfinite(b.center_err));
  // Two peaks fitted: the band is the larger one.
  Profile two = Band(0.8, 30.0, 5.0);
  for (std::size_t i = 0; i < two.x.size(); ++i) two.y[i] += 0.3 * std::exp(-0.5 * std::pow((two.x[i] - 75) / 5, 2));
  PeakFitOptions o2;
  o2.num_peaks = 2;
  const BandPeak b2 = SelectBandPeak(FitPeaks(two.x, two.y, o2), two.x);
  ASSERT_TRUE(b2.ok) << b2.message;
  EXPECT_NEAR(b2.center, 30.0, 0.2);
}

TEST(BandPeak, CentreBeyondTheEndOrTooWideIsNoBand) {
  // Only the tail of a band centred 15 past the end: the fit's centre is an extrapolation.
  const Profile tail = Band(0.8, 115.0, 10.0);
  const BandPeak t = SelectBandPeak(FitPeaks(tail.x, tail.y, PeakFitOptions{}), tail.x);
  EXPECT_FALSE(t.ok);
  EXPECT_NE(t.message.find("no band: the fitted centre"), std::string::npos) << t.message;
  // A band wider than the profile (sigma 80 over a range of 100): dispersed, no position.
  const Profile wide = Band(0.5, 50.0, 80.0);
  const BandPeak w = SelectBandPeak(FitPeaks(wide.x, wide.y, PeakFitOptions{}), wide.x);
  EXPECT_FALSE(w.ok) << w.message;
  EXPECT_NE(w.message.find("no band"), std::string::npos) << w.message;
  // No peaks at all (a fit that failed) is reported, not thrown.
  const BandPeak none = SelectBandPeak(PeakFitResult{}, tail.x);
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.message.find("fit failed"), std::string::npos);
}

}  // namespace
}  // namespace tumbler::core
