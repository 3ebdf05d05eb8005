#include "tumbler/imaging/passes.h"

#include <cmath>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/units.h"

namespace tumbler::imaging {

const char* ToString(CycleSource source) {
  switch (source) {
    case CycleSource::kEstimate:
      return "estimate";
    case CycleSource::kGiven:
      return "given";
    case CycleSource::kGeometry:
      return "geometry";
  }
  return "?";
}

bool ComputePassesOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(rpm > 0) || !std::isfinite(rpm)) return fail(fmt::format("--rpm: expected a speed > 0 (rev/min), got {}", rpm));
  if (!(diameter > 0) || !std::isfinite(diameter))
    return fail(fmt::format("diameter: expected > 0 (m), got {}", diameter));
  if (!(fill > 0 && fill < 1)) return fail(fmt::format("--fill: expected a fraction in (0, 1), got {}", fill));
  if (max_passes < 1) return fail(fmt::format("max_passes: expected >= 1, got {}", max_passes));
  if (!std::isfinite(cycle_offset)) return fail("cycle offset: expected a finite time (s)");
  if (!(window > 0 && window < 0.5)) return fail(fmt::format("window: expected (0, 0.5), got {}", window));
  if (cycle == CycleSource::kEstimate) {
    core::CycleFitOptions f = cycle_fit;
    f.max_passes = max_passes;
    if (!f.IsValid(why)) return false;
  }
  return true;
}

namespace {

struct Geometry {
  double level = 0.0, period = 0.0;
  Tumbler sphere;
  double Tau(double z) const { return period * TauOverT(sphere.Radius(z), level); }
};

Geometry GeometryOf(const ComputePassesOptions& o) {
  Geometry g{0.0, units::RpmToPeriod(o.rpm), Tumbler::Sphere(o.diameter)};
  g.level = FreeSurfaceLevel(g.sphere, o.fill);
  return g;
}

// Consecutive pairs of wall-mapped sightings: the interval and the mean geometric stay at their z.
void Intervals(const std::vector<Sighting>& sightings, const Geometry& g, std::vector<const Sighting*>* mapped,
               std::vector<double>* dt, std::vector<double>* tg) {
  std::vector<const Sighting*> m;
  for (const Sighting& s : sightings)
    if (s.wall_ok) m.push_back(&s);
  for (std::size_t k = 1; k < m.size(); ++k) {
    dt->push_back(m[k]->t_mid - m[k - 1]->t_mid);
    tg->push_back(0.5 * (g.Tau(m[k - 1]->z) + g.Tau(m[k]->z)));
  }
  if (mapped) *mapped = std::move(m);
}

core::CycleFitOptions FitOptions(const ComputePassesOptions& o) {
  core::CycleFitOptions f = o.cycle_fit;
  f.max_passes = o.max_passes;
  f.window = o.window;
  return f;
}

}  // namespace

double GeometricStay(const ComputePassesOptions& o, double z) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  return GeometryOf(o).Tau(z);
}

core::CycleFit FitCycleToSightings(const std::vector<const std::vector<Sighting>*>& tracers,
                                   const ComputePassesOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  const Geometry g = GeometryOf(o);
  std::vector<double> dt, tg;
  for (const std::vector<Sighting>* s : tracers)
    if (s) Intervals(*s, g, nullptr, &dt, &tg);
  return core::FitCycleOffset(dt, tg, g.period, FitOptions(o));
}

PassesSummary ComputePasses(const std::vector<Sighting>& sightings, const ComputePassesOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  const Geometry g = GeometryOf(o);
  PassesSummary out;
  out.level = g.level;
  out.period = g.period;
  auto tau = [&](double z) { return g.Tau(z); };
  std::vector<const Sighting*> mapped;
  std::vector<double> dt, tg;
  Intervals(sightings, g, &mapped, &dt, &tg);

  out.cycle_source = o.cycle;
  out.cycle_origin = o.cycle_origin;
  out.cycle_offset = o.cycle == CycleSource::kGiven ? o.cycle_offset : 0.0;
  if (o.cycle == CycleSource::kEstimate) {
    const core::CycleFit fit = core::FitCycleOffset(dt, tg, out.period, FitOptions(o));
    if (fit.ok) {
      out.cycle_offset = fit.offset;
      out.cycle_origin =
          fmt::format("fitted to {} sighting intervals{}", fit.pairs, fit.doubled ? " (" + fit.note + ")" : "");
    } else {
      out.cycle_source = CycleSource::kGeometry;
      out.cycle_origin = "no estimate (" + fit.note + "): the geometric stay alone";
    }
  }
  out.cycle_equator = tau(0.0) + out.cycle_offset;
  out.integer_fraction = core::IntegerFraction(dt, tg, out.cycle_offset, o.window, o.max_passes, &out.fraction_pairs);

  for (std::size_t k = 1; k < mapped.size(); ++k) {
    const Sighting& a = *mapped[k - 1];
    const Sighting& b = *mapped[k];
    ++out.pairs;
    const double c = tg[k - 1] + out.cycle_offset;
    const double cycles = c > 0 ? dt[k - 1] / c : 0.0;
    const long n = std::lround(cycles);
    if (n < 1) {
      ++out.same_pass;
    } else if (n > o.max_passes) {
      ++out.beyond_max;
    } else {
      Pass p;
      p.z = a.z;
      p.dz = (b.z - a.z) / static_cast<double>(n);
      p.n_passes = static_cast<int>(n);
      p.t_first = a.t_mid;
      p.t_second = b.t_mid;
      p.cycles = cycles;
      p.id = o.tracer_id;
      out.passes.push_back(p);
    }
  }
  return out;
}

