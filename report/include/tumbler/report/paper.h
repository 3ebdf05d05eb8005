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
  std::string citation;  // the paper
  PaperDriftSketch drift;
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
