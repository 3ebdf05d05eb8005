// `tumbler geometry --shape sphere --diameter D --fill F [--points N] [--json]`
// `tumbler geometry --shape double-cone --equator-diameter DE --pole-diameter DP --width 2W --fill F`
// `tumbler geometry --shape cylinder --diameter D --length L --fill F`
// Free-surface geometry of a partly filled tumbler (core/geometry.h).
#include "tumbler/core/geometry.h"

#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"

namespace tumbler::app {
namespace {

struct GeometryArgs {
  std::string shape;
  std::optional<double> diameter, equator_diameter, pole_diameter, width, length;
  std::optional<double> fill;
  int points = 21;
};

constexpr double kDeg = 180.0 / std::numbers::pi;

// The library names struct fields; the user typed options.
std::string OptionFor(const std::string& why, TumblerShape shape) {
  auto starts = [&](const char* p) { return why.rfind(p, 0) == 0; };
  const std::size_t colon = why.find(':');
  std::string rest = colon == std::string::npos ? why : why.substr(colon);
  for (std::size_t p = rest.find("equator_diameter"); p != std::string::npos; p = rest.find("equator_diameter")) {
    rest.replace(p, 16, "--equator-diameter");
  }
  if (starts("equator_diameter")) return "--equator-diameter" + rest;
  if (starts("pole_diameter")) return "--pole-diameter" + rest;
  if (starts("diameter")) return "--diameter" + rest;
  if (starts("width")) return (shape == TumblerShape::kCylinder ? "--length" : "--width") + rest;
  if (starts("fill")) return "--fill" + rest;
  if (starts("points")) return "--points" + rest;
  return why;
}

int RunGeometry(const GeometryArgs& a, const GlobalFlags& flags) {
  TumblerGeometry t;
  if (!ParseTumblerShape(a.shape, &t.shape)) {
    throw InputError(fmt::format("--shape: expected sphere, double-cone or cylinder, got '{}'", a.shape));
  }
  auto need = [&](const std::optional<double>& v, const char* opt) {
    if (!v) throw InputError(fmt::format("{}: required for --shape {}", opt, a.shape));
    return *v;
  };
  auto unused = [&](const std::optional<double>& v, const char* opt, const char* instead) {
    if (v) throw InputError(fmt::format("{}: not used by --shape {} (give {})", opt, a.shape, instead));
  };
  switch (t.shape) {
    case TumblerShape::kSphere:
      t.diameter = need(a.diameter, "--diameter");
      unused(a.equator_diameter, "--equator-diameter", "--diameter");
      unused(a.pole_diameter, "--pole-diameter", "--diameter");
      unused(a.width, "--width", "--diameter");
      unused(a.length, "--length", "--diameter");
      break;
    case TumblerShape::kDoubleCone:
      t.equator_diameter = need(a.equator_diameter, "--equator-diameter");
      t.pole_diameter = need(a.pole_diameter, "--pole-diameter");
      t.width = need(a.width, "--width");
      unused(a.diameter, "--diameter", "--equator-diameter, --pole-diameter, --width");
      unused(a.length, "--length", "--width");
      break;
    case TumblerShape::kCylinder:
      t.diameter = need(a.diameter, "--diameter");
      t.width = need(a.length, "--length");
      unused(a.equator_diameter, "--equator-diameter", "--diameter, --length");
      unused(a.pole_diameter, "--pole-diameter", "--diameter, --length");
      unused(a.width, "--width", "--length");
      break;
  }
  std::string why;
  if (!t.IsValid(&why)) throw InputError(OptionFor(why, t.shape));
  FreeSurfaceOptions o;
  o.fill = need(a.fill, "--fill");
  if (a.points < 2) throw InputError(fmt::format("--points: expected at least 2, got {}", a.points));
  o.points = static_cast<std::size_t>(a.points);
  if (!o.IsValid(&why)) throw InputError(OptionFor(why, t.shape));

  const Tumbler tumbler(t);
  const FreeSurface s = SolveFreeSurface(tumbler, o);
  const bool constant_slope = t.shape != TumblerShape::kSphere;

  if (flags.json) {
    nlohmann::json j;
    j["shape"] = ToString(t.shape);
    j["fill"] = s.fill;
    j["level"] = s.level;
    j["half_width"] = s.half_width;
    j["tumbler_half_width"] = tumbler.half_width();
    j["max_radius"] = tumbler.max_radius();
    j["reaches_endwalls"] = s.reaches_endwalls;
    j["volume"] = tumbler.Volume();
    j["filled_volume"] = s.filled_volume;
    j["volume_error"] = s.volume_error;
    j["iterations"] = s.iterations;
    if (constant_slope) j["wall_slope_deg"] = tumbler.WallSlope(0.0) * kDeg;
    nlohmann::json profile = nlohmann::json::array();
    for (const FreeSurfacePoint& p : s.profile) {
      profile.push_back({{"z", p.z},
                         {"tau_over_T", p.tau_over_T},
                         {"flowing_length", p.flowing_length},
                         {"radius", p.radius},
                         {"wall_slope_deg", tumbler.WallSlope(p.z) * kDeg}});
    }
    j["profile"] = profile;
    PrintJson(j);
    return 0;
  }
  std::printf("%s, fill %.4g: level h = %.6g m (h/R = %.5f), half width w = %.6g m of W = %.6g m%s\n",
              ToString(t.shape), s.fill, s.level, s.level / tumbler.max_radius(), s.half_width, tumbler.half_width(),
              s.reaches_endwalls ? " (surface meets the endwalls)" : "");
  std::printf("volume %.6g m^3", tumbler.Volume());
  if (constant_slope) std::printf(", wall slope %.2f deg", tumbler.WallSlope(0.0) * kDeg);
  std::printf("\n%12s %12s %14s %10s\n", "z [m]", "r(z) [m]", "L(z) [m]", "tau/T");
  for (const FreeSurfacePoint& p : s.profile) {
    std::printf("%12.6f %12.6f %14.6f %10.5f\n", p.z, p.radius, p.flowing_length, p.tau_over_T);
  }
  return 0;
}

}  // namespace

Action AttachGeometry(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<GeometryArgs>();
  cmd.add_option("--shape", a->shape, "Tumbler shape: sphere | double-cone | cylinder")->required();
  cmd.add_option("--diameter", a->diameter, "Sphere or cylinder diameter D, m");
  cmd.add_option("--equator-diameter", a->equator_diameter, "Double cone: equator diameter D_e (at z = 0), m");
  cmd.add_option("--pole-diameter", a->pole_diameter, "Double cone: pole diameter D_p (at the flat endwalls), m");
  cmd.add_option("--width", a->width, "Double cone: TOTAL axial width 2W between the endwalls, m");
  cmd.add_option("--length", a->length, "Cylinder: length between the flat endwalls, m");
  cmd.add_option("--fill", a->fill, "Fill fraction by volume, in (0, 1) (dimensionless)")->required();
  cmd.add_option("--points", a->points,
                 "Number of profile points, evenly spaced in z from -w to +w (w: half width of the "
                 "free surface), >= 2")
      ->capture_default_str();
  cmd.footer(
      "Output: level = free-surface height h above the rotation axis (m; < 0 below half fill), "
      "half_width = w (m), profile of {z (m), tau_over_T = 1/2 + asin(h/r(z))/pi, flowing_length = "
      "2 sqrt(r(z)^2 - h^2) (m), radius r(z) (m), wall_slope_deg}.");
  return [a, &flags] { return RunGeometry(*a, flags); };
}

}  // namespace tumbler::app
