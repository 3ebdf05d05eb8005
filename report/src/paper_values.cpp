// The paper's values (report/include/tumbler/report/paper.h): Zaman, Umbanhowar, Ottino,
// Lueptow, Phys. Rev. E 88, 012208 (2013), "Slow axial drift in three-dimensional granular
// tumbler flow". Every number below is copied from the paper's text or Table II.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "tumbler/report/paper.h"

namespace tumbler::report {
namespace {

PaperValues Make() {
  PaperValues p;
  p.citation = "Zaman et al., PRE 88, 012208 (2013)";

  // Fig. 8a and Sec. III B: "zero at the equator, increases to a maximum of about 1.2 d at
  // z/w ~ 0.6, and then decreases to -0.2 d" near the pole; D = 14 cm, f = 50 %, 10 rpm, d = 2 mm.
  // The cubic c1 x + c2 x^2 + c3 x^3 with p(0.6) = 1.2, p'(0.6) = 0, p(1) = -0.2.
  p.drift.conditions = {"sphere", 0.14, 0.50, 10.0, 0.002};
  p.drift.source = "Fig. 8a (digitised sketch of the text's description, not data)";
  p.drift.c1 = 2.05;
  p.drift.c2 = 19.0 / 6.0;
  p.drift.c3 = -65.0 / 12.0;

  // Sec. IV (Fig. 10): "the location of the peak ... occurs closer to the equator in the double
  // cones (z/w ~ 0.25)", "dz_max increases linearly with D_e", and for D_e = 10 and 14 cm "is
  // nearly the same as for the spheres with corresponding D": 1.2 d at 14 cm (Sec. III B) and
  // 1.2 / 1.8 d at 10 cm (Sec. III B: "1.8 times that in the D = 10 cm simulation").
  p.cone_drift.conditions = {"double-cone", 0.0, 0.30, 30.0, 0.002};
  p.cone_drift.source = "Fig. 10 (the text's statements, not data; D_p 2.5 cm, 2W 15 cm)";
  p.cone_drift.z_over_w_max = 0.25;
  p.cone_drift.low_diameter = 0.10;
  p.cone_drift.low_max = 1.2 / 1.8;
  p.cone_drift.high_diameter = 0.14;
  p.cone_drift.high_max = 1.2;
  p.cone_drift.min_diameter = 0.08;
  p.cone_drift.max_diameter = 0.14;

  // Sec. III A (Fig. 7 discussion): "the 23 deg repose angle of the tumbling particles";
  // D = 14 cm, f = 30 %, d = 2 mm, 30 rpm.
  p.repose.conditions = {"sphere", 0.14, 0.30, 30.0, 0.002};
  p.repose.source = "Sec. III A, Fig. 7";
  p.repose.value = 23.0;
  p.repose.unit = "deg";

  // Table II: d = 3 mm tracer in a bed of d = 2 mm beads, D = 14 cm, f = 50 %.
  p.residence_conditions = {"sphere", 0.14, 0.50, 0.0, 0.002};
  p.residence_source = "Table II (d = 3 mm tracer)";
  p.residence = {
      {"simulation", 3, false, 0.537, 0.006, 0.066, 0.007},  {"simulation", 5, false, 0.536, 0.006, 0.072, 0.007},
      {"simulation", 15, false, 0.556, 0.005, 0.101, 0.005}, {"simulation", 30, false, 0.586, 0.009, 0.129, 0.006},
      {"simulation", 30, true, 0.576, 0.009, 0.128, 0.005},  {"experiment", 1, false, 0.535, 0.009, 0.066, 0.007},
      {"experiment", 2, false, 0.531, 0.071, 0.065, 0.015},  {"experiment", 3, false, 0.540, 0.023, 0.072, 0.014},
  };

  // Sec. II (Fig. 5): band centres z = -3.05, -3.86, -3.00, -2.35 cm after 0, 4, 10, 25
  // rotations; D = 14 cm, f = 30 %, d = 1 mm, 5 rpm.
  p.band.conditions = {"sphere", 0.14, 0.30, 5.0, 0.00102};
  p.band.source = "Sec. II, Fig. 5 (experiment)";
  p.band.rotations = {0, 4, 10, 25};
  p.band.center = {-0.0305, -0.0386, -0.0300, -0.0235};
  return p;
}

std::string Cm(double m) { return fmt::format("{:.3g} cm", m * 100.0); }

}  // namespace

const PaperValues& Paper() {
  static const PaperValues values = Make();
  return values;
}

double PaperDriftSketch::Evaluate(double x) const {
  const double a = std::abs(x);
  const double y = c1 * a + c2 * a * a + c3 * a * a * a;
  return x < 0 ? -y : y;
}

double PaperConeDrift::MaximumAt(double equator_diameter) const {
  const double slope = (high_max - low_max) / (high_diameter - low_diameter);
  return low_max + slope * (equator_diameter - low_diameter);
}

PaperConditions PaperConeDrift::ConditionsAt(double equator_diameter) const {
  PaperConditions c = conditions;
  c.diameter = std::clamp(equator_diameter, min_diameter, max_diameter);
  return c;
}

std::string PaperConditions::Describe() const {
  std::string s = shape;
  if (diameter > 0) s += (shape == "double-cone" ? " D_e = " : " D = ") + Cm(diameter);
  if (fill > 0) s += fmt::format(", f = {:.3g} %", fill * 100.0);
  if (rpm > 0) s += fmt::format(", {:.3g} rpm", rpm);
  if (particle_diameter > 0) s += fmt::format(", d = {:.3g} mm", particle_diameter * 1e3);
  return s;
}

std::vector<std::string> ConditionDifferences(const PaperConditions& paper, const TumblerInfo& run, bool ignore_rpm) {
  std::vector<std::string> out;
  if (!run.known) {
    out.push_back("the run's tumbler is unknown (no /meta tumbler keys)");
    return out;
  }
  auto differ = [](double a, double b) { return std::abs(a - b) > 0.01 * std::max(std::abs(a), std::abs(b)); };
  const std::string shape = ToString(run.tumbler.shape);
  if (shape != paper.shape) out.push_back("shape " + shape + " vs the paper's " + paper.shape);
  if (paper.diameter > 0) {
    const double d =
        run.tumbler.shape == TumblerShape::kDoubleCone ? run.tumbler.equator_diameter : run.tumbler.diameter;
    if (differ(d, paper.diameter)) out.push_back("D " + Cm(d) + " vs the paper's " + Cm(paper.diameter));
  }
  if (paper.fill > 0 && differ(run.fill, paper.fill)) {
    out.push_back(fmt::format("f {:.3g} % vs the paper's {:.3g} %", run.fill * 100, paper.fill * 100));
  }
  if (!ignore_rpm && paper.rpm > 0) {
    if (!(run.rpm > 0)) {
      out.push_back(fmt::format("rpm unknown vs the paper's {:.3g} rpm", paper.rpm));
    } else if (differ(run.rpm, paper.rpm)) {
      out.push_back(fmt::format("{:.3g} rpm vs the paper's {:.3g} rpm", run.rpm, paper.rpm));
    }
  }
  if (paper.particle_diameter > 0) {
    if (!(run.particle_diameter > 0)) {
      out.push_back(fmt::format("d unknown vs the paper's {:.3g} mm", paper.particle_diameter * 1e3));
    } else if (differ(run.particle_diameter, paper.particle_diameter)) {
      out.push_back(fmt::format("d {:.3g} mm vs the paper's {:.3g} mm", run.particle_diameter * 1e3,
                                paper.particle_diameter * 1e3));
    }
  }
  return out;
}

}  // namespace tumbler::report
