// Sub-pixel accuracy of the tracker's localisation methods against the bead's GEOMETRIC centre,
// on supersampled shaded beads with an off-centre specular highlight in a packing of grey beads
// (synthetic_wall_video.h), as a function of the sub-pixel phase: the default method ("disk")
// must hold RMS <= 0.06 px and |bias| <= 0.02 px in every phase bin on clean beads, and RMS
// <= 0.12 px on motion-blurred noisy ones. The same measurement shows the Gaussian fit failing
// the bias goal on the same images (the highlight pulls it), so the check can fail.
#include <cstdio>

#include <gtest/gtest.h>

#include "imaging/phase_bias.h"

namespace tumbler::imaging {
namespace {

using tumbler::testing::MeasurePhaseBias;
using tumbler::testing::PhaseStats;
using tumbler::testing::ShadedBeadsWithHighlight;
using tumbler::testing::SyntheticWallOptions;

PhaseStats Measure(LocalizeMethod m, const SyntheticWallOptions& so, unsigned seed) {
  return MeasurePhaseBias(m, so, seed);
}
SyntheticWallOptions ShadedBeads() { return ShadedBeadsWithHighlight(); }

void Print(const char* what, LocalizeMethod m, const PhaseStats& s) {
  std::printf("%-34s %-16s found %3d/%3d  RMS %.4f px  worst-phase |bias| %.4f px\n", what, ToString(m), s.found,
              s.total, s.rms, s.worst_bias);
}

TEST(SubPixel, DiskMethodHasNoPhaseBiasOnCleanShadedBeads) {
  const PhaseStats s = Measure(LocalizeMethod::kDisk, ShadedBeads(), 1);
  Print("clean shaded bead + highlight", LocalizeMethod::kDisk, s);
  EXPECT_EQ(s.found, s.total);
  EXPECT_LE(s.rms, 0.06);
  EXPECT_LE(s.worst_bias, 0.02);
}

TEST(SubPixel, GaussianFitIsPulledByTheHighlight) {
  // The same images, the same check: a Gaussian model of a shaded disk with a highlight misses
  // the goal, so the check above can fail.
  const PhaseStats s = Measure(LocalizeMethod::kGaussian, ShadedBeads(), 1);
  Print("clean shaded bead + highlight", LocalizeMethod::kGaussian, s);
  EXPECT_GT(std::max(s.worst_bias / 0.02, s.rms / 0.06), 1.0);
}

TEST(SubPixel, DiskMethodOnMotionBlurredNoisyBeads) {
  SyntheticWallOptions so = ShadedBeads();
  so.motion_blur = 4.0;
  so.blur_sigma = 0.6;
  so.noise_sigma = 4.0;
  const PhaseStats s = Measure(LocalizeMethod::kDisk, so, 2);
  Print("blurred 4 px + noise 4", LocalizeMethod::kDisk, s);
  EXPECT_EQ(s.found, s.total);
  EXPECT_LE(s.rms, 0.12);
}

}  // namespace
}  // namespace tumbler::imaging
