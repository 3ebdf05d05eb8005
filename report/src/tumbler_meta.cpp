// What a file's /meta says about its tumbler: extra keys first, else the scene TOML.
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/report/compare.h"

namespace tumbler::report {
namespace {

bool ParseNumber(const std::string& text, double* out) {
  if (text.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  while (end != nullptr && (*end == ' ' || *end == '\t')) ++end;
  if (end == nullptr || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

double Extra(const FileMeta& meta, const char* key) {
  auto it = meta.extra.find(key);
  double v = 0.0;
  if (it != meta.extra.end() && ParseNumber(it->second, &v)) return v;
  return 0.0;
}

// Fills shape/sizes/fill/d/rpm from the extra keys; true if a shape was given there.
bool FromExtra(const FileMeta& meta, TumblerInfo* info) {
  auto it = meta.extra.find("tumbler.shape");
  if (it == meta.extra.end()) return false;
  if (!ParseTumblerShape(it->second, &info->tumbler.shape)) return false;
  info->tumbler.diameter = Extra(meta, "tumbler.diameter");
  info->tumbler.equator_diameter = Extra(meta, "tumbler.equator_diameter");
  info->tumbler.pole_diameter = Extra(meta, "tumbler.pole_diameter");
  info->tumbler.width = Extra(meta, "tumbler.width");
  info->fill = Extra(meta, "tumbler.fill");
  info->rpm = Extra(meta, "tumbler.rpm");
  info->particle_diameter = Extra(meta, "particles.diameter");
  info->band_z1 = Extra(meta, "particles.band_z1");
  info->band_z2 = Extra(meta, "particles.band_z2");
  info->from = "/meta extra keys";
  return true;
}

bool FromToml(const FileMeta& meta, TumblerInfo* info) {
  if (meta.source.find("[tumbler]") == std::string::npos) return false;
  toml::table doc;
  try {
    doc = toml::parse(meta.source, meta.source_name.empty() ? "scene" : meta.source_name);
  } catch (const toml::parse_error&) {
    return false;
  }
  const toml::table* t = doc["tumbler"].as_table();
  if (t == nullptr) return false;
  const std::string shape = (*t)["shape"].value_or(std::string("sphere"));
  if (!ParseTumblerShape(shape, &info->tumbler.shape)) return false;
  info->tumbler.diameter = (*t)["diameter"].value_or(0.0);
  info->tumbler.equator_diameter = (*t)["equator_diameter"].value_or(0.0);
  info->tumbler.pole_diameter = (*t)["pole_diameter"].value_or(0.0);
  info->tumbler.width = (*t)["width"].value_or(0.0);
  info->fill = (*t)["fill"].value_or(0.0);
  info->rpm = (*t)["rpm"].value_or(0.0);
  info->particle_diameter = doc["particles"]["diameter"].value_or(0.0);
  if (const toml::array* band = doc["particles"]["band"].as_array(); band && band->size() == 2) {
    info->band_z1 = (*band)[0].value_or(0.0);
    info->band_z2 = (*band)[1].value_or(0.0);
  }
  info->from = "/meta source [tumbler]" +
               (meta.source_name.empty() ? std::string() : " (" + meta.source_name + ")");
  return true;
}

std::string Cm(double m) { return fmt::format("{:.4g} cm", m * 100.0); }

}  // namespace

TumblerInfo TumblerFromMeta(const FileMeta& meta) {
  TumblerInfo info;
  if (!FromExtra(meta, &info) && !FromToml(meta, &info)) return info;
  std::string why;
  if (!info.tumbler.IsValid(&why) || !(info.fill > 0.0 && info.fill < 1.0)) return info;
  try {
    const Tumbler tumbler(info.tumbler);
    FreeSurfaceOptions fs;
    fs.fill = info.fill;
    fs.points = 2;
    const FreeSurface surface = SolveFreeSurface(tumbler, fs);
    info.level = surface.level;
    info.half_width = surface.half_width;
    info.known = info.half_width > 0.0;
  } catch (const InputError&) {
    info.known = false;
  }
  return info;
}

std::string TumblerInfo::Describe() const {
  if (!known) return "unknown tumbler";
  std::string s;
  switch (tumbler.shape) {
    case TumblerShape::kSphere:
      s = "sphere D = " + Cm(tumbler.diameter);
      break;
    case TumblerShape::kDoubleCone:
      s = "double cone De = " + Cm(tumbler.equator_diameter) + ", Dp = " +
          Cm(tumbler.pole_diameter) + ", 2W = " + Cm(tumbler.width);
      break;
    case TumblerShape::kCylinder:
      s = "cylinder D = " + Cm(tumbler.diameter) + ", length " + Cm(tumbler.width);
      break;
  }
  s += fmt::format(", f = {:.3g} %", fill * 100.0);
  if (particle_diameter > 0.0) s += fmt::format(", d = {:.3g} mm", particle_diameter * 1e3);
  if (rpm > 0.0) s += fmt::format(", {:.3g} rpm", rpm);
  s += fmt::format(" (w = {})", Cm(half_width));
  return s;
}

bool SameTumbler(const TumblerInfo& a, const TumblerInfo& b, double rel_tol, std::string* why) {
  auto differ = [rel_tol](double x, double y) {
    return std::abs(x - y) > rel_tol * std::max(std::abs(x), std::abs(y));
  };
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!a.known || !b.known) return fail("tumbler geometry unknown");
  if (a.tumbler.shape != b.tumbler.shape) {
    return fail(std::string("shape ") + ToString(a.tumbler.shape) + " vs " +
                ToString(b.tumbler.shape));
  }
  const TumblerOptions& x = a.tumbler;
  const TumblerOptions& y = b.tumbler;
  if (x.shape != TumblerShape::kDoubleCone && differ(x.diameter, y.diameter)) {
    return fail("diameter " + Cm(x.diameter) + " vs " + Cm(y.diameter));
  }
  if (x.shape == TumblerShape::kDoubleCone) {
    if (differ(x.equator_diameter, y.equator_diameter)) {
      return fail("equator diameter " + Cm(x.equator_diameter) + " vs " + Cm(y.equator_diameter));
    }
    if (differ(x.pole_diameter, y.pole_diameter)) {
      return fail("pole diameter " + Cm(x.pole_diameter) + " vs " + Cm(y.pole_diameter));
    }
  }
  if (x.shape != TumblerShape::kSphere && differ(x.width, y.width)) {
    return fail("width " + Cm(x.width) + " vs " + Cm(y.width));
  }
  if (differ(a.fill, b.fill)) {
    return fail(fmt::format("fill {:.3g} % vs {:.3g} %", a.fill * 100.0, b.fill * 100.0));
  }
  return true;
}

}  // namespace tumbler::report
