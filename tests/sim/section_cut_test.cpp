// Simulated sections against geometry: a cubic lattice of beads (spacing a = d) in a sphere,
// cut by a plane at a known offset from a lattice plane, so every cut bead is at the same
// distance s from the plane: disk radius sqrt(r^2 - s^2) exactly. Light beads fill the lattice
// columns between two mid-planes z1, z2; the lattice is mirror-symmetric about each mid-plane,
// so the smoothed light fraction is exactly 1/2 there: the band edges are z1 and z2.
#include "tumbler/sim/section_cut.h"

#include <cmath>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "tumbler/core/band_edges.h"
#include "tumbler/core/error.h"

namespace tumbler::sim {
namespace {

constexpr double kD = 0.002;                 // m (a = d)
constexpr double kR = 0.05;                  // m
constexpr double kTop = -0.0095;             // m: lattice beads with centre y < kTop
constexpr double kZ1 = -10 * kD, kZ2 = 0.0;  // band between these mid-planes

using Bed = Frame;  // position, species, diameter

Bed Lattice(bool band = true) {
  Bed b;
  const int n = static_cast<int>(kR / kD) + 1;
  for (int i = -n; i < n; ++i)
    for (int j = -n; j < n; ++j)
      for (int k = -n; k < n; ++k) {
        const double x = (i + 0.5) * kD, y = (j + 0.5) * kD, z = (k + 0.5) * kD;
        if (std::sqrt(x * x + y * y + z * z) > kR - 0.5 * kD || y > kTop) continue;
        b.position.insert(b.position.end(), {x, y, z});
        b.species.push_back(band && z > kZ1 && z < kZ2 ? 1 : 0);
        b.diameter.push_back(kD);
      }
  return b;
}

SectionCutOptions Options(double plane_x) {
  SectionCutOptions o;
  o.plane_x = plane_x;
  o.tumbler.shape = TumblerShape::kSphere;
  o.tumbler.diameter = 2 * kR;
  return o;
}

TEST(CutDisks, RadiiAndAreasAreExact) {
  const Bed bed = Lattice();
  const double plane_x = 0.25 * kD;  // lattice planes at x = +-0.5 d: only x = 0.5 d is cut, s = 0.25 d
  const std::vector<SectionDisk> disks = CutDisks(bed.view(), plane_x);
  // Independent count: lattice sites (j, k) of the plane i = 0 that are in the bed.
  const int n = static_cast<int>(kR / kD) + 1;
  std::size_t expected = 0;
  for (int j = -n; j < n; ++j)
    for (int k = -n; k < n; ++k) {
      const double x = 0.5 * kD, y = (j + 0.5) * kD, z = (k + 0.5) * kD;
      expected += std::sqrt(x * x + y * y + z * z) <= kR - 0.5 * kD && y <= kTop;
    }
  ASSERT_EQ(disks.size(), expected);
  const double r = std::sqrt(0.25 - 0.0625) * kD;  // sqrt((d/2)^2 - (0.25 d)^2) = 0.433 d
  double area = 0;
  for (const SectionDisk& k : disks) {
    EXPECT_NEAR(k.s, 0.25 * kD, 1e-15);
    EXPECT_NEAR(k.radius, r, 1e-15);
    EXPECT_NEAR(bed.position[3 * k.index + 1], k.y, 0);
    area += k.area();
  }
  EXPECT_NEAR(area, expected * M_PI * 0.1875 * kD * kD, 1e-12 * area);
  // A plane through the lattice plane: s = 0, full great circles.
  for (const SectionDisk& k : CutDisks(bed.view(), 0.5 * kD)) EXPECT_NEAR(k.radius, 0.5 * kD, 1e-15);
  // Between lattice planes with gaps (|s| = 0.5 d exactly is not cut).
  EXPECT_TRUE(CutDisks(bed.view(), 0.0).empty());
}

TEST(CutSection, BandEdgesAndLightFractionPerDepth) {
  const Bed bed = Lattice();
  const SectionCut cut = CutSection(bed.view(), Options(0.25 * kD));
  ASSERT_TRUE(cut.ok) << cut.message;
  EXPECT_NEAR(cut.section_radius, std::sqrt(kR * kR - 0.0625 * kD * kD), 1e-15);
  EXPECT_NEAR(cut.pixel, kD / 5, 1e-15);
  // The band's edges on every row where the bed reaches well beyond them (the bed's end at the
  // wall within a few smoothing lengths breaks the mirror symmetry: checked separately below).
  ASSERT_TRUE(cut.surface_found);
  int band_rows = 0, checked = 0;
  for (const SectionRow& r : cut.rows) {
    ASSERT_TRUE(std::isfinite(r.depth) && std::isfinite(r.light_fraction));
    EXPECT_GE(r.depth, 0.0);
    if (!r.band) continue;
    ++band_rows;
    const double half_chord = std::sqrt(std::pow(kR - 0.5 * kD, 2) - 0.25 * kD * kD - r.y * r.y);
    if (half_chord < std::abs(kZ1) + 6e-3) continue;
    ++checked;
    EXPECT_NEAR(r.left, kZ1, 0.02 * kD) << r.depth;
    EXPECT_NEAR(r.right, kZ2, 0.02 * kD) << r.depth;
    EXPECT_NEAR(r.level, 1.0, 1e-5);
    EXPECT_FALSE(r.left_at_wall);
    EXPECT_FALSE(r.right_at_wall);
  }
  EXPECT_GT(checked, 40);
  // Light fraction along a row through the disk centres: 10 light columns out of the row's
  // cut disks (all the same size): light / all.
  for (const SectionRow& r : cut.rows) {
    const double phase = std::fmod(-r.y / kD + 100.5, 1.0);  // 0 at a lattice row (y = (j + 0.5) d)
    if (std::min(phase, 1 - phase) > 0.05) continue;
    int all = 0, light = 0;
    for (const SectionDisk& k : cut.disks)
      if (std::abs(k.y - r.y) < 0.1 * kD) {
        ++all;
        light += k.species == 1;
      }
    if (all == 0) continue;
    EXPECT_NEAR(r.light_fraction, double(light) / all, 0.01) << r.y;  // disks clipped at the rim
  }
  // Free surface and area fractions on a fine raster (about d / 19, not commensurate with the
  // lattice, so the cells sample every disk at another offset and the areas converge).
  SectionCutOptions fine = Options(0.25 * kD);
  fine.pixel = kD / 19.37;
  const SectionCut f = CutSection(bed.view(), fine);
  ASSERT_TRUE(f.surface_found);
  {
    // Truth: the highest y where the coverage of the disks' chords over the inside chord,
    // averaged over 2 hw + 1 rows as the rule does (hw = section radius / 100 cells), reaches 0.4.
    const double p = f.pixel, rin = f.section_radius - (f.section_radius / 150 + p);
    const int hw = std::max(1, static_cast<int>(f.section_radius / p / 100));
    auto coverage = [&](double y) {
      double beads = 0;
      for (const SectionDisk& k : f.disks)
        beads += 2 * std::sqrt(std::max(0.0, k.radius * k.radius - (y - k.y) * (y - k.y)));
      return beads / (2 * std::sqrt(rin * rin - y * y));
    };
    double y_truth = 0;
    for (double y = kTop; y > kTop - 3 * kD; y -= p / 20) {
      double m = 0;
      for (int k = -hw; k <= hw; ++k) m += coverage(y + k * p);
      if (m / (2 * hw + 1) >= 0.4) {
        y_truth = y;
        break;
      }
    }
    EXPECT_NEAR(f.surface_y, y_truth, 1.5 * p);
    EXPECT_NEAR(f.surface_y, -5.5 * kD + 0.384 * kD, 0.15 * kD);  // the unsmoothed estimate
  }
  double bead_area = 0;
  for (const SectionDisk& k : f.disks) bead_area += k.area();
  const double margin = f.section_radius / 150 + f.pixel;
  const double inside = M_PI * std::pow(f.section_radius - margin, 2);
  EXPECT_NEAR((f.fraction_dark + f.fraction_light) / (bead_area / inside), 1.0, 0.01);
  EXPECT_NEAR(f.fraction_light + f.fraction_dark + f.fraction_gelatin, 1.0, 1e-12);
  for (const SectionRow& r : f.rows)
    if (r.band && std::sqrt(std::pow(kR - 0.5 * kD, 2) - 0.25 * kD * kD - r.y * r.y) > std::abs(kZ1) + 6e-3) {
      EXPECT_NEAR(r.left, kZ1, 0.02 * kD);
      EXPECT_NEAR(r.right, kZ2, 0.02 * kD);
    }
  // Table: the schema `tumbler section` writes.
  const ObservationTable t = cut.ToTable();
  ASSERT_TRUE(t.IsValid(nullptr));
  EXPECT_EQ(t.name, "section_band");
  EXPECT_EQ(t.rows(), static_cast<std::size_t>(band_rows));
  for (const char* c : {"plane_x", "depth", "left", "right"}) {
    ASSERT_NE(t.Find(c), nullptr) << c;
    EXPECT_EQ(t.Find(c)->unit, "m");
    EXPECT_EQ(t.Find(c)->type, ColumnType::kFloat64);
  }
  for (const char* c : {"left_at_wall", "right_at_wall"}) {
    ASSERT_NE(t.Find(c), nullptr) << c;
    EXPECT_EQ(t.Find(c)->type, ColumnType::kBool);
  }
  EXPECT_EQ(t.Real("plane_x")[0], 0.25 * kD);
  const ObservationTable two = MakeSectionCutTable({cut, cut});
  EXPECT_EQ(two.rows(), 2 * t.rows());
}

TEST(CutSection, BandAtTheWallIsFlagged) {
  // Light beads everywhere at z < 0: the band's left side is the bed's end at the wall (the
  // smoothed bead density falls off there, so a crossing exists): flagged at_wall.
  Bed bed = Lattice(false);
  for (std::size_t p = 0; p < bed.species.size(); ++p) bed.species[p] = bed.position[3 * p + 2] < 0 ? 1 : 0;
  const SectionCut cut = CutSection(bed.view(), Options(0.25 * kD));
  int band_rows = 0;
  for (const SectionRow& r : cut.rows)
    if (r.band) {
      ++band_rows;
      EXPECT_NEAR(r.right, 0.0, 0.02 * kD);
      EXPECT_TRUE(r.left_at_wall);
      EXPECT_FALSE(r.right_at_wall);
    }
  EXPECT_GT(band_rows, 10);
}

TEST(CutSection, NothingToCutIsAFlagNotANaN) {
  // Empty frame.
  Bed empty;
  SectionCut cut = CutSection(empty.view(), Options(0.0));
  EXPECT_FALSE(cut.ok);
  EXPECT_NE(cut.message.find("no bead"), std::string::npos);
  EXPECT_EQ(cut.ToTable().rows(), 0u);
  // No light beads: disks and a surface, no band rows.
  const Bed dark = Lattice(false);
  cut = CutSection(dark.view(), Options(0.25 * kD));
  EXPECT_TRUE(cut.ok);
  EXPECT_GT(cut.disks.size(), 100u);
  EXPECT_EQ(cut.fraction_light, 0.0);
  EXPECT_EQ(cut.ToTable().rows(), 0u);
  EXPECT_NE(cut.message.find("no band"), std::string::npos) << cut.message;
  for (const SectionRow& r : cut.rows) EXPECT_EQ(r.light_fraction, 0.0);
  // Plane outside the tumbler; bad options; no diameters.
  EXPECT_THROW(CutSection(dark.view(), Options(kR)), InputError);
  EXPECT_THROW(CutSection(dark.view(), Options(-2 * kR)), InputError);
  SectionCutOptions bad = Options(0.0);
  bad.min_band_level = 0;
  EXPECT_THROW(CutSection(dark.view(), bad), InputError);
  Bed nodiam = dark;
  nodiam.diameter.clear();
  EXPECT_THROW(CutSection(nodiam.view(), Options(0.25 * kD)), InputError);
  SectionCutOptions given = Options(0.25 * kD);
  given.diameter = kD;
  EXPECT_TRUE(CutSection(nodiam.view(), given).ok);
}

// The shared half-level rule on profiles with known crossings.
TEST(HalfLevelEdges, LinearRampsAndEnds) {
  // 0 0 0.25 0.75 1 1 0.75 0.25 0 : level 1, half 0.5 crossed at 2.5 and 6.5.
  const std::vector<double> f = {0, 0, 0.25, 0.75, 1, 1, 0.75, 0.25, 0};
  core::HalfLevelEdges e = core::FindHalfLevelEdges<double>(f, 0, 8, 0.3);
  ASSERT_TRUE(e.found);
  EXPECT_EQ(e.peak, 4);
  EXPECT_DOUBLE_EQ(e.level, 1.0);
  EXPECT_DOUBLE_EQ(e.left, 2.5);
  EXPECT_DOUBLE_EQ(e.right, 6.5);
  EXPECT_EQ(e.left_index, 2);
  EXPECT_EQ(e.right_index, 7);
  // Below the minimum level.
  e = core::FindHalfLevelEdges<double>(f, 0, 8, 1.5);
  EXPECT_FALSE(e.level_ok);
  EXPECT_FALSE(e.found);
  // Runs into the end of the range.
  e = core::FindHalfLevelEdges<double>(f, 3, 8, 0.3);
  EXPECT_TRUE(e.level_ok);
  EXPECT_FALSE(e.found);
  // All zero.
  const std::vector<float> z(10, 0.f);
  e = core::FindHalfLevelEdges<float>(z, 0, 9, 0.3);
  EXPECT_EQ(e.peak, -1);
  EXPECT_FALSE(e.found);
}

// The rule as imaging/src/section.cpp had it inline before it moved to core (verbatim, for
// the equivalence check below): returns false where the row gave no band.
bool InlineRule(const std::vector<float>& f, int x0, int x1, double min_band_level, double* left_out, double* right_out,
                int* a_out, int* b_out, float* level_out) {
  int xm = -1;
  float level = 0;
  for (int x = x0; x <= x1; ++x) {
    if (f[x] > level) {
      level = f[x];
      xm = x;
    }
  }
  if (xm < 0 || level < min_band_level) return false;
  const float h = 0.5f * level;
  int a = xm;
  while (a > x0 && f[a] >= h) --a;
  int b = xm;
  while (b < x1 && f[b] >= h) ++b;
  if (f[a] >= h || f[b] >= h) return false;  // runs into the shell
  const double left = a + (h - f[a]) / (f[a + 1] - f[a]);
  const double right = (b - 1) + (f[b - 1] - h) / (f[b - 1] - f[b]);
  *left_out = left;
  *right_out = right;
  *a_out = a;
  *b_out = b;
  *level_out = level;
  return true;
}

TEST(HalfLevelEdges, BitwiseTheRuleImagingHadInline) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  int bands = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int n = 10 + trial % 90;
    std::vector<float> f(n + 6, 7.f);  // values outside [x0, x1] must not matter
    const int x0 = 3, x1 = 3 + n - 1;
    // Smooth bumps, plateaus at the ends, exact ties and zeros.
    const float c = x0 + u(rng) * n, w = 1 + u(rng) * n / 3, amp = u(rng), base = trial % 3 == 0 ? 0.f : 0.3f * u(rng);
    for (int x = x0; x <= x1; ++x) {
      float v = base + amp * std::exp(-0.5f * (x - c) * (x - c) / (w * w)) + 0.05f * (u(rng) - 0.5f);
      if (trial % 5 == 0) v = std::round(v * 8) / 8;  // ties
      f[x] = std::max(0.f, v);
    }
    const double min_level = 0.1 + 0.3 * (trial % 4);
    double l = 0, r = 0;
    int a = 0, b = 0;
    float level = 0;
    const bool ref = InlineRule(f, x0, x1, min_level, &l, &r, &a, &b, &level);
    const core::HalfLevelEdges e = core::FindHalfLevelEdges<float>(f, x0, x1, min_level);
    ASSERT_EQ(e.found, ref) << trial;
    if (!ref) continue;
    ++bands;
    ASSERT_EQ(e.left, l) << trial;  // bitwise
    ASSERT_EQ(e.right, r) << trial;
    ASSERT_EQ(e.left_index, a);
    ASSERT_EQ(e.right_index, b);
    ASSERT_EQ(static_cast<float>(e.level), level);
  }
  EXPECT_GT(bands, 2000);
}

}  // namespace
}  // namespace tumbler::sim