ObservationTable PassesTable(const std::vector<Pass>& passes) {
  ObservationTable t;
  t.name = tables::kPasses;
  t.AddColumn("z", "m", passes, [](const Pass& p) { return p.z; });
  t.AddColumn("dz", "m", passes, [](const Pass& p) { return p.dz; });
  t.AddColumn("n_passes", "1", passes, [](const Pass& p) { return p.n_passes; });
  t.AddColumn("t_first", "s", passes, [](const Pass& p) { return p.t_first; });
  t.AddColumn("t_second", "s", passes, [](const Pass& p) { return p.t_second; });
  t.AddColumn("id", "1", passes, [](const Pass& p) { return p.id; });
  t.AddColumn("cycles", "1", passes, [](const Pass& p) { return p.cycles; });
  return t;
}

namespace {
constexpr const char* kNoWallPoint =
    "this pixel maps to no wall point (wall_ok = False: outside the shell's visible part, or no wall camera given)";
}  // namespace

ObservationTable DetectionsTable(const std::vector<Detection>& dets) {
  ObservationTable t;
  t.name = tables::kDetections;
  using D = Detection;
  t.AddColumn("frame", "1", dets, [](const D& d) { return d.frame; });
  t.AddColumn("x", "px", dets, [](const D& d) { return d.x; });
  t.AddColumn("y", "px", dets, [](const D& d) { return d.y; });
  t.AddColumn("area", "px+2", dets, [](const D& d) { return d.area; });
  t.AddColumn("amplitude", "1", dets, [](const D& d) { return d.amplitude; });
  t.AddColumn("wall_ok", "", dets, [](const D& d) { return d.wall_ok; });
  t.AddColumn("z", "m", dets, [](const D& d) { return d.wall_ok ? d.z : std::nan(""); }).nan_meaning = kNoWallPoint;
  t.AddColumn("phi", "rad", dets, [](const D& d) { return d.wall_ok ? d.phi : std::nan(""); }).nan_meaning =
      kNoWallPoint;
  t.AddColumn("id", "1", dets, [](const D& d) { return d.id; });
  return t;
}

ObservationTable SightingsTable(const std::vector<Sighting>& ss) {
  ObservationTable t;
  t.name = tables::kSightings;
  using S = Sighting;
  t.AddColumn("first_frame", "1", ss, [](const S& s) { return s.first_frame; });
  t.AddColumn("last_frame", "1", ss, [](const S& s) { return s.last_frame; });
  t.AddColumn("x", "px", ss, [](const S& s) { return s.x; });
  t.AddColumn("y", "px", ss, [](const S& s) { return s.y; });
  t.AddColumn("detections", "1", ss, [](const S& s) { return s.detections; });
  t.AddColumn("vx", "px frame-1", ss, [](const S& s) { return s.vx; });
  t.AddColumn("vy", "px frame-1", ss, [](const S& s) { return s.vy; });
  t.AddColumn("t_mid", "s", ss, [](const S& s) { return s.t_mid; });
  t.AddColumn("wall_ok", "", ss, [](const S& s) { return s.wall_ok; });
  t.AddColumn("z", "m", ss, [](const S& s) { return s.wall_ok ? s.z : std::nan(""); }).nan_meaning = kNoWallPoint;
  t.AddColumn("phi", "rad", ss, [](const S& s) { return s.wall_ok ? s.phi : std::nan(""); }).nan_meaning = kNoWallPoint;
  t.AddColumn("id", "1", ss, [](const S& s) { return s.id; });
  return t;
}

}  // namespace tumbler::imaging
