// `tumbler track VIDEO [--tracer-color R,G,B ...] [--calib CALIB.json] [--wall-camera WALLCAM.json]
//  [--rpm RPM --fill F [--cycle S|estimate|geometry | --cycle-from RUN.h5]] [--fps FPS]
//  -o TRACKS.h5 --json`: the tracer at the wall (paper Sec. IV B): detections -> sightings ->
// (with a wall camera) z on the wall -> (with rpm, fill) passes and residence times, for each of
// up to 8 tracers of distinct colours (tracer id = index of its colour). Passes are counted from
// the cycle tau + tau_fl (imaging/passes.h): fitted to the sighting intervals of all tracers
// (default), given in seconds, taken from a matched simulation's residence table, or the
// geometric stay alone.
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/cycle.h"
#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/outputs.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/core/units.h"
#include "tumbler/imaging/residence.h"
#include "tumbler/imaging/track_store.h"
#include "tumbler/imaging/tracker.h"

namespace tumbler::app {
namespace {

struct TrackArgs {
  std::string video;
  std::vector<std::string> tracer_colors;  // R,G,B per tracer (repeatable); empty = find them
  std::string calib;
  std::string wall_camera;
  double rpm = 0.0;
  double fill = 0.0;
  double diameter = 0.0;
  double particle_diameter = 0.0;  // m; 0 = not given
  double tracer_diameter = 0.0;    // m; 0 = the particle diameter
  double fps = 0.0;
  std::string method = "disk";
  double min_radius = 3.0;
  double max_radius = 30.0;
  int max_passes = 6;
  std::string cycle = "estimate";  // S (seconds, the cycle at the equator) | estimate | geometry
  std::string cycle_from;          // RUN.h5 with a residence table
  std::string output;
};

// --cycle / --cycle-from -> the passes' cycle (imaging/passes.h).
void ResolveCycle(const TrackArgs& a, imaging::ComputePassesOptions* po) {
  const double T = units::RpmToPeriod(po->rpm);
  if (!a.cycle_from.empty()) {
    if (a.cycle != "estimate") throw InputError("--cycle and --cycle-from: give one of them");
    const StoreReader run(a.cycle_from);
    if (!run.has_table(tables::kResidence))
      throw InputError(a.cycle_from +
                       ": /observations/residence: no such table (run the simulation with [observe] "
                       "residence = true, or `tumbler observe --residence`)");
    const std::optional<TumblerKeys> keys = ReadTumblerKeys(run.meta());
    if (!keys || !(keys->fill > 0 && keys->fill < 1))
      throw InputError(a.cycle_from + ": /meta: no tumbler keys (tumbler.shape, tumbler.fill): not a tumbler run");
    const Tumbler t(keys->tumbler);
    const core::ResidenceCycle rc =
        core::CycleFromResidence(run.ReadTable(tables::kResidence), t, FreeSurfaceLevel(t, keys->fill));
    if (!rc.ok) throw InputError(a.cycle_from + ": /observations/residence: " + rc.note);
    po->cycle = imaging::CycleSource::kGiven;
    po->cycle_offset = rc.offset_over_T * T;
    po->cycle_origin = fmt::format("simulation {}: {} cycles of its tracer, (cycle - tau_geom)/T = {:.4f} +- {:.4f}",
                                   a.cycle_from, rc.cycles, rc.offset_over_T, rc.se_over_T);
    return;
  }
  if (a.cycle == "estimate") {
    po->cycle = imaging::CycleSource::kEstimate;
  } else if (a.cycle == "geometry") {
    po->cycle = imaging::CycleSource::kGeometry;
  } else {
    double c = 0;
    std::size_t used = 0;
    try {
      c = std::stod(a.cycle, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != a.cycle.size() || !(c > 0) || !std::isfinite(c))
      throw InputError(
          fmt::format("--cycle: expected a cycle time > 0 s, 'estimate' or 'geometry', got '{}'", a.cycle));
    po->cycle = imaging::CycleSource::kGiven;
    po->cycle_offset = c - imaging::GeometricStay(*po, 0.0);
    po->cycle_origin = fmt::format("--cycle {} s", a.cycle);
  }
}

std::array<double, 3> ParseColor(const std::string& s) {
  std::array<double, 3> c{};
  std::stringstream ss(s);
  std::string item;
  int n = 0;
  while (std::getline(ss, item, ',')) {
    if (n >= 3) break;
    try {
      std::size_t used = 0;
      c[n] = std::stod(item, &used);
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError(fmt::format("--tracer-color: expected R,G,B (three numbers 0..255), got '{}'", s));
    }
    ++n;
  }
  if (n != 3 || std::getline(ss, item, ','))
    throw InputError(fmt::format("--tracer-color: expected R,G,B (three numbers 0..255), got '{}'", s));
  for (double v : c)
    if (!(v >= 0 && v <= 255))
      throw InputError(fmt::format("--tracer-color: each of R,G,B must be in 0..255, got '{}'", s));
  return c;
}

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The tracker, camera and pass options from the command line; the camera model's text and
// file for /meta.
imaging::TrackRunOptions TrackOptionsOf(const TrackArgs& a, std::string* source_text, std::string* source_name) {
  imaging::TrackRunOptions run;
  imaging::TrackerOptions& to = run.tracker;
  for (const std::string& c : a.tracer_colors) to.tracer_colors.push_back(ParseColor(c));
  if (!imaging::ParseLocalizeMethod(a.method, &to.localize.method))
    throw InputError(fmt::format("--method: expected disk, centroid, gaussian or radial-symmetry, got '{}'", a.method));
  to.localize.half_window = 0;
  to.min_radius = a.min_radius;
  to.max_radius = a.max_radius;
  std::string why;
  if (!to.IsValid(&why)) throw InputError(why);
  if (!a.wall_camera.empty()) {
    calibration::WallCamera cam = calibration::LoadWallCamera(a.wall_camera);
    if (!a.calib.empty()) cam.set_intrinsics(calibration::LoadIntrinsics(a.calib));
    run.wall_camera = cam;
    // The tracer's own size sets its image's perspective offset (0, neither given: detections
    // stay the image centroids).
    run.bead_diameter = a.tracer_diameter > 0 ? a.tracer_diameter : a.particle_diameter;
    *source_text = calibration::WallCameraToJson(cam);
    *source_name = a.wall_camera;
  } else if (!a.calib.empty()) {
    calibration::LoadIntrinsics(a.calib);  // validated; without a pose there is no wall mapping
    *source_text = Slurp(a.calib);
    *source_name = a.calib;
  }
  if (a.tracer_diameter > 0 && !run.wall_camera)
    throw InputError("--tracer-diameter: the perspective correction needs --wall-camera WALLCAM.json");
  if (a.rpm != 0 || a.fill != 0) {
    if (!run.wall_camera)
      throw InputError("--rpm/--fill: passes need --wall-camera WALLCAM.json to map sightings to z");
    imaging::ComputePassesOptions po;
    po.rpm = a.rpm;
    po.fill = a.fill;
    po.diameter = a.diameter > 0 ? a.diameter : 2 * run.wall_camera->shell().inner_radius;
    po.max_passes = a.max_passes;
    if (!po.IsValid(&why)) throw InputError(why);
    ResolveCycle(a, &po);
    if (!po.IsValid(&why)) throw InputError(why);
    run.passes = po;
  } else if (!a.cycle_from.empty() || a.cycle != "estimate") {
    throw InputError("--cycle/--cycle-from: passes need --rpm and --fill");
  }
  return run;
}

// --json: the run's counts, every detection, sighting and pass, the cycle and residence.
nlohmann::json TrackJson(const TrackArgs& a, const imaging::TrackRunOptions& run, const imaging::TrackResult& r,
                         const std::optional<imaging::ResidenceFromSightings>& residence) {
  const imaging::TrackerOptions& to = run.tracker;
  nlohmann::json j;
  j["fps"] = r.fps;
  j["frames"] = r.frames;
  j["method"] = imaging::ToString(to.localize.method);
  j["tracer"] = {{"found", r.tracer_found},
                 {"source", !r.tracer_found ? "none" : (r.tracer_color_auto ? "auto" : "given")}};
  if (r.tracer_found) j["tracer"]["color"] = {r.tracers[0].rgb[0], r.tracers[0].rgb[1], r.tracers[0].rgb[2]};
  nlohmann::json tracers = nlohmann::json::array();
  for (const auto& t : r.tracers)
    tracers.push_back({{"id", t.id},
                       {"color", {t.rgb[0], t.rgb[1], t.rgb[2]}},
                       {"detections", t.detections},
                       {"sightings", t.sightings},
                       {"passes", t.passes}});
  j["tracers"] = tracers;
  j["chroma_noise"] = r.chroma_noise;
  j["wall_mapping"] = run.wall_camera.has_value();
  // m: the disk whose curved-wall perspective each detection was corrected for (0: none).
  j["wall_point_bead_diameter"] = run.wall_camera ? run.bead_diameter : 0.0;
  nlohmann::json dets = nlohmann::json::array();
  for (const auto& d : r.detections) {
    nlohmann::json e = {{"frame", d.frame}, {"id", d.id}, {"x", d.x}, {"y", d.y}};
    if (d.wall_ok) {
      e["z"] = d.z;
      e["phi"] = d.phi;
    }
    dets.push_back(e);
  }
  j["detections"] = dets;
  nlohmann::json sights = nlohmann::json::array();
  for (const auto& s : r.sightings) {
    nlohmann::json e = {{"id", s.id},
                        {"first_frame", s.first_frame},
                        {"last_frame", s.last_frame},
                        {"x", s.x},
                        {"y", s.y},
                        {"detections", s.detections},
                        {"t", s.t_mid}};
    if (s.wall_ok) {
      e["z"] = s.z;
      e["phi"] = s.phi;
    }
    sights.push_back(e);
  }
  j["sightings"] = sights;
  nlohmann::json passes = nlohmann::json::array();
  for (const auto& p : r.passes.passes)
    passes.push_back({{"id", p.id},
                      {"z", p.z},
                      {"dz", p.dz},
                      {"n_passes", p.n_passes},
                      {"t_first", p.t_first},
                      {"t_second", p.t_second},
                      {"cycles", JsonNumber(p.cycles)}});
  j["passes"] = passes;
  if (residence) {
    double tau = 0, fl = 0;
    const std::size_t n = residence->rows.size();
    for (const auto& row : residence->rows) tau += row.tau_over_T / n, fl += row.tau_fl_over_T / n;
    j["residence"] = {{"sightings", residence->sightings},
                      {"complete", residence->complete},
                      {"cycles", n},
                      {"tau_over_T", n ? nlohmann::json(tau) : nlohmann::json()},
                      {"tau_fl_over_T", n ? nlohmann::json(fl) : nlohmann::json()},
                      {"cycle_over_T", n ? nlohmann::json(tau + fl) : nlohmann::json()}};
  }
  if (r.has_passes)
    j["cycle"] = {{"source", imaging::ToString(r.passes.cycle_source)},
                  {"origin", r.passes.cycle_origin},
                  {"offset", r.passes.cycle_offset},
                  {"equator", r.passes.cycle_equator},
                  {"equator_over_T", r.passes.cycle_equator / r.passes.period},
                  {"period", r.passes.period},
                  {"integer_fraction", JsonNumber(r.passes.integer_fraction)},
                  {"integer_fraction_pairs", r.passes.fraction_pairs}};
  const auto& c = r.counters;
  j["counts"] = {{"frames", r.frames},
                 {"decode_failures", r.decode_failures},
                 {"candidates", c.candidates},
                 {"rejected_size", c.rejected_size},
                 {"rejected_shape", c.rejected_shape},
                 {"rejected_fit", c.rejected_fit},
                 {"fragments", c.fragments},
                 {"detections", static_cast<std::int64_t>(r.detections.size())},
                 {"multi_detection_frames", c.multi_detection_frames},
                 {"off_wall", c.off_wall},
                 {"sightings", static_cast<std::int64_t>(r.sightings.size())},
                 {"passes", static_cast<std::int64_t>(r.passes.passes.size())},
                 {"pass_pairs", r.passes.pairs},
                 {"same_pass_pairs", r.passes.same_pass},
                 {"beyond_max_passes", r.passes.beyond_max}};
  j["warnings"] = r.warnings;
  j["seconds"] = r.seconds;
  if (!a.output.empty()) j["output"] = a.output;
  return j;
}

// The one-line summary without --json.
void PrintTrackSummary(const TrackArgs& a, const imaging::TrackResult& r) {
  std::printf("%s: %lld frames at %.3g fps (%lld failed to decode), %zu tracer%s %s; %zu detections, %zu sightings",
              a.video.c_str(), static_cast<long long>(r.frames), r.fps, static_cast<long long>(r.decode_failures),
              r.tracers.size(), r.tracers.size() == 1 ? "" : "s",
              !r.tracer_found ? "(none found)" : (r.tracer_color_auto ? "found by colour" : "colour given"),
              r.detections.size(), r.sightings.size());
  if (r.has_passes)
    std::printf(", %zu passes (<= %d; cycle %.4g s = %.3f T, %s; %.0f%% of %d pairs within 0.25 of an integer)",
                r.passes.passes.size(), a.max_passes, r.passes.cycle_equator, r.passes.cycle_equator / r.passes.period,
                imaging::ToString(r.passes.cycle_source), 100 * r.passes.integer_fraction, r.passes.fraction_pairs);
  std::printf("%s%s\n", a.output.empty() ? "" : " -> ", a.output.c_str());
}

int RunTrack(const TrackArgs& a, const GlobalFlags& flags) {
  CheckOutputs({{a.video, a.calib, a.wall_camera, a.cycle_from}, {a.output}});
  imaging::TrackSource source_info;
  imaging::TrackRunOptions run = TrackOptionsOf(a, &source_info.camera_text, &source_info.camera_name);
  std::string why;
  imaging::VideoSourceOptions vo;
  vo.fps_override = a.fps;
  if (!vo.IsValid(&why)) throw InputError(why);
  imaging::VideoSource source(a.video, vo);
  run.progress = [&](std::int64_t done, std::int64_t total) {
    if (total > 0)
      PrintProgress(flags, fmt::format("track: {}/{} frames ({:.0f}%)", done, total, 100.0 * done / total));
    else
      PrintProgress(flags, fmt::format("track: {} frames", done));
  };
  run.progress_every = 600;
  imaging::TrackResult r = imaging::TrackVideo(source, run);
  if (!r.tracer_found)
    r.warnings.push_back(
        fmt::format("{}: no tracer found in {} frames: the detections, sightings and passes "
                    "are empty",
                    a.video, r.frames));
  for (const std::string& w : r.warnings) PrintProgress(flags, "tumbler track: warning: " + w);
  for (const auto& t : r.tracers)
    PrintProgress(
        flags,
        fmt::format("tumbler track: tracer {}: colour {:.0f},{:.0f},{:.0f} ({}), {} detections, {} sightings", t.id,
                    t.rgb[0], t.rgb[1], t.rgb[2], r.tracer_color_auto ? "found" : "given", t.detections, t.sightings));
  // The tracers' residence times (appendix A): their sightings at the wall and the gaps between.
  std::optional<imaging::ResidenceFromSightings> residence;
  if (r.has_passes) {
    imaging::ResidenceFromSightingsOptions ro;
    ro.fps = r.fps;
    ro.omega = units::RpmToRadPerSecond(run.passes->rpm);
    residence = imaging::ResidenceOfEachTracer(r.sightings, r.passes, *run.wall_camera, run.passes->diameter, ro);
  }

  if (!a.output.empty()) {
    source_info.video = a.video;
    source_info.author = flags.author;
    source_info.particle_diameter = a.particle_diameter;
    imaging::WriteTrackStore(a.output, run, r, residence, source_info);
  }
  if (flags.json)
    PrintJson(TrackJson(a, run, r, residence));
  else
    PrintTrackSummary(a, r);
  return 0;
}

// A diameter option's check: a finite number > 0 (m), with a short message (CLI11's own range
// check prints the bound, DBL_MAX, with all its digits).
CLI::Validator PositiveDiameter() {
  return CLI::Validator(
      [](std::string& v) {
        double d = 0;
        return CLI::detail::lexical_cast(v, d) && d > 0 && std::isfinite(d) ? std::string()
                                                                            : "expected a diameter > 0 (m), got " + v;
      },
      "POSITIVE");
}

}  // namespace

Action AttachTrack(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<TrackArgs>();
  cmd.add_option("video", a->video, "Video file (AVI/MKV/MP4...) or image sequence ('img_%04d.png' or 'frames/*.png')")
      ->required();
  cmd.add_option(
         "--tracer-color", a->tracer_colors,
         "Tracer colour R,G,B (0..255 each); repeat for several tracers (up to 8; tracer id = the order "
         "given); without it the odd-coloured beads are found in 300 frames spread over the video (a colour that "
         "shows as many separate beads in a frame, e.g. a dyed band, is left out with a warning)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd.add_option("--calib", a->calib,
                 "Camera intrinsics JSON (tumbler calibrate chessboard); overrides the wall camera's");
  cmd.add_option("--wall-camera", a->wall_camera,
                 "Wall camera JSON (intrinsics, cam_from_tumbler pose in m, shell in m): maps detections to z, phi");
  cmd.add_option("--rpm", a->rpm, "Tumbler speed, rev/min (with --fill and --wall-camera: passes)");
  cmd.add_option("--fill", a->fill, "Fill fraction by volume, 0..1 (for tau/T(z))");
  cmd.add_option("--diameter", a->diameter, "Sphere inner diameter, m (default: 2 x the wall camera's inner radius)");
  cmd.add_option("--particle-diameter", a->particle_diameter,
                 "Bead diameter d, m (stored with the passes, so `tumbler compare` can scale dz/d; with "
                 "--wall-camera each detection is moved from the bead's image centroid to the image of its "
                 "wall point, correcting the curved wall's perspective, 0.1-0.3 px toward the image edge)")
      ->check(PositiveDiameter());
  cmd.add_option("--tracer-diameter", a->tracer_diameter,
                 "Tracer bead diameter, m, when it differs from the bed's --particle-diameter (e.g. the paper's "
                 "3 mm tracer among 2 mm beads): the size of the disk whose curved-wall perspective is corrected "
                 "(default: --particle-diameter); needs --wall-camera")
      ->check(PositiveDiameter());
  cmd.add_option("--fps", a->fps, "Frame rate override, frames/s (default: the video's; 30 for image sequences)");
  cmd.add_option("--method", a->method,
                 "Sub-pixel localisation: disk (bead coverage centroid) | centroid | gaussian | radial-symmetry")
      ->capture_default_str();
  cmd.add_option("--min-radius", a->min_radius, "Smallest tracer radius in the image, px")->capture_default_str();
  cmd.add_option("--max-radius", a->max_radius, "Largest tracer radius in the image, px")->capture_default_str();
  cmd.add_option("--max-passes", a->max_passes, "Keep pairs of sightings within this many passes (paper: 6)")
      ->capture_default_str();
  cmd.add_option("--cycle", a->cycle,
                 "Cycle tau + tau_fl that counts the passes: 'estimate' (fitted to the sighting intervals), "
                 "a time in s (the cycle at the equator; the geometric stay's z dependence is kept), or "
                 "'geometry' (the geometric stay alone, no flowing time)")
      ->capture_default_str();
  cmd.add_option(
      "--cycle-from", a->cycle_from,
      "Take the cycle from a matched simulation RUN.h5 (its /observations/residence: the tracer's tau + tau_fl)");
  cmd.add_option("-o,--output", a->output, "Output HDF5 (detections, sightings, passes under /observations)");
  return [a, &flags] { return RunTrack(*a, flags); };
}

}  // namespace tumbler::app
