#pragma once
// The paper's values the report can draw beside a run, in one place (report/src/paper_values.cpp):
// Zaman et al., "Slow axial drift in three-dimensional granular tumbler flow", PRE 88, 012208
// (2013). Each comes with the conditions it was measured under, so the report can say when a
// run's tumbler differs from them.
#include <string>
#include <vector>

#include "tumbler/report/compare.h"

namespace tumbler::report {

// The tumbler and beads a paper value belongs to (SI; 0 = not stated).
struct PaperConditions {
  std::string shape = "sphere";
  double diameter = 0.0;           // m
  double fill = 0.0;               // 1
  double rpm = 0.0;                // rev/min
  double particle_diameter = 0.0;  // d, m
  std::string Describe() const;    // "sphere D = 14 cm, f = 50 %, 10 rpm, d = 2 mm"
};

// Fig. 8a: mean axial surface drift per pass of the simulation, as the text describes it
// (dz/d = 0 at the equator, a maximum of about 1.2 at z/w ~ 0.6, about -0.2 near the pole):
// the cubic through those points, odd in z. A digitised sketch, not data.
struct PaperDriftSketch {
  PaperConditions conditions;
  std::string source;             // where in the paper
  double c1 = 0, c2 = 0, c3 = 0;  // dz/d = sign(x) (c1 |x| + c2 x^2 + c3 |x|^3), x = z/w
  double Evaluate(double z_over_w) const;
};

// Sec. IV and Fig. 10: the double cones' surface drift as the text states it (D_p = 2.5 cm,
// 2W = 15 cm, f = 30 %, 30 rpm, d = 2 mm, rough wall): 0 at the equator, the maximum at
// z/w ~ 0.25, dz_max linear in D_e and "nearly the same as for the spheres" of the same
// diameter at D_e = 10 and 14 cm, whose maxima are 1.2 d (D = 14 cm) and 1.2 / 1.8 d (D = 10 cm,
// Sec. III B's ratio). Points from the text, not data: the figure's own values are not printed.
struct PaperConeDrift {
  PaperConditions conditions;  // diameter: the equator diameter D_e (0: the cones' range)
  std::string source;
  double z_over_w_max = 0.0;                 // where the maximum sits
  double low_diameter = 0.0, low_max = 0.0;  // D_e (m) and dz_max/d at the line's ends
  double high_diameter = 0.0, high_max = 0.0;
  double min_diameter = 0.0, max_diameter = 0.0;  // the D_e the paper simulated (m)
  // dz_max/d at equator diameter D_e (m): the line through the two ends (Fig. 10's inset).
  double MaximumAt(double equator_diameter) const;
  // The conditions of the value at a run's D_e: the run's own D_e inside the paper's range,
  // the nearer end outside it (so the difference is named).
  PaperConditions ConditionsAt(double equator_diameter) const;
};

// A single value with its conditions (the dynamic angle of repose).
struct PaperValue {
  PaperConditions conditions;
  std::string source;
  double value = 0.0;
  std::string unit;
};

// One row of Table II: tau/T and tau_fl/T of a d = 3 mm tracer at the wall.
struct PaperResidenceRow {
  std::string method;  // "simulation" | "experiment"
  double rpm = 0.0;
  bool rough_wall = false;
  double tau = 0.0, tau_sd = 0.0;        // tau/T +- sigma
  double tau_fl = 0.0, tau_fl_sd = 0.0;  // tau_fl/T +- sigma
};

// Sec. II, Fig. 5: band centres on the free surface vs rotations (experiment).
struct PaperBand {
  PaperConditions conditions;
  std::string source;
  std::vector<double> rotations;
  std::vector<double> center;  // m
};

struct PaperValues {
  std::string citation;                  // the paper
  PaperDriftSketch drift;                // spheres (Fig. 8a)
  PaperConeDrift cone_drift;             // double cones (Fig. 10)
  PaperValue repose;                     // 23 deg
  PaperConditions residence_conditions;  // Table II's tumbler (rpm per row)
  std::string residence_source;
  std::vector<PaperResidenceRow> residence;
  PaperBand band;
};

const PaperValues& Paper();

// How a run's tumbler differs from the paper's conditions, one item per difference (shape,
// diameter, fill, rpm, d; each within 1 %), e.g. "D 4 cm vs the paper's 14 cm". Empty when
// they agree. A condition the paper does not state (0) or the run does not give is named as
// unknown. `ignore_rpm`: for values given at several speeds (Table II).
std::vector<std::string> ConditionDifferences(const PaperConditions& paper, const TumblerInfo& run,
                                              bool ignore_rpm = false);

}  // namespace tumbler::report
