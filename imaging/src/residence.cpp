#include "tumbler/imaging/residence.h"

#include <cmath>
#include <map>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"

namespace tumbler::imaging {

bool ResidenceFromSightingsOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(fps > 0) || !std::isfinite(fps)) return fail(fmt::format("residence: expected fps > 0, got {}", fps));
  if (!(omega != 0) || !std::isfinite(omega)) return fail("residence: expected a nonzero rotation rate (rad/s)");
  if (margin_frames < 1) return fail("residence: expected margin_frames >= 1");
  if (!(edge_px >= 0)) return fail("residence: expected edge_px >= 0");
  if (min_detections < 1) return fail("residence: expected min_detections >= 1");
  return true;
}

namespace {

// Could the camera see the tracer at (z, phi) on the wall?
bool Seen(const calibration::WallCamera& cam, double z, double phi, double edge) {
  const calibration::PixelHit h = cam.PixelFromWall(z, phi);
  if (!h.ok()) return false;
  const auto& k = cam.intrinsics();
  return h.pixel.x() >= edge && h.pixel.y() >= edge && h.pixel.x() <= k.width - 1 - edge &&
         h.pixel.y() <= k.height - 1 - edge;
}

}  // namespace

ResidenceFromSightings ResidenceFromSightingsOf(const std::vector<Sighting>& sightings, const PassesSummary& passes,
                                                const calibration::WallCamera& camera, double diameter,
                                                const ResidenceFromSightingsOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  const Tumbler sphere = Tumbler::Sphere(diameter);
  const double T = passes.period;
  auto cycle = [&](double z) { return T * TauOverT(sphere.Radius(z), passes.level) + passes.cycle_offset; };
  const double frame_turn = o.omega / o.fps;  // rad of rotation per frame
  const double ri = camera.shell().inner_radius;

  struct Ends {
    bool start = false, end = false;
  };
  std::vector<const Sighting*> s;
  std::vector<Ends> ends;
  for (const Sighting& si : sightings) {
    if (!si.wall_ok || si.detections < o.min_detections || std::abs(si.z) >= ri) continue;
    s.push_back(&si);
    const double half = 0.5 * static_cast<double>(si.last_frame - si.first_frame);
    const double phi_first = si.phi - frame_turn * half, phi_last = si.phi + frame_turn * half;
    Ends e;
    e.start = Seen(camera, si.z, phi_first - frame_turn * o.margin_frames, o.edge_px);
    e.end = Seen(camera, si.z, phi_last + frame_turn * o.margin_frames, o.edge_px);
    ends.push_back(e);
  }
  ResidenceFromSightings out;
  out.sightings = static_cast<int>(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (!ends[k].start || !ends[k].end) continue;
    ++out.complete;
    if (k + 1 >= s.size() || !ends[k + 1].start) continue;
    const Sighting& a = *s[k];
    const Sighting& b = *s[k + 1];
    const double c = 0.5 * (cycle(a.z) + cycle(b.z));
    if (!(c > 0) || std::lround((b.t_mid - a.t_mid) / c) != 1) continue;
    ++out.next_cycle;
    ResidenceRow r;
    r.tau_over_T = static_cast<double>(a.last_frame - a.first_frame + 1) / o.fps / T;
    r.tau_fl_over_T = static_cast<double>(b.first_frame - a.last_frame - 1) / o.fps / T;
    r.cycle_over_T = static_cast<double>(b.first_frame - a.first_frame) / o.fps / T;
    r.z = a.z;
    r.t_begin = static_cast<double>(a.first_frame) / o.fps;
    r.id = o.tracer_id;
    out.rows.push_back(r);
  }
  return out;
}

ResidenceFromSightings ResidenceOfEachTracer(const std::vector<Sighting>& sightings, const PassesSummary& passes,
                                             const calibration::WallCamera& camera, double diameter,
                                             const ResidenceFromSightingsOptions& options) {
  std::map<std::int64_t, std::vector<Sighting>> by_id;
  for (const Sighting& s : sightings) by_id[s.id].push_back(s);
  ResidenceFromSightings out;
  for (const auto& [id, list] : by_id) {
    ResidenceFromSightingsOptions o = options;
    o.tracer_id = id;
    const ResidenceFromSightings r = ResidenceFromSightingsOf(list, passes, camera, diameter, o);
    out.rows.insert(out.rows.end(), r.rows.begin(), r.rows.end());
    out.sightings += r.sightings;
    out.complete += r.complete;
    out.next_cycle += r.next_cycle;
  }
  return out;
}

ObservationTable ResidenceTable(const ResidenceFromSightings& r) {
  ObservationTable t;
  t.name = tables::kResidence;
  using R = ResidenceRow;
  t.AddColumn("tau_over_T", "1", r.rows, [](const R& row) { return row.tau_over_T; });
  t.AddColumn("tau_fl_over_T", "1", r.rows, [](const R& row) { return row.tau_fl_over_T; });
  t.AddColumn("z", "m", r.rows, [](const R& row) { return row.z; });
  t.AddColumn("t_begin", "s", r.rows, [](const R& row) { return row.t_begin; });
  t.AddColumn("cycle_over_T", "1", r.rows, [](const R& row) { return row.cycle_over_T; });
  t.AddColumn("id", "1", r.rows, [](const R& row) { return row.id; });
  t.attributes["source"] = "experiment: tracer sightings (imaging/residence.h)";
  t.attributes["method"] = "wall";
  t.attributes["sightings"] = fmt::format("{}", r.sightings);
  t.attributes["complete"] = fmt::format("{}", r.complete);
  t.attributes["next_cycle"] = fmt::format("{}", r.next_cycle);
  return t;
}

}  // namespace tumbler::imaging
