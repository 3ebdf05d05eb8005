// Band on the free surface from a synthetic bed: a jittered lattice of beads in a sphere below
// a tilted plane; beads within 2 d of the plane are light with the fraction
// p(z) = b + A exp(-(z - mu)^2 / (2 s^2)) (stratified per lattice plane z = const, so the
// binomial noise of a random draw does not hide a bias); beads deeper than 2 d carry a
// distractor band at another centre (a measurement that reaches into the bed would see it).
// The fit must give mu, s and A back.
#include "tumbler/sim/surface_band.h"

#include <cmath>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"

namespace tumbler::sim {
namespace {

constexpr double kD = 0.002;      // m
constexpr double kR = 0.05;       // m, sphere radius
constexpr double kLevel = -0.01;  // m, surface height at x = 0

using Bed = Frame;  // position, species, diameter

struct BandTruth {
  double mu = -0.02, s = 0.008, amp = 0.7, base = 0.1;
  double distractor_mu = 0.015;
};

Bed MakeBed(double tilt_deg, const BandTruth& truth, std::uint64_t seed, bool wall_particles = true) {
  Bed bed;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jit(-0.05 * kD, 0.05 * kD), u(0, 1);
  std::map<int, int> seen;  // beads so far per lattice plane k (stratified choice)
  const double phi = 0.5 * (std::sqrt(5.0) - 1);
  const double slope = std::tan(tilt_deg * M_PI / 180);
  const int n = static_cast<int>(kR / kD) + 1;
  for (int i = -n; i < n; ++i)
    for (int j = -n; j < n; ++j)
      for (int k = -n; k < n; ++k) {
        const Eigen::Vector3d p((i + 0.5) * kD + jit(rng), (j + 0.5) * kD + jit(rng), (k + 0.5) * kD + jit(rng));
        if (p.norm() > kR - 0.5 * kD) continue;
        const double below = kLevel + slope * p.x() - p.y();  // depth below the plane
        if (below < 0) continue;
        double prob = 0, q = u(rng);
        if (below < 2 * kD) {
          q = std::fmod(0.5 + phi * seen[k]++, 1.0);
          prob = truth.base + truth.amp * std::exp(-0.5 * std::pow((p.z() - truth.mu) / truth.s, 2));
        } else {
          prob = 0.9 * std::exp(-0.5 * std::pow((p.z() - truth.distractor_mu) / truth.s, 2));
        }
        for (int a = 0; a < 3; ++a) bed.position.push_back(p[a]);
        bed.species.push_back(q < prob ? 1 : 0);
        bed.diameter.push_back(kD);
      }
  if (wall_particles) {  // a ring of fixed wall particles above the surface: must be ignored
    for (int m = 0; m < 200; ++m) {
      const double th = 2 * M_PI * m / 200;
      bed.position.insert(bed.position.end(), {0.0, kR * std::cos(th), kR * std::sin(th)});
      bed.species.push_back(-1);
      bed.diameter.push_back(kD);
    }
  }
  return bed;
}

TEST(SurfaceBand, TiltedBedGivesTheBandBack) {
  const BandTruth truth;
  for (double tilt : {0.0, 25.0}) {
    const Bed bed = MakeBed(tilt, truth, 11);
    SurfaceBandOptions o;
    o.rotations = 3;
    const SurfaceBand r = MeasureSurfaceBand(bed.view(), o);
    ASSERT_TRUE(r.peak.ok) << r.peak.message;
    EXPECT_EQ(r.diameter, kD);
    // The plane through the column tops: the slope and the level of the top layer.
    EXPECT_NEAR(r.surface_b, std::tan(tilt * M_PI / 180), 0.02) << tilt;
    EXPECT_NEAR(r.surface_c, 0.0, 0.02);
    EXPECT_NEAR(r.surface_a, kLevel, 0.5 * kD);
    EXPECT_GT(r.surface_columns, 100);
    EXPECT_NEAR(r.peak.center, truth.mu, 0.2 * kD) << tilt << " " << r.BriefReport();
    EXPECT_LT(std::abs(r.peak.center - truth.mu), 3 * r.peak.center_err) << tilt;  // an honest standard error
    EXPECT_NEAR(r.peak.sigma, truth.s, 0.05 * truth.s) << tilt << " " << r.BriefReport();
    EXPECT_NEAR(r.peak.amplitude, truth.amp, 0.05 * truth.amp) << tilt << " " << r.BriefReport();
    EXPECT_NEAR(r.baseline, truth.base, 0.03) << tilt;
    EXPECT_GT(r.peak.center_err, 0.0);
    EXPECT_LT(r.peak.center_err, 0.25 * kD);
  }
  // The test sees a layer that reaches too deep: 4 d takes in the distractor band.
  SurfaceBandOptions deep;
  deep.layer_depth = 4 * kD;
  const SurfaceBand r = MeasureSurfaceBand(MakeBed(25.0, truth, 11).view(), deep);
  EXPECT_GT(std::abs(r.peak.center - truth.mu), 1.0 * kD) << r.BriefReport();
}

TEST(SurfaceBand, GivenLevelAndTableSchema) {
  const BandTruth truth;
  const Bed bed = MakeBed(0.0, truth, 5, false);
  SurfaceBandOptions o;
  o.surface = SurfaceMode::kGiven;
  o.level = kLevel;  // the top layer's centres lie within 1 d below
  o.rotations = 4;
  const SurfaceBand r = MeasureSurfaceBand(bed.view(), o);
  ASSERT_TRUE(r.peak.ok) << r.peak.message;
  EXPECT_NEAR(r.peak.center, truth.mu, 0.1 * kD);
  const ObservationTable t = r.ToTable();
  ASSERT_TRUE(t.IsValid(nullptr));
  EXPECT_EQ(t.name, "band");
  ASSERT_EQ(t.rows(), 1u);
  // The columns report/compare and imaging's MakeBandTable use, with their units.
  for (const auto& [name, unit] : std::vector<std::pair<std::string, std::string>>{
           {"rotations", "1"}, {"center", "m"}, {"sigma", "m"}, {"center_err", "m"}}) {
    const Column* c = t.Find(name);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_EQ(c->unit, unit) << name;
    EXPECT_EQ(c->type, ColumnType::kFloat64) << name;
  }
  EXPECT_EQ(t.Real("rotations")[0], 4.0);
  EXPECT_EQ(t.Real("center")[0], r.peak.center);
  EXPECT_EQ(t.Real("center_err")[0], r.peak.center_err);
  // Several rotations, one not measured.
  SurfaceBand failed;
  failed.rotations = 7;
  failed.peak.message = "no light beads";
  const ObservationTable many = MakeSurfaceBandTable({r, failed, r});
  EXPECT_EQ(many.rows(), 2u);
  EXPECT_NE(many.attributes.at("not_measured").find("7: no light beads"), std::string::npos);
}

TEST(SurfaceBand, NothingToMeasureIsAFlagNotANaN) {
  SurfaceBandOptions o;
  o.diameter = kD;
  Bed empty;
  SurfaceBand r = MeasureSurfaceBand(empty.view(), o);
  EXPECT_FALSE(r.peak.ok);
  EXPECT_NE(r.peak.message.find("no moving beads"), std::string::npos);
  EXPECT_EQ(r.ToTable().rows(), 0u);
  // No light beads.
  BandTruth none;
  none.amp = 0;
  none.base = 0;
  const Bed dark = MakeBed(10.0, none, 2);
  r = MeasureSurfaceBand(dark.view(), o);
  EXPECT_FALSE(r.peak.ok);
  EXPECT_NE(r.peak.message.find("no light beads"), std::string::npos) << r.peak.message;
  EXPECT_TRUE(std::isfinite(r.peak.center) && std::isfinite(r.peak.sigma) && std::isfinite(r.surface_a));
  // Uniformly light surface: no peak to fit (flagged, finite).
  BandTruth flat;
  flat.amp = 0;
  flat.base = 0.5;
  r = MeasureSurfaceBand(MakeBed(10.0, flat, 4).view(), o);
  EXPECT_TRUE(std::isfinite(r.peak.center));
  // Bad input.
  Bed nodiam = MakeBed(0.0, BandTruth{}, 3);
  nodiam.diameter.clear();
  EXPECT_THROW(MeasureSurfaceBand(nodiam.view(), SurfaceBandOptions{}), InputError);
  SurfaceBandOptions bad;
  bad.streamwise_fraction = 0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("streamwise_fraction"), std::string::npos);
  EXPECT_THROW(MeasureSurfaceBand(dark.view(), bad), InputError);
}

}  // namespace
}  // namespace tumbler::sim
