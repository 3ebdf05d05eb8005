#include "tumbler/core/tumbler_keys.h"

#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler {
namespace {

void Put(FileMeta* meta, const char* key, double value) { meta->extra[key] = value; }

// The key's number (a float64 attribute, or the text of files written before numbers were
// typed), or `fallback` when the key is absent or empty text.
double Get(const FileMeta& meta, const char* key, double fallback) {
  auto it = meta.extra.find(key);
  if (it == meta.extra.end() || (it->second.is_text() && it->second.text().empty())) return fallback;
  const std::optional<double> v = it->second.Number();
  if (!v || !std::isfinite(*v))
    throw InputError(fmt::format("/meta {}: expected a number, got '{}'", key, it->second.ToText()));
  return *v;
}

}  // namespace

void WriteTumblerKeys(const TumblerKeys& keys, FileMeta* meta) {
  const TumblerGeometry& t = keys.tumbler;
  meta->extra["tumbler.shape"] = ToString(t.shape);
  switch (t.shape) {
    case TumblerShape::kSphere:
      Put(meta, "tumbler.diameter", t.diameter);
      break;
    case TumblerShape::kCylinder:
      Put(meta, "tumbler.diameter", t.diameter);
      Put(meta, "tumbler.width", t.width);
      break;
    case TumblerShape::kDoubleCone:
      Put(meta, "tumbler.equator_diameter", t.equator_diameter);
      Put(meta, "tumbler.pole_diameter", t.pole_diameter);
      Put(meta, "tumbler.width", t.width);
      break;
  }
  if (keys.fill > 0.0) Put(meta, "tumbler.fill", keys.fill);
  if (keys.rpm != 0.0) Put(meta, "tumbler.rpm", keys.rpm);
  if (keys.particle_diameter > 0.0) Put(meta, "particles.diameter", keys.particle_diameter);
  if (keys.band_z1 && keys.band_z2) {
    Put(meta, "particles.band_z1", *keys.band_z1);
    Put(meta, "particles.band_z2", *keys.band_z2);
  }
}

std::optional<TumblerKeys> ReadTumblerKeys(const FileMeta& meta) {
  auto it = meta.extra.find("tumbler.shape");
  if (it == meta.extra.end()) return std::nullopt;
  TumblerKeys k;
  if (!ParseTumblerShape(it->second.ToText(), &k.tumbler.shape))
    throw InputError(
        fmt::format("/meta tumbler.shape: expected sphere, double-cone or cylinder, got '{}'", it->second.ToText()));
  k.tumbler.diameter = Get(meta, "tumbler.diameter", 0.0);
  k.tumbler.equator_diameter = Get(meta, "tumbler.equator_diameter", 0.0);
  k.tumbler.pole_diameter = Get(meta, "tumbler.pole_diameter", 0.0);
  k.tumbler.width = Get(meta, "tumbler.width", 0.0);
  k.fill = Get(meta, "tumbler.fill", 0.0);
  k.rpm = Get(meta, "tumbler.rpm", 0.0);
  k.particle_diameter = Get(meta, "particles.diameter", 0.0);
  if (meta.extra.count("particles.band_z1") && meta.extra.count("particles.band_z2")) {
    k.band_z1 = Get(meta, "particles.band_z1", 0.0);
    k.band_z2 = Get(meta, "particles.band_z2", 0.0);
  }
  return k;
}

}  // namespace tumbler
