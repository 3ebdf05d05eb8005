#include "tumbler/imaging/passes.h"

#include <cmath>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/units.h"

namespace tumbler::imaging {

bool PassOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(rpm > 0) || !std::isfinite(rpm)) return fail(fmt::format("--rpm: expected a speed > 0 (rev/min), got {}", rpm));
  if (!(diameter > 0) || !std::isfinite(diameter)) return fail(fmt::format("diameter: expected > 0 (m), got {}", diameter));
  if (!(fill > 0 && fill < 1)) return fail(fmt::format("--fill: expected a fraction in (0, 1), got {}", fill));
  if (max_passes < 1) return fail(fmt::format("max_passes: expected >= 1, got {}", max_passes));
  return true;
}

PassesSummary ComputePasses(const std::vector<Sighting>& sightings, const PassOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  const Tumbler sphere = Tumbler::Sphere(o.diameter);
  FreeSurfaceOptions fo;
  fo.fill = o.fill;
  fo.points = 2;
  const FreeSurface surface = SolveFreeSurface(sphere, fo);
  PassesSummary out;
  out.level = surface.level;
  out.period = units::RpmToPeriod(o.rpm);
  auto tau = [&](double z) { return out.period * TauOverT(sphere.Radius(z), surface.level); };
  const Sighting* prev = nullptr;
  for (const Sighting& s : sightings) {
    if (!s.wall_ok) continue;
    if (prev) {
      ++out.pairs;
      const double t = 0.5 * (tau(prev->z) + tau(s.z));
      const double cycles = t > 0 ? (s.t_mid - prev->t_mid) / t : 0.0;
      const long n = std::lround(cycles);
      if (n < 1) {
        ++out.same_pass;
      } else if (n > o.max_passes) {
        ++out.beyond_max;
      } else {
        Pass p;
        p.z = prev->z;
        p.dz = (s.z - prev->z) / static_cast<double>(n);
        p.n_passes = static_cast<int>(n);
        p.t_first = prev->t_mid;
        p.t_second = s.t_mid;
        p.cycles = cycles;
        p.id = o.tracer_id;
        out.passes.push_back(p);
      }
    }
    prev = &s;
  }
  return out;
}

ObservationTable PassesTable(const std::vector<Pass>& passes) {
  ObservationTable t;
  t.name = tables::kPasses;
  std::vector<double> z, dz, t1, t2, cyc;
  std::vector<std::int64_t> n, id;
  for (const Pass& p : passes) {
    z.push_back(p.z);
    dz.push_back(p.dz);
    n.push_back(p.n_passes);
    t1.push_back(p.t_first);
    t2.push_back(p.t_second);
    id.push_back(p.id);
    cyc.push_back(p.cycles);
  }
  t.AddReal("z", "m", z);
  t.AddReal("dz", "m", dz);
  t.AddInteger("n_passes", "1", n);
  t.AddReal("t_first", "s", t1);
  t.AddReal("t_second", "s", t2);
  t.AddInteger("id", "1", id);
  t.AddReal("cycles", "1", cyc);
  return t;
}

ObservationTable DetectionsTable(const std::vector<Detection>& dets) {
  ObservationTable t;
  t.name = tables::kDetections;
  std::vector<std::int64_t> frame, wall, id;
  std::vector<double> x, y, area, amp, z, phi;
  for (const Detection& d : dets) {
    frame.push_back(d.frame);
    id.push_back(d.id);
    x.push_back(d.x);
    y.push_back(d.y);
    area.push_back(d.area);
    amp.push_back(d.amplitude);
    wall.push_back(d.wall_ok ? 1 : 0);
    z.push_back(d.wall_ok ? d.z : std::nan(""));
    phi.push_back(d.wall_ok ? d.phi : std::nan(""));
  }
  t.AddInteger("frame", "1", frame);
  t.AddReal("x", "px", x);
  t.AddReal("y", "px", y);
  t.AddReal("area", "px^2", area);
  t.AddReal("amplitude", "1", amp);
  t.AddInteger("wall_ok", "1", wall);
  t.AddReal("z", "m", z);
  t.AddReal("phi", "rad", phi);
  t.AddInteger("id", "1", id);
  return t;
}

ObservationTable SightingsTable(const std::vector<Sighting>& ss) {
  ObservationTable t;
  t.name = tables::kSightings;
  std::vector<std::int64_t> f1, f2, nd, wall, id;
  std::vector<double> x, y, vx, vy, tm, z, phi;
  for (const Sighting& s : ss) {
    id.push_back(s.id);
    f1.push_back(s.first_frame);
    f2.push_back(s.last_frame);
    nd.push_back(s.detections);
    x.push_back(s.x);
    y.push_back(s.y);
    vx.push_back(s.vx);
    vy.push_back(s.vy);
    tm.push_back(s.t_mid);
    wall.push_back(s.wall_ok ? 1 : 0);
    z.push_back(s.wall_ok ? s.z : std::nan(""));
    phi.push_back(s.wall_ok ? s.phi : std::nan(""));
  }
  t.AddInteger("first_frame", "1", f1);
  t.AddInteger("last_frame", "1", f2);
  t.AddReal("x", "px", x);
  t.AddReal("y", "px", y);
  t.AddInteger("detections", "1", nd);
  t.AddReal("vx", "px/frame", vx);
  t.AddReal("vy", "px/frame", vy);
  t.AddReal("t_mid", "s", tm);
  t.AddInteger("wall_ok", "1", wall);
  t.AddReal("z", "m", z);
  t.AddReal("phi", "rad", phi);
  t.AddInteger("id", "1", id);
  return t;
}

}  // namespace tumbler::imaging
