// The paper's values (report/src/paper_values.cpp) against the paper's own statements, and the
// comparison of a run's conditions with the paper's.
#include "tumbler/report/paper.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace tumbler::testing {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

TEST(Paper, DriftSketchGoesThroughTheTextsPoints) {
  const report::PaperDriftSketch& s = report::Paper().drift;
  // Sec. III B: 0 at the equator, a maximum of about 1.2 d at z/w ~ 0.6, -0.2 d near the pole.
  EXPECT_DOUBLE_EQ(s.Evaluate(0.0), 0.0);
  EXPECT_NEAR(s.Evaluate(0.6), 1.2, 1e-12);
  EXPECT_NEAR(s.Evaluate(1.0), -0.2, 1e-12);
  const double h = 1e-6;
  EXPECT_NEAR((s.Evaluate(0.6 + h) - s.Evaluate(0.6 - h)) / (2 * h), 0.0, 1e-6);  // the maximum
  for (double x : {0.1, 0.3, 0.55, 0.65, 0.9}) EXPECT_LT(s.Evaluate(x), 1.2 + 1e-12) << x;
  // Odd in z: the drift points to the nearer pole on both sides.
  for (double x : {0.2, 0.6, 0.95}) EXPECT_DOUBLE_EQ(s.Evaluate(-x), -s.Evaluate(x));
  EXPECT_NEAR(s.conditions.diameter, 0.14, 0);
  EXPECT_NEAR(s.conditions.fill, 0.50, 0);
  EXPECT_NEAR(s.conditions.rpm, 10.0, 0);
  EXPECT_NEAR(s.conditions.particle_diameter, 0.002, 0);
}

TEST(Paper, ConeDriftIsTheSpheresMaximaOnALineInTheEquatorDiameter) {
  const report::PaperConeDrift& c = report::Paper().cone_drift;
  // Sec. IV: the maximum at z/w ~ 0.25; at D_e = 10 and 14 cm nearly the spheres' (Sec. III B:
  // 1.2 d at D = 14 cm, 1.8 times that at D = 10 cm); linear in D_e between.
  EXPECT_DOUBLE_EQ(c.z_over_w_max, 0.25);
  EXPECT_NEAR(c.MaximumAt(0.14), 1.2, 1e-12);
  EXPECT_NEAR(c.MaximumAt(0.14) / c.MaximumAt(0.10), 1.8, 1e-12);
  EXPECT_NEAR(c.MaximumAt(0.12), 0.5 * (c.MaximumAt(0.10) + c.MaximumAt(0.14)), 1e-12);
  EXPECT_NEAR((c.MaximumAt(0.14) - c.MaximumAt(0.10)) / 4.0, 0.1333, 1e-4);  // d per cm of D_e
  EXPECT_EQ(c.conditions.shape, "double-cone");
  EXPECT_DOUBLE_EQ(c.conditions.fill, 0.30);
  EXPECT_DOUBLE_EQ(c.conditions.rpm, 30.0);
  // A run's D_e inside the paper's 8-14 cm is the paper's condition; outside, the nearer end.
  EXPECT_DOUBLE_EQ(c.ConditionsAt(0.12).diameter, 0.12);
  EXPECT_DOUBLE_EQ(c.ConditionsAt(0.04).diameter, 0.08);
  EXPECT_DOUBLE_EQ(c.ConditionsAt(0.30).diameter, 0.14);
}

TEST(Paper, TableTwoAndTheReposeAngleAsPrinted) {
  const report::PaperValues& p = report::Paper();
  EXPECT_DOUBLE_EQ(p.repose.value, 23.0);
  EXPECT_DOUBLE_EQ(p.repose.conditions.fill, 0.30);
  EXPECT_DOUBLE_EQ(p.repose.conditions.rpm, 30.0);
  ASSERT_EQ(p.residence.size(), 8u);
  // Simulation 30 rpm, smooth and rough wall; experiment 2 rpm (the wide one).
  EXPECT_DOUBLE_EQ(p.residence[3].tau, 0.586);
  EXPECT_DOUBLE_EQ(p.residence[3].tau_fl_sd, 0.006);
  EXPECT_TRUE(p.residence[4].rough_wall);
  EXPECT_DOUBLE_EQ(p.residence[4].tau, 0.576);
  EXPECT_EQ(p.residence[6].method, "experiment");
  EXPECT_DOUBLE_EQ(p.residence[6].tau_sd, 0.071);
  EXPECT_THAT(p.band.center, ElementsAre(-0.0305, -0.0386, -0.0300, -0.0235));
}

report::TumblerInfo RunTumbler(double D, double fill, double rpm, double d) {
  report::TumblerInfo t;
  t.known = true;
  t.tumbler.shape = TumblerShape::kSphere;
  t.tumbler.diameter = D;
  t.fill = fill;
  t.rpm = rpm;
  t.particle_diameter = d;
  return t;
}

TEST(Paper, ConditionDifferencesNameEachDifferingKey) {
  const report::PaperConditions& c = report::Paper().drift.conditions;
  EXPECT_THAT(report::ConditionDifferences(c, RunTumbler(0.14, 0.50, 10.0, 0.002)), IsEmpty());
  EXPECT_THAT(report::ConditionDifferences(c, RunTumbler(0.1405, 0.502, 10.05, 0.002)), IsEmpty());  // < 1 %
  const auto diff = report::ConditionDifferences(c, RunTumbler(0.04, 0.30, 30.0, 0.002));
  ASSERT_EQ(diff.size(), 3u);
  EXPECT_THAT(diff[0], HasSubstr("D 4 cm vs the paper's 14 cm"));
  EXPECT_THAT(diff[1], HasSubstr("f 30 % vs the paper's 50 %"));
  EXPECT_THAT(diff[2], HasSubstr("30 rpm vs the paper's 10 rpm"));
  // Table II is given at several speeds: rpm is not a difference there.
  EXPECT_THAT(
      report::ConditionDifferences(report::Paper().residence_conditions, RunTumbler(0.14, 0.5, 30.0, 0.002), true),
      IsEmpty());
  report::TumblerInfo none;
  EXPECT_THAT(report::ConditionDifferences(c, none), ElementsAre(HasSubstr("unknown")));
}

}  // namespace
}  // namespace tumbler::testing
