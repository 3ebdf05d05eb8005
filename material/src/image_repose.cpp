#include "image_repose.h"

#include <cstdlib>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/render/render.h"

namespace tumbler::material::internal {

PhotoRepose PhotoReposeOf(const std::vector<std::filesystem::path>& experiment) {
  PhotoRepose p;
  for (const std::filesystem::path& f : experiment) {
    const StoreReader reader(f);
    if (!reader.has_table("free_surface")) continue;
    const ObservationTable t = reader.ReadTable("free_surface");
    const auto source = t.attributes.find("source");
    if (source == t.attributes.end() || source->second.rfind("tumbler repose", 0) != 0) continue;
    auto number = [&](const char* key, double fallback) {
      const auto it = t.attributes.find(key);
      return it == t.attributes.end() ? fallback : std::strtod(it->second.c_str(), nullptr);
    };
    p.from_photos = true;
    p.width = static_cast<int>(number("image_width", 320));
    p.height = static_cast<int>(number("image_height", 320));
    if (p.width < 16 || p.height < 16) p.width = p.height = 320;
    p.options.chord_fraction = number("chord_fraction", 0.6);
    return p;
  }
  return p;
}

void MeasureRunLikePhotos(const std::filesystem::path& run, const std::filesystem::path& out, const PhotoRepose& how) {
  const StoreReader reader(run);
  if (!reader.has_snapshots())
    throw InputError(
        fmt::format("{}: no snapshots to picture end on (the scene needs [output] snapshot_interval)", run.string()));
  const std::optional<TumblerKeys> keys = ReadTumblerKeys(reader.meta());
  if (!keys) throw InputError(fmt::format("{}: /meta has no tumbler keys", run.string()));
  render::EndViewRenderOptions eo;
  eo.width = how.width;
  eo.height = how.height;
  eo.inner_radius = Tumbler(keys->tumbler).max_radius();
  imaging::ReposeOptions ro = how.options;
  ro.rises = keys->rpm >= 0 ? imaging::RisingSide::kRight : imaging::RisingSide::kLeft;  // seen from +z
  imaging::ReposeSource source;
  source.kind = FileKind::kSimulation;
  source.times = reader.times();
  source.geometry = keys->tumbler;
  source.fill = keys->fill;
  source.rpm = keys->rpm;
  source.particle_diameter = keys->particle_diameter;
  source.image_width = how.width;
  source.image_height = how.height;
  source.options = ro;
  std::vector<imaging::ReposeMeasurement> ms;
  for (std::size_t i = 0; i < reader.frame_count(); ++i)
    ms.push_back(imaging::MeasureRepose(render::RenderEndView(reader.ReadFrame(i), eo), ro));
  imaging::WriteReposeStore(out, ms, source);
}

}  // namespace tumbler::material::internal
