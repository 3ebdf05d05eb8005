#include "tumbler/material/vary.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "tumbler/core/error.h"

namespace tumbler::material {

const std::vector<VaryKey>& VaryKeys() {
  static const std::vector<VaryKey> keys = {
      {"friction", 0.0, 10.0, false, "particle-particle Coulomb friction mu"},
      {"restitution", 0.0, 1.0, true, "normal coefficient of restitution e"},
      {"wall_friction", 0.0, 10.0, false, "particle-wall Coulomb friction mu_w"},
  };
  return keys;
}

namespace {

double ParseNumber(const std::string& s, const std::string& text) {
  double v = 0.0;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  if (s.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(v))
    throw InputError(
        fmt::format("--vary {}: '{}' is not a number (expected KEY=LO:HI, e.g. friction=0.3:1.0)", text, s));
  return v;
}

const VaryKey* FindKey(const std::string& key) {
  for (const VaryKey& k : VaryKeys())
    if (key == k.key) return &k;
  return nullptr;
}

}  // namespace

VaryRange ParseVary(const std::string& text) {
  const auto eq = text.find('=');
  const auto colon = text.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos)
    throw InputError(fmt::format("--vary {}: expected KEY=LO:HI, e.g. friction=0.3:1.0", text));
  VaryRange r;
  r.key = text.substr(0, eq);
  const VaryKey* key = FindKey(r.key);
  if (key == nullptr) {
    std::string known;
    for (const VaryKey& k : VaryKeys()) known += (known.empty() ? "" : ", ") + std::string(k.key);
    throw InputError(fmt::format("--vary {}: '{}' is not a material key a fit can vary ({})", text, r.key, known));
  }
  r.lo = ParseNumber(text.substr(eq + 1, colon - eq - 1), text);
  r.hi = ParseNumber(text.substr(colon + 1), text);
  if (!(r.lo < r.hi)) throw InputError(fmt::format("--vary {}: LO must be below HI", text));
  const bool lo_ok = key->min_open ? r.lo > key->min : r.lo >= key->min;
  if (!lo_ok || r.hi > key->max)
    throw InputError(fmt::format("--vary {}: outside the valid range of {} ({}, {} {} x <= {})", text, r.key,
                                 key->meaning, key->min, key->min_open ? "<" : "<=", key->max));
  return r;
}

std::string EvaluationSceneText(const std::string& text, const std::string& name, const std::vector<VaryRange>& ranges,
                                const std::vector<double>& values, const EvaluationSetup& setup) {
  toml::table scene;
  try {
    scene = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: {}", name, e.source().begin.line, e.description()));
  }
  if (!scene.contains("tumbler")) throw InputError(fmt::format("{}: not a tumbler scene (no [tumbler] table)", name));
  auto table = [&](const char* key) -> toml::table& {
    if (!scene.contains(key)) scene.insert(key, toml::table{});
    toml::table* t = scene[key].as_table();
    if (t == nullptr) throw InputError(fmt::format("{}: '{}' is not a table", name, key));
    return *t;
  };
  toml::table& mat = table("material");
  for (std::size_t i = 0; i < ranges.size() && i < values.size(); ++i) mat.insert_or_assign(ranges[i].key, values[i]);
  if (setup.seed) scene.insert_or_assign("seed", static_cast<std::int64_t>(*setup.seed & 0x7fffffffffffffffull));
  if (setup.rotations) {
    toml::table& integ = table("integration");
    integ.erase("duration");
    integ.insert_or_assign("rotations", *setup.rotations);
  }
  if (setup.passes || setup.repose || !setup.band_rotations.empty() || !setup.sections.empty()) {
    toml::table& obs = table("observe");
    if (setup.passes && !obs.contains("passes")) obs.insert("passes", true);
    if (setup.passes && obs["passes"].is_boolean()) obs.insert_or_assign("passes", true);
    if (setup.repose) obs.insert_or_assign("repose", *setup.repose);
    if (!setup.band_rotations.empty()) {
      toml::array a;
      for (double r : setup.band_rotations) a.push_back(r);
      obs.insert_or_assign("band_rotations", a);
    }
    if (!setup.sections.empty()) {
      toml::array a;
      for (double x : setup.sections) a.push_back(x);
      obs.insert_or_assign("sections", a);
    }
  }
  std::ostringstream os;
  os << toml::toml_formatter(scene);
  return os.str();
}

}  // namespace tumbler::material
