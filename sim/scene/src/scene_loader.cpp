#include "tumbler/sim/scene_loader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/input_file.h"

namespace tumbler::sim {

const char* ToString(WallKind kind) {
  switch (kind) {
    case WallKind::kPlane:
      return "plane";
    case WallKind::kSphere:
      return "sphere";
    case WallKind::kCylinder:
      return "cylinder";
    case WallKind::kDoubleCone:
      return "double-cone";
  }
  return "?";
}

const char* ToString(WallSurface surface) { return surface == WallSurface::kRough ? "rough" : "smooth"; }

double TumblerSpec::omega() const { return rpm * 2.0 * std::numbers::pi / 60.0; }

double Scene::run_time() const {
  if (integration.duration) return *integration.duration;
  if (integration.rotations && tumbler && tumbler->rpm > 0.0) return *integration.rotations * 60.0 / tumbler->rpm;
  return 0.0;
}

TumblerKeys Scene::keys() const {
  if (!tumbler) throw std::logic_error("Scene::keys: not a tumbler scene");
  TumblerKeys k;
  k.tumbler = tumbler->geometry;
  k.fill = tumbler->fill;
  k.rpm = tumbler->rpm;
  k.particle_diameter = bed.diameter;
  k.band_z1 = bed.band_z1;
  k.band_z2 = bed.band_z2;
  return k;
}

namespace {

const char* TypeName(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

int LineOf(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

// What a scene may ask for: counts derived from its numbers are checked against these (in
// double, before any conversion to an integer), with the key that makes them so large.
constexpr double kMaxSteps = 1e10;  // engine steps of a run (the paper's runs: ~2e7)
constexpr double kMaxBeads = 1e7;   // beads of a tumbler bed (~1 kB of memory each)
constexpr double kMinBeads = 10;    // fewer cannot form a bed with a free surface
constexpr double kMaxStepsPerCollision = 1e4;
constexpr std::uintmax_t kMaxSceneBytes = 64u << 20;

// One table of the scene, with the keys read from it remembered so that Finish() can refuse
// the unknown ones.
class Section {
 public:
  Section(const std::string& file, const toml::table& table, std::string name, int line)
      : file_(file), table_(table), name_(std::move(name)), line_(line) {}

  [[noreturn]] void Fail(int line, const std::string& key, const std::string& what) const {
    std::string place = name_.empty() ? "" : "[" + name_ + "]";
    if (!key.empty()) place += (place.empty() ? "" : " ") + key;
    throw InputError(fmt::format("{}:{}: {}{}{}", file_, line, place, place.empty() ? "" : ": ", what));
  }
  [[noreturn]] void FailAt(const std::string& key, const std::string& what) const {
    const toml::node* n = table_.get(key);
    Fail(n ? LineOf(*n) : line_, key, what);
  }

  const toml::node* Get(const std::string& key) {
    used_.insert(key);
    return table_.get(key);
  }
  bool Has(const std::string& key) const { return table_.contains(key); }
  int line() const { return line_; }
  const std::string& name() const { return name_; }
  const std::string& file() const { return file_; }

  std::optional<double> Number(const std::string& key, const char* unit) {
    const toml::node* n = Get(key);
    if (!n) return std::nullopt;
    if (!n->is_number()) Fail(LineOf(*n), key, fmt::format("expected a number ({}), got {}", unit, TypeName(*n)));
    const double v = n->value<double>().value();
    if (!std::isfinite(v)) Fail(LineOf(*n), key, fmt::format("expected a finite number, got {}", v));
    return v;
  }
  double RequiredNumber(const std::string& key, const char* unit) {
    auto v = Number(key, unit);
    if (!v) Missing(key, fmt::format("a number ({})", unit));
    return *v;
  }
  // Number with a range check: `ok(v)` false -> "expected <expected>, got v".
  template <class Ok>
  std::optional<double> Checked(const std::string& key, const char* unit, Ok ok, const char* expected) {
    auto v = Number(key, unit);
    if (v && !ok(*v)) FailAt(key, fmt::format("expected {}, got {:g}", expected, *v));
    return v;
  }
  std::optional<double> Positive(const std::string& key, const char* unit) {
    return Checked(
        key, unit, [](double v) { return v > 0.0; }, fmt::format("a positive number ({})", unit).c_str());
  }
  double RequiredPositive(const std::string& key, const char* unit) {
    auto v = Positive(key, unit);
    if (!v) Missing(key, fmt::format("a positive number ({})", unit));
    return *v;
  }
  std::optional<std::int64_t> Integer(const std::string& key) {
    const toml::node* n = Get(key);
    if (!n) return std::nullopt;
    if (!n->is_integer()) Fail(LineOf(*n), key, fmt::format("expected an integer, got {}", TypeName(*n)));
    return n->value<std::int64_t>().value();
  }
  std::optional<bool> Bool(const std::string& key) {
    const toml::node* n = Get(key);
    if (!n) return std::nullopt;
    if (!n->is_boolean()) Fail(LineOf(*n), key, fmt::format("expected true or false, got {}", TypeName(*n)));
    return n->value<bool>().value();
  }
  std::optional<std::string> String(const std::string& key, const char* choices) {
    const toml::node* n = Get(key);
    if (!n) return std::nullopt;
    if (!n->is_string()) Fail(LineOf(*n), key, fmt::format("expected a string ({}), got {}", choices, TypeName(*n)));
    return n->value<std::string>().value();
  }
  std::optional<std::vector<double>> Numbers(const std::string& key, const char* unit, std::size_t exact_size = 0) {
    const toml::node* n = Get(key);
    if (!n) return std::nullopt;
    const std::string expected = exact_size ? fmt::format("an array of {} numbers ({})", exact_size, unit)
                                            : fmt::format("an array of numbers ({})", unit);
    if (!n->is_array()) Fail(LineOf(*n), key, fmt::format("expected {}, got {}", expected, TypeName(*n)));
    std::vector<double> out;
    for (const toml::node& e : *n->as_array()) {
      if (!e.is_number())
        Fail(LineOf(e), key, fmt::format("expected {}, got an element that is {}", expected, TypeName(e)));
      const double v = e.value<double>().value();
      if (!std::isfinite(v)) Fail(LineOf(e), key, fmt::format("expected finite numbers, got {}", v));
      out.push_back(v);
    }
    if (exact_size && out.size() != exact_size)
      Fail(LineOf(*n), key, fmt::format("expected {}, got {} element(s)", expected, out.size()));
    return out;
  }
  std::optional<Eigen::Vector3d> Vector3(const std::string& key, const char* unit) {
    auto v = Numbers(key, unit, 3);
    if (!v) return std::nullopt;
    return Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
  }
  const toml::table* SubTable(const std::string& key) {
    const toml::node* n = Get(key);
    if (!n) return nullptr;
    if (!n->is_table()) Fail(LineOf(*n), key, fmt::format("expected a table, got {}", TypeName(*n)));
    return n->as_table();
  }

  [[noreturn]] void Missing(const std::string& key, const std::string& what) const {
    Fail(line_, "", fmt::format("missing required key '{}' ({})", key, what));
  }

  // Refuses every key that was not read.
  void Finish() const {
    for (auto&& [k, v] : table_) {
      const std::string key(k.str());
      if (!used_.count(key)) {
        std::vector<std::string> known(used_.begin(), used_.end());
        Fail(static_cast<int>(k.source().begin.line ? k.source().begin.line : LineOf(v)), key,
             fmt::format("unknown key (expected one of: {})", fmt::join(known, ", ")));
      }
    }
  }

 private:
  const std::string& file_;
  const toml::table& table_;
  std::string name_;
  int line_;
  std::set<std::string> used_;
};

// The table `key` of `parent` (or nullptr), checking its type.
const toml::table* ChildTable(Section& parent, const std::string& key) { return parent.SubTable(key); }

// Center of particle inside a curved wall of shape `s` centred at `c` (axis z)?
bool InsideShape(const TumblerGeometry& s, const Eigen::Vector3d& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = p - c;
  const double r = std::hypot(q.x(), q.y());
  switch (s.shape) {
    case TumblerShape::kSphere:
      return q.norm() <= s.diameter / 2.0;
    case TumblerShape::kCylinder:
      return r <= s.diameter / 2.0 && std::abs(q.z()) <= s.width / 2.0;
    case TumblerShape::kDoubleCone: {
      const double w = s.width / 2.0;
      if (std::abs(q.z()) > w) return false;
      const double re = s.equator_diameter / 2.0, rp = s.pole_diameter / 2.0;
      return r <= re - (re - rp) * std::abs(q.z()) / w;
    }
  }
  return false;
}

double ShapeVolume(const TumblerGeometry& s) {
  const double pi = std::numbers::pi;
  switch (s.shape) {
    case TumblerShape::kSphere:
      return pi * s.diameter * s.diameter * s.diameter / 6.0;
    case TumblerShape::kCylinder:
      return pi * s.diameter * s.diameter / 4.0 * s.width;
    case TumblerShape::kDoubleCone: {
      const double re = s.equator_diameter / 2.0, rp = s.pole_diameter / 2.0, w = s.width / 2.0;
      return 2.0 * pi * w / 3.0 * (re * re + re * rp + rp * rp);
    }
  }
  return 0.0;
}

// Reads the shape keys (shape, diameter / equator_diameter, pole_diameter, width) of a
// [tumbler] table or a curved [[wall]].
TumblerGeometry ReadShape(Section& sec, TumblerShape shape) {
  TumblerGeometry o;
  o.shape = shape;
  switch (shape) {
    case TumblerShape::kSphere:
      o.diameter = sec.RequiredPositive("diameter", "m");
      break;
    case TumblerShape::kCylinder:
      o.diameter = sec.RequiredPositive("diameter", "m");
      o.width = sec.RequiredPositive("width", "m, the axial length");
      break;
    case TumblerShape::kDoubleCone:
      o.equator_diameter = sec.RequiredPositive("equator_diameter", "m");
      o.pole_diameter = sec.RequiredPositive("pole_diameter", "m");
      o.width = sec.RequiredPositive("width", "m, the axial width 2W");
      if (o.pole_diameter > o.equator_diameter)
        sec.FailAt("pole_diameter", fmt::format("expected at most equator_diameter = {:g}, got {:g}",
                                                o.equator_diameter, o.pole_diameter));
      break;
  }
  return o;
}

TumblerShape ReadShapeName(Section& sec, const std::string& key, const char* choices) {
  auto name = sec.String(key, choices);
  if (!name) sec.Missing(key, fmt::format("a string: {}", choices));
  TumblerShape shape;
  if (!ParseTumblerShape(*name, &shape)) sec.FailAt(key, fmt::format("expected one of {}, got \"{}\"", choices, *name));
  return shape;
}

// [observe] passes = true | { ... } and residence = true | { ... } (observe_options.h).
template <class Enum>
Enum Choice(Section& sec, const std::string& key, Enum dflt,
            std::initializer_list<std::pair<const char*, Enum>> choices) {
  std::vector<std::string> names;
  for (const auto& c : choices) names.push_back(std::string("\"") + c.first + "\"");
  const std::string list = fmt::format("{}", fmt::join(names, " | "));
  const auto v = sec.String(key, list.c_str());
  if (!v) return dflt;
  for (const auto& c : choices)
    if (*v == c.first) return c.second;
  sec.FailAt(key, fmt::format("expected {}, got \"{}\"", list, *v));
}

// true | false | a table of options; returns whether the observer is on.
bool ObserverSwitch(const std::string& file, Section& obs, const std::string& key,
                    const std::function<void(Section&)>& read) {
  const toml::node* n = obs.Get(key);
  if (!n) return false;
  if (n->is_boolean()) return n->value<bool>().value();
  if (!n->is_table())
    obs.Fail(LineOf(*n), key,
             fmt::format("expected true, false or a table of options {{ ... }}, got {}", TypeName(*n)));
  Section sec(file, *n->as_table(), "observe." + key, LineOf(*n));
  read(sec);
  sec.Finish();
  return true;
}

// The keys the passes and residence observers share (how a stay in the bed is cut), then the
// whole options' check. Options: PassesOptions or ResidenceOptions.
template <class Options>
void ReadStayKeys(Section& s, Options* o) {
  o->tolerance = s.Positive("tolerance", "omega R").value_or(o->tolerance);
  o->tolerance_radius = Choice(s, "tolerance_radius", o->tolerance_radius,
                               {{"max", ToleranceRadius::kMax}, {"local", ToleranceRadius::kLocal}});
  o->bed_depth = s.Positive("bed_depth", "R").value_or(o->bed_depth);
  o->interval = s.Positive("interval", "T").value_or(o->interval);
  auto nonneg = [](double v) { return v >= 0; };
  o->min_stay = s.Checked("min_stay", "T", nonneg, "a number >= 0 (T)").value_or(o->min_stay);
  o->min_gap = s.Checked("min_gap", "T", nonneg, "a number >= 0 (T)").value_or(o->min_gap);
  o->coarsest = std::max(o->coarsest, o->interval);
  std::string why;
  if (!o->IsValid(&why)) s.Fail(s.line(), "", why);
}

void ReadPassesObserve(const std::string& file, Section& obs, ObserveSpec* spec) {
  PassesOptions& o = spec->passes_options;
  spec->passes = ObserverSwitch(file, obs, "passes", [&](Section& s) {
    o.wall_band = s.Positive("wall_band", "particle diameters").value_or(o.wall_band);
    o.z = Choice(s, "z", o.z, {{"entry", StayZ::kEntry}, {"mean", StayZ::kMean}, {"exit", StayZ::kExit}});
    o.wall = Choice(s, "wall", o.wall, {{"both", WallRule::kBoth}, {"after", WallRule::kAfter}});
    ReadStayKeys(s, &o);
  });
}

void ReadResidenceObserve(const std::string& file, Section& obs, ObserveSpec* spec) {
  ResidenceOptions& o = spec->residence_options;
  spec->residence = ObserverSwitch(file, obs, "residence", [&](Section& s) {
    o.method =
        Choice(s, "method", o.method, {{"wall", ResidenceMethod::kWall}, {"solid-body", ResidenceMethod::kSolidBody}});
    o.wall_band = s.Positive("wall_band", "tracer diameters").value_or(o.wall_band);
    ReadStayKeys(s, &o);
  });
}

// --- [material]
void ReadMaterial(const std::string& file, Section& top, Scene& scene) {
  const toml::table* mat_t = ChildTable(top, "material");
  if (!mat_t) top.Fail(1, "", "missing required table [material] (density, friction, restitution, collision_time)");
  Section mat(file, *mat_t, "material", LineOf(*mat_t));
  scene.material.density = mat.RequiredPositive("density", "kg/m^3");
  ContactInput& c = scene.material.contact;
  c.friction = mat.Checked(
                      "friction", "1", [](double v) { return v >= 0.0; }, "a number >= 0")
                   .value_or(0.0);
  c.wall_friction = mat.Checked(
      "wall_friction", "1", [](double v) { return v >= 0.0; }, "a number >= 0 (particle-wall mu; default: friction)");
  c.restitution = mat.Checked(
      "restitution", "1", [](double v) { return v > 0.0 && v <= 1.0; }, "a number in (0, 1]");
  c.collision_time = mat.Positive("collision_time", "s");
  c.stiffness = mat.Positive("stiffness", "N/m");
  c.damping = mat.Checked(
      "damping", "1/s", [](double v) { return v >= 0.0; }, "a number >= 0 (1/s)");
  c.tangential_stiffness = mat.Positive("tangential_stiffness", "N/m");
  if (auto law = mat.String("tangential_law", "\"cundall-strack\" or \"slip-direction\"")) {
    if (*law == "cundall-strack")
      scene.material.tangential_law = TangentialLaw::kCundallStrack;
    else if (*law == "slip-direction")
      scene.material.tangential_law = TangentialLaw::kSlipDirection;
    else
      mat.FailAt("tangential_law", fmt::format("expected \"cundall-strack\" or \"slip-direction\", got \"{}\"", *law));
  }
  mat.Finish();
}

// The tumbler's smallest size, which every bead must be much smaller than: D for a sphere,
// min(D, width) for a cylinder, min(D_p, width) for a double cone.
double SmallestSize(const TumblerGeometry& g) {
  if (g.shape == TumblerShape::kDoubleCone) return std::min(g.pole_diameter, g.width);
  if (g.shape == TumblerShape::kCylinder) return std::min(g.diameter, g.width);
  return g.diameter;
}

// --- [tumbler]; *rpm_line: where rpm is (or the table), for the check against dt.
TumblerSpec ReadTumbler(const std::string& file, const toml::table& tt, int* rpm_line) {
  Section tum(file, tt, "tumbler", LineOf(tt));
  *rpm_line = tt.get("rpm") ? LineOf(*tt.get("rpm")) : LineOf(tt);
  TumblerSpec spec;
  const TumblerShape shape = ReadShapeName(tum, "shape", "\"sphere\", \"double-cone\", \"cylinder\"");
  spec.geometry = ReadShape(tum, shape);
  if (auto w = tum.String("wall", "\"smooth\" or \"rough\"")) {
    if (*w == "smooth")
      spec.wall = WallSurface::kSmooth;
    else if (*w == "rough")
      spec.wall = WallSurface::kRough;
    else
      tum.FailAt("wall", fmt::format("expected \"smooth\" or \"rough\", got \"{}\"", *w));
  }
  spec.wall_bead_diameter = tum.Positive("wall_bead_diameter", "m");
  if (spec.wall_bead_diameter && spec.wall != WallSurface::kRough)
    tum.FailAt("wall_bead_diameter", "expected wall = \"rough\" (a smooth wall has no wall beads)");
  if (spec.wall_bead_diameter && *spec.wall_bead_diameter * 4.0 > SmallestSize(spec.geometry))
    tum.FailAt("wall_bead_diameter",
               fmt::format("expected a bead much smaller than the tumbler (at most 1/4 of {:g} m), got {:g} m",
                           SmallestSize(spec.geometry), *spec.wall_bead_diameter));
  spec.rpm = tum.Checked(
                    "rpm", "rev/min", [](double v) { return v >= 0.0; }, "a number >= 0 (rev/min)")
                 .value_or(0.0);
  auto fill = tum.Checked(
      "fill", "1", [](double v) { return v > 0.0 && v < 1.0; }, "a number in (0, 1)");
  if (!fill) tum.Missing("fill", "the fill fraction, a number in (0, 1)");
  spec.fill = *fill;
  tum.Finish();
  return spec;
}

// --- [particles] of a tumbler scene: the beads, band and tracers; a bead much smaller than
// the tumbler.
void ReadBed(Section& par, const TumblerSpec& spec, Scene& scene) {
  scene.bed.diameter = par.RequiredPositive("diameter", "m");
  if (auto band = par.Numbers("band", "m, [z1, z2]", 2)) {
    if (!((*band)[0] < (*band)[1]))
      par.FailAt("band", fmt::format("expected [z1, z2] with z1 < z2, got [{:g}, {:g}]", (*band)[0], (*band)[1]));
    scene.bed.band_z1 = (*band)[0];
    scene.bed.band_z2 = (*band)[1];
  }
  scene.bed.tracer_diameter = par.Positive("tracer_diameter", "m");
  if (auto n = par.Integer("tracers")) {
    if (*n < 0 || *n > kMaxTracers)
      par.FailAt("tracers", fmt::format("expected a number of tracer beads in 0..{}, got {}", kMaxTracers, *n));
    scene.bed.tracers = static_cast<int>(*n);
    if (*n == 0 && scene.bed.tracer_diameter)
      par.FailAt("tracers", "expected >= 1 with tracer_diameter (0 tracers: leave tracer_diameter out)");
    if (*n > 0 && !scene.bed.tracer_diameter) scene.bed.tracer_diameter = scene.bed.diameter;
  } else if (scene.bed.tracer_diameter) {
    scene.bed.tracers = 1;
  }
  scene.bed.tracer_near = par.Vector3("tracer_near", "m, [x, y, z]");
  if (scene.bed.tracer_near && scene.bed.tracers != 1)
    par.FailAt("tracer_near", "expected one tracer: give tracer_diameter (tracers = 1)");
  if (scene.bed.tracer_near) {
    const Tumbler tt(spec.geometry);
    const Eigen::Vector3d& q = *scene.bed.tracer_near;
    if (!(std::abs(q.z()) < tt.half_width() && std::hypot(q.x(), q.y()) < tt.Radius(q.z())))
      par.FailAt("tracer_near",
                 fmt::format("expected a point inside the tumbler (m), got [{:g}, {:g}, {:g}]", q.x(), q.y(), q.z()));
  }
  par.Finish();
  const double max_d = std::max(scene.bed.diameter, scene.bed.tracer_diameter.value_or(0.0));
  const double min_size = SmallestSize(spec.geometry);
  if (max_d * 4.0 > min_size)
    par.FailAt(scene.bed.tracer_diameter && *scene.bed.tracer_diameter == max_d ? "tracer_diameter" : "diameter",
               fmt::format("expected a bead much smaller than the tumbler (at most 1/4 of {:g} m), got {:g} m",
                           min_size, max_d));
}

// --- [fill] (optional)
void ReadFill(const std::string& file, Section& top, Scene& scene) {
  const toml::table* ft = ChildTable(top, "fill");
  if (!ft) return;
  Section fs(file, *ft, "fill", LineOf(*ft));
  scene.fill.packing_fraction =
      fs.Checked(
            "packing_fraction", "1", [](double v) { return v > 0.0 && v <= 0.74; }, "a number in (0, 0.74]")
          .value_or(scene.fill.packing_fraction);
  scene.fill.settle_speed = fs.Positive("settle_speed", "m/s").value_or(scene.fill.settle_speed);
  scene.fill.settle_max_time = fs.Positive("settle_max_time", "s").value_or(scene.fill.settle_max_time);
  scene.fill.match_level = fs.Bool("match_level").value_or(scene.fill.match_level);
  scene.fill.fill_tolerance = fs.Checked(
                                    "fill_tolerance", "1", [](double v) { return v >= 0.0005 && v <= 0.1; },
                                    "a number in [0.0005, 0.1] (fill fraction)")
                                  .value_or(scene.fill.fill_tolerance);
  if (auto k = fs.Integer("max_settles")) {
    if (*k < 1 || *k > 10) fs.FailAt("max_settles", fmt::format("expected an integer in [1, 10], got {}", *k));
    scene.fill.max_settles = static_cast<int>(*k);
  }
  fs.Finish();
}

// The bed's size, estimated as BedParticleCount does, before anything is built for it: between
// kMinBeads and kMaxBeads.
void CheckBedSize(const std::string& file, const Section& par, const toml::table& tt, const Scene& scene) {
  const TumblerSpec& spec = *scene.tumbler;
  const TumblerShape shape = spec.geometry.shape;
  const double d = scene.bed.diameter;
  const double beads =
      spec.fill * scene.fill.packing_fraction * ShapeVolume(spec.geometry) / (std::numbers::pi * d * d * d / 6.0);
  if (!(beads <= kMaxBeads))
    par.FailAt("diameter",
               fmt::format("the {} of {:.3g} m^3, {:g} full of {:g} m beads, holds {:.3g} beads; at most "
                           "{:g} can be simulated here (larger beads, a smaller tumbler, or `tumbler "
                           "export liggghts` for a cluster)",
                           tumbler::ToString(shape), ShapeVolume(spec.geometry), spec.fill, d, beads, kMaxBeads));
  if (beads < kMinBeads) {
    const toml::node* fill_node = tt.get("fill");
    throw InputError(fmt::format(
        "{}:{}: [tumbler] fill: {:g} of the {} holds {:.3g} beads of {:g} m; a bed needs "
        "at least {:g} (a larger fill or smaller beads)",
        file, fill_node ? LineOf(*fill_node) : LineOf(tt), spec.fill, tumbler::ToString(shape), beads, d, kMinBeads));
  }
}

// The tumbler layout: [tumbler], [particles], [fill]. Returns the smallest bead diameter.
double ReadTumblerLayout(const std::string& file, Section& top, Scene& scene, int* rpm_line) {
  const toml::table* tt = ChildTable(top, "tumbler");
  scene.tumbler = ReadTumbler(file, *tt, rpm_line);
  const toml::table* pt = ChildTable(top, "particles");
  if (!pt) top.Fail(1, "", "missing required table [particles] (diameter)");
  Section par(file, *pt, "particles", LineOf(*pt));
  ReadBed(par, *scene.tumbler, scene);
  double min_diameter = scene.bed.diameter;
  if (scene.bed.tracer_diameter) min_diameter = std::min(min_diameter, *scene.bed.tracer_diameter);
  ReadFill(file, top, scene);
  CheckBedSize(file, par, *tt, scene);
  return min_diameter;
}

// --- [[particle]] of an explicit scene
void ReadParticles(const std::string& file, Section& top, Scene& scene) {
  if (const toml::node* pn = top.Get("particle")) {
    if (!pn->is_array_of_tables())
      top.Fail(LineOf(*pn), "particle", "expected [[particle]] entries (an array of tables)");
    for (const toml::node& e : *pn->as_array()) {
      const toml::table& t = *e.as_table();
      Section ps(file, t, "particle", LineOf(t));
      ParticleSpec p;
      p.line = ps.line();
      auto pos = ps.Vector3("position", "m");
      if (!pos) ps.Missing("position", "[x, y, z] in m");
      p.position = *pos;
      p.velocity = ps.Vector3("velocity", "m/s").value_or(Eigen::Vector3d::Zero());
      p.angular_velocity = ps.Vector3("angular_velocity", "rad/s").value_or(Eigen::Vector3d::Zero());
      p.diameter = ps.RequiredPositive("diameter", "m");
      if (auto s = ps.Integer("species")) {
        if (*s < 0 || *s > 1000) ps.FailAt("species", fmt::format("expected an integer in [0, 1000], got {}", *s));
        p.species = static_cast<std::int32_t>(*s);
      }
      ps.Finish();
      scene.particles.push_back(p);
    }
  }
  if (scene.particles.empty()) top.Fail(1, "", "expected at least one [[particle]] entry");
}

// --- [[wall]] of an explicit scene
void ReadWalls(const std::string& file, Section& top, Scene& scene) {
  const toml::node* wn = top.Get("wall");
  if (!wn) return;
  if (!wn->is_array_of_tables()) top.Fail(LineOf(*wn), "wall", "expected [[wall]] entries (an array of tables)");
  for (const toml::node& e : *wn->as_array()) {
    const toml::table& t = *e.as_table();
    Section ws(file, t, "wall", LineOf(t));
    WallSpec w;
    w.line = ws.line();
    auto type = ws.String("type", "\"plane\", \"sphere\", \"cylinder\", \"double-cone\"");
    if (!type) ws.Missing("type", "\"plane\", \"sphere\", \"cylinder\" or \"double-cone\"");
    if (*type == "plane") {
      w.kind = WallKind::kPlane;
      auto point = ws.Vector3("point", "m");
      if (!point) ws.Missing("point", "[x, y, z] in m");
      auto normal = ws.Vector3("normal", "1, toward the particles");
      if (!normal) ws.Missing("normal", "[nx, ny, nz], toward the particles");
      if (!(normal->norm() > 0.0)) ws.FailAt("normal", "expected a non-zero vector, got [0, 0, 0]");
      w.point = *point;
      w.normal = normal->normalized();
    } else {
      TumblerShape shape;
      if (!ParseTumblerShape(*type, &shape))
        ws.FailAt("type",
                  fmt::format("expected \"plane\", \"sphere\", \"cylinder\" or \"double-cone\", got \"{}\"", *type));
      w.kind = shape == TumblerShape::kSphere     ? WallKind::kSphere
               : shape == TumblerShape::kCylinder ? WallKind::kCylinder
                                                  : WallKind::kDoubleCone;
      w.geometry = ReadShape(ws, shape);
      w.center = ws.Vector3("center", "m").value_or(Eigen::Vector3d::Zero());
      w.rpm = ws.Number("rpm", "rev/min").value_or(0.0);
    }
    ws.Finish();
    scene.walls.push_back(w);
  }
}

// Every particle centre inside every wall, and no two particles at the same place (their
// contact has no normal: a NaN force at the first step). Sorted by x, each compared with the
// ones within the coincidence distance.
void CheckParticlePlaces(const std::string& file, const Scene& scene) {
  for (const ParticleSpec& p : scene.particles) {
    for (const WallSpec& w : scene.walls) {
      bool inside;
      if (w.kind == WallKind::kPlane)
        inside = (p.position - w.point).dot(w.normal) >= 0.0;
      else
        inside = InsideShape(w.geometry, w.center, p.position);
      if (!inside)
        throw InputError(
            fmt::format("{}:{}: [[particle]] position: [{:g}, {:g}, {:g}] is outside the {} wall given at line {}",
                        file, p.line, p.position.x(), p.position.y(), p.position.z(), ToString(w.kind), w.line));
    }
  }
  std::vector<std::size_t> order(scene.particles.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return scene.particles[a].position.x() < scene.particles[b].position.x();
  });
  for (std::size_t a = 0; a < order.size(); ++a) {
    const ParticleSpec& p = scene.particles[order[a]];
    for (std::size_t b = a + 1; b < order.size(); ++b) {
      const ParticleSpec& q = scene.particles[order[b]];
      const double eps = 1e-3 * std::min(p.diameter, q.diameter);
      if (q.position.x() - p.position.x() > eps) break;
      if ((q.position - p.position).norm() <= eps) {
        const ParticleSpec& first = p.line < q.line ? p : q;
        const ParticleSpec& second = p.line < q.line ? q : p;
        throw InputError(
            fmt::format("{}:{}: [[particle]] position: [{:g}, {:g}, {:g}] coincides with the particle "
                        "at line {} (centres {:.3g} m apart); particles must not share a place",
                        file, second.line, second.position.x(), second.position.y(), second.position.z(), first.line,
                        (q.position - p.position).norm()));
      }
    }
  }
}

// The explicit layout: [[particle]], [[wall]]. Returns the smallest bead diameter.
double ReadExplicitLayout(const std::string& file, Section& top, Scene& scene) {
  ReadParticles(file, top, scene);
  ReadWalls(file, top, scene);
  double min_diameter = scene.particles.front().diameter;
  for (const ParticleSpec& p : scene.particles) min_diameter = std::min(min_diameter, p.diameter);
  CheckParticlePlaces(file, scene);
  return min_diameter;
}

// --- contact parameters (they need the bead mass); errors name the [material] key.
void DeriveSceneContact(const std::string& file, Section& top, double min_diameter, Scene& scene) {
  try {
    scene.contact = DeriveContact(scene.material.contact, SphereMass(scene.material.density, min_diameter));
  } catch (const ContactError& e) {
    const toml::table* mat_t = ChildTable(top, "material");
    const Section mat(file, *mat_t, "material", LineOf(*mat_t));
    if (mat.Has(e.key())) mat.FailAt(e.key(), e.what());
    mat.Fail(mat.line(), "", e.what());
  }
}

// --- [integration]: the time step (dt or steps per collision) and the run's length.
void ReadIntegration(const std::string& file, Section& top, int rpm_line, Scene& scene) {
  const double t_c = scene.contact.particle.collision_time;
  const toml::table* it = ChildTable(top, "integration");
  if (!it) top.Fail(1, "", "missing required table [integration] (dt or steps_per_collision, duration or rotations)");
  Section integ(file, *it, "integration", LineOf(*it));
  auto dt = integ.Positive("dt", "s");
  auto spc = integ.Checked(
      "steps_per_collision", "1", [](double v) { return v > 5.0 && v <= kMaxStepsPerCollision; },
      "a number in (5, 10000]");
  if (dt && spc) integ.FailAt("steps_per_collision", "give either dt or steps_per_collision, not both");
  if (!dt && !spc) integ.Missing("dt", "s, or steps_per_collision");
  if (dt) {
    if (!(*dt < t_c / 5.0))
      integ.FailAt("dt", fmt::format("expected a time step below the collision time / 5 = {:g} s "
                                     "(t_c = {:g} s), got {:g} s",
                                     t_c / 5.0, t_c, *dt));
    scene.integration.dt = *dt;
  } else {
    scene.integration.steps_per_collision = spc;
    scene.integration.dt = t_c / *spc;
  }
  scene.integration.duration = integ.Positive("duration", "s");
  scene.integration.rotations = integ.Positive("rotations", "1");
  if (scene.integration.duration && scene.integration.rotations)
    integ.FailAt("rotations", "give either duration or rotations, not both");
  if (scene.integration.rotations && !scene.tumbler)
    integ.FailAt("rotations", "expected duration: rotations needs a [tumbler]");
  if (scene.integration.rotations && scene.tumbler && !(scene.tumbler->rpm > 0.0))
    integ.FailAt("rotations", "expected duration: the tumbler does not rotate (rpm = 0)");
  if (!scene.integration.duration && !scene.integration.rotations)
    integ.Missing("duration", scene.tumbler ? "s, or rotations" : "s");
  const char* key = scene.integration.rotations ? "rotations" : "duration";
  const double steps = scene.run_time() / scene.integration.dt;
  if (!(steps <= kMaxSteps))
    integ.FailAt(key, fmt::format("{:g} s of run at dt = {:g} s is {:.3g} steps; at most {:g} steps can run",
                                  scene.run_time(), scene.integration.dt, steps, kMaxSteps));
  if (scene.tumbler) {
    // The wall's rim must move less than half a bead per step, as every bead must.
    const double rim = scene.tumbler->omega() * 0.5 *
                       std::max({scene.tumbler->geometry.diameter, scene.tumbler->geometry.equator_diameter}) *
                       scene.integration.dt;
    if (!(rim <= 0.5 * scene.bed.diameter))
      throw InputError(
          fmt::format("{}:{}: [tumbler] rpm: expected a rate the time step can follow: at {:g} "
                      "rev/min the rim moves {:.3g} bead diameters per step of {:g} s (at most 0.5)",
                      file, rpm_line, scene.tumbler->rpm, rim / scene.bed.diameter, scene.integration.dt));
  }
  integ.Finish();
}

// --- [observe]: which observers run, and their options.
void ReadObserve(const std::string& file, Section& top, Scene& scene) {
  const toml::table* ot = ChildTable(top, "observe");
  if (!ot) return;
  Section obs(file, *ot, "observe", LineOf(*ot));
  ReadPassesObserve(file, obs, &scene.observe);
  ReadResidenceObserve(file, obs, &scene.observe);
  scene.observe.repose = obs.Bool("repose").value_or(false);
  if (const toml::node* fn = obs.Get("field")) {
    if (fn->is_boolean()) {
      if (fn->value<bool>().value()) scene.observe.field = FieldObserveSpec{};
    } else if (fn->is_table()) {
      Section fs(file, *fn->as_table(), "observe.field", LineOf(*fn));
      FieldObserveSpec f;
      f.bin = fs.Positive("bin", "particle diameters").value_or(f.bin);
      if (auto ev = fs.Integer("every")) {
        if (*ev < 1) fs.FailAt("every", fmt::format("expected an integer >= 1 (steps), got {}", *ev));
        f.every = static_cast<int>(*ev);
      }
      fs.Finish();
      scene.observe.field = f;
    } else {
      obs.Fail(LineOf(*fn), "field",
               fmt::format("expected a table {{ bin = ..., every = ... }} or true, got {}", TypeName(*fn)));
    }
  }
  if (auto br = obs.Numbers("band_rotations", "rotations")) {
    for (double r : *br)
      if (r < 0) obs.FailAt("band_rotations", fmt::format("expected rotations >= 0, got {:g}", r));
    scene.observe.band_rotations = *br;
  }
  if (auto s = obs.Numbers("sections", "m")) scene.observe.sections = *s;
  obs.Finish();
  if (scene.observe.any() && !scene.tumbler) obs.Fail(obs.line(), "", "[observe] needs a [tumbler] scene");
  if (scene.observe.residence && !scene.bed.tracer_diameter)
    obs.FailAt("residence", "expected a tracer: give [particles] tracer_diameter");
  if (!scene.observe.band_rotations.empty() && !scene.bed.has_band())
    obs.FailAt("band_rotations", "expected a band: give [particles] band = [z1, z2]");
}

// --- [output]: snapshot and checkpoint intervals, at least one time step.
void ReadOutput(const std::string& file, Section& top, Scene& scene) {
  const toml::table* ot = ChildTable(top, "output");
  if (!ot) return;
  Section out(file, *ot, "output", LineOf(*ot));
  scene.output.snapshot_interval = out.Positive("snapshot_interval", "s");
  scene.output.checkpoint_interval = out.Positive("checkpoint_interval", "s");
  for (const char* key : {"snapshot_interval", "checkpoint_interval"}) {
    const auto& v =
        std::string(key) == "snapshot_interval" ? scene.output.snapshot_interval : scene.output.checkpoint_interval;
    if (v && *v < scene.integration.dt)
      out.FailAt(key, fmt::format("expected at least one time step ({:g} s), got {:g} s", scene.integration.dt, *v));
  }
  out.Finish();
}

}  // namespace

Scene ParseScene(const std::string& text, const std::string& name) {
  Scene scene;
  scene.source_name = name;
  scene.source_text = text;
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::string what(e.description());
    throw InputError(fmt::format("{}:{}: TOML syntax error: {}", name, e.source().begin.line, what));
  }
  const std::string& file = scene.source_name;
  Section top(file, root, "", 1);

