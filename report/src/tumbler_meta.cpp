// What a file's /meta says about its tumbler: its tumbler keys (core/tumbler_keys.h).
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/report/compare.h"

namespace tumbler::report {
namespace {

// Fills shape/sizes/fill/d/rpm/band from the /meta tumbler keys (core/tumbler_keys.h);
// false when there are none or they are malformed (the tumbler is then unknown, and the
// report says so).
bool FromKeys(const FileMeta& meta, TumblerInfo* info) {
  std::optional<TumblerKeys> keys;
  try {
    keys = ReadTumblerKeys(meta);
  } catch (const InputError& e) {
    info->from = e.what();
    return false;
  }
  if (!keys) return false;
  info->tumbler = keys->tumbler;
  info->fill = keys->fill;
  info->rpm = keys->rpm;
  info->particle_diameter = keys->particle_diameter;
  info->band_z1 = keys->band_z1.value_or(0.0);
  info->band_z2 = keys->band_z2.value_or(0.0);
  info->from = "/meta tumbler keys";
  return true;
}

std::string Cm(double m) { return fmt::format("{:.4g} cm", m * 100.0); }

}  // namespace

TumblerInfo TumblerFromMeta(const FileMeta& meta) {
  TumblerInfo info;
  if (!FromKeys(meta, &info)) return info;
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
      s = "double cone De = " + Cm(tumbler.equator_diameter) + ", Dp = " + Cm(tumbler.pole_diameter) +
          ", 2W = " + Cm(tumbler.width);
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
    return fail(std::string("shape ") + ToString(a.tumbler.shape) + " vs " + ToString(b.tumbler.shape));
  }
  const TumblerGeometry& x = a.tumbler;
  const TumblerGeometry& y = b.tumbler;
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
