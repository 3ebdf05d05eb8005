// The end view (render/RenderEndView) and the loop through `tumbler repose`'s measurement
// (imaging/repose.h): a bed of beads on a lattice below a plane of known slope, rendered end on,
// measured back.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "render/synthetic_frames.h"
#include "tumbler/core/species.h"
#include "tumbler/imaging/repose.h"
#include "tumbler/render/render.h"

namespace tumbler::render {
namespace {

using testing::AddParticle;
constexpr double kPi = std::numbers::pi;
constexpr double kRi = 0.02, kD = 0.002;

// Beads on a square lattice (spacing d) inside the sphere and below y = level + tan(angle) x.
Frame TiltedBed(double angle_deg, double level) {
  Frame f;
  const double t = std::tan(angle_deg * kPi / 180);
  for (double z = -kRi; z <= kRi; z += kD)
    for (double y = -kRi; y <= kRi; y += kD)
      for (double x = -kRi; x <= kRi; x += kD)
        if (std::hypot(x, y, z) < kRi - kD / 2 && y < level + t * x) AddParticle(&f, {x, y, z}, kD, kSpeciesDark);
  return f;
}

TEST(EndView, BeadsAreDarkSilhouettesAndWallParticlesAreLeftOut) {
  Frame f;
  AddParticle(&f, {0.0, -0.01, 0.0}, kD, kSpeciesDark);
  AddParticle(&f, {0.01, 0.0, 0.005}, kD, kSpeciesLight);
  AddParticle(&f, {-0.01, 0.0, 0.0}, kD, kSpeciesWall);
  EndViewRenderOptions o;
  o.width = o.height = 200;
  o.inner_radius = kRi;
  EndTruth truth;
  const calibration::Raster img = RenderEndView(f, o, &truth);
  EXPECT_EQ(truth.beads, 2);
  auto grey = [&](double x, double y) {  // the pixel at (x, y) m
    const int u = static_cast<int>(std::lround(truth.cx + x * truth.px_per_m));
    const int v = static_cast<int>(std::lround(truth.cy - y * truth.px_per_m));
    return img.row(v)[3 * u + 1];
  };
  EXPECT_EQ(grey(0.0, -0.01), 38);   // bead colour (G)
  EXPECT_EQ(grey(0.01, 0.0), 38);    // the band's beads are silhouettes too
  EXPECT_EQ(grey(-0.01, 0.0), 235);  // no wall particle
  EXPECT_EQ(grey(0.0, 0.01), 235);   // background
}

TEST(EndView, ReposeMeasurementRecoversTheBedsSlope) {
  for (double angle : {20.0, 32.0}) {
    EndViewRenderOptions o;
    o.width = o.height = 480;
    o.inner_radius = kRi;
    o.effects.noise_sigma = 3;
    const calibration::Raster img = RenderEndView(TiltedBed(angle, -0.004), o);
    const imaging::ReposeMeasurement m = imaging::MeasureRepose(img);
    ASSERT_TRUE(m.ok) << m.note;
    // the lattice's top beads step along the plane: a staircase of one bead, fitted over ~24 mm
    EXPECT_NEAR(m.angle * 180 / kPi, angle, 1.5) << angle;
    EXPECT_LT(m.angle_se * 180 / kPi, 1.5);
  }
}

TEST(EndView, AnEmptyFrameIsAFlaggedMeasurement) {
  EndViewRenderOptions o;
  o.inner_radius = kRi;
  const imaging::ReposeMeasurement m = imaging::MeasureRepose(RenderEndView(Frame{}, o));
  EXPECT_FALSE(m.ok);
  EXPECT_NE(m.note.find("no bed"), std::string::npos);
}

}  // namespace
}  // namespace tumbler::render
