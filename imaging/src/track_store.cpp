#include "tumbler/imaging/track_store.h"

#include <vector>

#include <fmt/format.h>

#include "tumbler/core/geometry.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"

namespace tumbler::imaging {

std::map<std::string, std::string> CycleKeys(const PassesSummary& p) {
  return {{"cycle_source", ToString(p.cycle_source)},
          {"cycle_origin", p.cycle_origin},
          {"cycle_offset", fmt::format("{:.17g}", p.cycle_offset)},
          {"cycle_equator", fmt::format("{:.17g}", p.cycle_equator)},
          {"cycle_equator_over_T", fmt::format("{:.17g}", p.cycle_equator / p.period)},
          {"period", fmt::format("{:.17g}", p.period)},
          {"integer_fraction", fmt::format("{:.17g}", p.integer_fraction)},
          {"integer_fraction_pairs", fmt::format("{}", p.fraction_pairs)}};
}

namespace {

FileMeta TrackMeta(const TrackRunOptions& run, const TrackResult& r, const TrackSource& src) {
  FileMeta meta;
  meta.kind = FileKind::kExperiment;
  meta.source = src.camera_text;
  meta.source_name = src.camera_name;
  meta.effects = {"tracer_tracking"};
  if (run.wall_camera) meta.effects.push_back("wall_camera");
  if (run.passes) meta.effects.push_back("passes");
  meta.extra["video"] = src.video;
  meta.extra["fps"] = r.fps;
  meta.extra["method"] = ToString(run.tracker.localize.method);
  std::vector<std::string> colors;
  for (const auto& t : r.tracers) colors.push_back(fmt::format("{:.1f},{:.1f},{:.1f}", t.rgb[0], t.rgb[1], t.rgb[2]));
  meta.extra["tracer_color"] = colors.empty() ? "" : colors.front();
  meta.extra["tracer_colors"] = fmt::format("{}", fmt::join(colors, ";"));
  meta.extra["tracers"] = r.tracers.size();
  meta.extra["tracer_color_source"] = !r.tracer_found ? "none" : (r.tracer_color_auto ? "auto" : "given");
  meta.extra["warnings"] = fmt::format("{}", fmt::join(r.warnings, " | "));
  if (run.passes) {  // the tumbler this experiment filmed, for `tumbler compare` (keys it reads)
    TumblerKeys keys;
    keys.tumbler.shape = TumblerShape::kSphere;
    keys.tumbler.diameter = run.passes->diameter;
    keys.fill = run.passes->fill;
    keys.rpm = run.passes->rpm;
    keys.particle_diameter = src.particle_diameter;
    WriteTumblerKeys(keys, &meta);
    for (const auto& [k, v] : CycleKeys(r.passes)) meta.extra["passes." + k] = v;
  }
  return meta;
}

}  // namespace

void WriteTrackStore(const std::filesystem::path& file, const TrackRunOptions& run, const TrackResult& r,
                     const std::optional<ResidenceFromSightings>& residence, const TrackSource& source) {
  StoreWriterOptions so;
  so.write_xdmf = false;
  so.author = source.author;
  StoreWriter w(file, so);
  w.WriteMeta(TrackMeta(run, r, source));
  ObservationTable det = DetectionsTable(r.detections);
  det.attributes["fps"] = fmt::format("{}", r.fps);
  w.WriteTable(det);
  w.WriteTable(SightingsTable(r.sightings));
  ObservationTable passes = PassesTable(r.passes.passes);
  passes.attributes["source"] = "experiment";
  if (r.has_passes) {
    passes.attributes["rpm"] = fmt::format("{}", run.passes->rpm);
    passes.attributes["fill"] = fmt::format("{}", run.passes->fill);
    passes.attributes["diameter"] = fmt::format("{}", run.passes->diameter);
    passes.attributes["level"] = fmt::format("{}", r.passes.level);
    for (const auto& [k, v] : CycleKeys(r.passes)) passes.attributes[k] = v;
  }
  w.WriteTable(passes);
  if (residence) {
    ObservationTable res = ResidenceTable(*residence);
    res.attributes["period"] = fmt::format("{:.17g}", r.passes.period);
    w.WriteTable(res);
  }
  w.Commit();
}

}  // namespace tumbler::imaging