  // --- top level
  if (auto g = top.Vector3("gravity", "m/s^2")) scene.gravity = *g;
  if (auto s = top.Integer("seed")) {
    if (*s < 0) top.FailAt("seed", fmt::format("expected an integer >= 0, got {}", *s));
    scene.seed = static_cast<std::uint64_t>(*s);
  }
  ReadMaterial(file, top, scene);

  // --- layout
  const bool has_tumbler = top.Has("tumbler");
  const bool has_explicit = top.Has("particle") || top.Has("wall");
  if (has_tumbler && has_explicit) {
    const toml::node* n = root.get(top.Has("particle") ? "particle" : "wall");
    top.Fail(LineOf(*n), top.Has("particle") ? "particle" : "wall",
             "a scene has either a [tumbler] or explicit [[particle]]/[[wall]] entries, not both");
  }
  if (!has_tumbler && !has_explicit) top.Fail(1, "", "expected a [tumbler] table or explicit [[particle]] entries");
  int rpm_line = 1;  // where [tumbler] rpm is (or the table), for the check against dt
  const double min_diameter =
      has_tumbler ? ReadTumblerLayout(file, top, scene, &rpm_line) : ReadExplicitLayout(file, top, scene);
  scene.reference_diameter = min_diameter;
  DeriveSceneContact(file, top, min_diameter, scene);
  ReadIntegration(file, top, rpm_line, scene);
  ReadObserve(file, top, scene);
  ReadOutput(file, top, scene);
  // Unknown top-level keys/tables (a [fill] in an explicit scene is unknown there too).
  top.Finish();
  return scene;
}

Scene LoadScene(const std::filesystem::path& path) {
  CheckInputFile(path, "a scene file (TOML)");
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxSceneBytes)
    throw InputError(
        fmt::format("{}: {} bytes; a scene file is at most {} MB of TOML", path.string(), bytes, kMaxSceneBytes >> 20));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot read the scene file (permissions?)", path.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseScene(ss.str(), path.string());
}

std::size_t BedParticleCount(const Scene& scene) {
  if (!scene.tumbler) return scene.particles.size();
  const double d = scene.bed.diameter;
  const double vp = std::numbers::pi * d * d * d / 6.0;
  const double n = scene.tumbler->fill * scene.fill.packing_fraction * ShapeVolume(scene.tumbler->geometry) / vp;
  return n <= kMaxBeads ? static_cast<std::size_t>(std::llround(n))
                        : static_cast<std::size_t>(kMaxBeads);  // ParseScene refused more
}

}  // namespace tumbler::sim
