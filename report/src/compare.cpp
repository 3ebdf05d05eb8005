// Experiment vs simulation: read both sides through the store, analyse both with the same code,
// compare bin by bin.
#include "tumbler/report/compare.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include <fmt/format.h>

#include "drift_stats.h"
#include "seed_spread.h"
#include "tumbler/core/cycle.h"
#include "tumbler/core/error.h"
#include "tumbler/core/image_header.h"
#include "tumbler/core/observations.h"

namespace tumbler::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string FileName(const std::filesystem::path& p) { return p.filename().string(); }

// "a.h5 + b.h5": the files of a side, in messages.
std::string Names(const std::vector<std::filesystem::path>& paths) {
  std::string s;
  for (const auto& p : paths) s += (s.empty() ? "" : " + ") + FileName(p);
  return s;
}
std::string SideName(const SideAnalysis& side) { return side.paths.empty() ? FileName(side.path) : Names(side.paths); }

// A numeric column as doubles (float64 or int64); nullptr-equivalent: false when absent.
bool NumericColumn(const ObservationTable& t, const std::string& name, std::vector<double>* out, std::string* unit) {
  const Column* c = t.Find(name);
  if (c == nullptr) return false;
  if (c->type == ColumnType::kFloat64) {
    *out = c->real;
  } else {
    out->assign(c->integer.begin(), c->integer.end());
  }
  if (unit != nullptr) *unit = c->unit;
  return true;
}

// The files of one side. A table present in several files is read as one: their rows
// concatenated (same columns, same types, in the same order), e.g. the passes of two videos or
// the band of two photo series. File-relative image attributes are resolved per file.
class Sources {
 public:
  explicit Sources(const std::vector<std::filesystem::path>& paths) {
    for (const auto& p : paths) readers_.emplace_back(p);  // InputError: unreadable
  }
  const std::vector<StoreReader>& readers() const { return readers_; }
  bool has_table(const std::string& name) const {
    return std::any_of(readers_.begin(), readers_.end(), [&](const StoreReader& r) { return r.has_table(name); });
  }
  std::vector<std::string> table_names() const {
    std::vector<std::string> names;
    for (const auto& r : readers_) {
      for (auto& n : r.table_names()) {
        if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
      }
    }
    return names;
  }
  // InputError when a file's table is malformed or the files' columns do not match.
  ObservationTable ReadTable(const std::string& name) const {
    std::optional<ObservationTable> out;
    for (const auto& r : readers_) {
      if (!r.has_table(name)) continue;
      ObservationTable t = r.ReadTable(name);
      ResolveImages(r.path(), &t);
      if (!out) {
        out = std::move(t);
        continue;
      }
      Append(r.path(), std::move(t), &*out);
    }
    if (!out) throw InputError("/observations/" + name + ": no such table");
    return *out;
  }

 private:
  static void ResolveImages(const std::filesystem::path& file, ObservationTable* t) {
    for (const char* key : {"image", "images", "photo", "render"}) {
      auto it = t->attributes.find(key);
      if (it == t->attributes.end()) continue;
      std::stringstream ss(it->second);
      std::string item, joined;
      while (std::getline(ss, item, ';')) {
        if (item.empty()) continue;
        std::filesystem::path q(item);
        if (q.is_relative()) q = file.parent_path() / q;
        joined += (joined.empty() ? "" : ";") + q.string();
      }
      it->second = joined;
    }
  }
  static void Append(const std::filesystem::path& file, ObservationTable t, ObservationTable* out) {
    const std::string where = FileName(file) + ": /observations/" + t.name;
    if (t.columns.size() != out->columns.size())
      throw InputError(fmt::format("{}: {} columns, but the side's first file has {}", where, t.columns.size(),
                                   out->columns.size()));
    for (std::size_t k = 0; k < t.columns.size(); ++k) {
      Column& a = out->columns[k];
      Column& b = t.columns[k];
      // int64 and bool columns concatenate (booleans were int64 0 / 1 in older files)
      const bool both_integer = a.type != ColumnType::kFloat64 && b.type != ColumnType::kFloat64;
      if (a.name != b.name || (a.type != b.type && !both_integer))
        throw InputError(
            fmt::format("{}: column {} is '{}', but the side's first file has '{}'", where, k, b.name, a.name));
      a.real.insert(a.real.end(), b.real.begin(), b.real.end());
      a.integer.insert(a.integer.end(), b.integer.begin(), b.integer.end());
    }
    for (auto& [key, value] : t.attributes) {
      auto it = out->attributes.find(key);
      if (it == out->attributes.end()) {
        out->attributes[key] = value;
      } else if (it->second != value && (key == "image" || key == "images" || key == "photo" || key == "render")) {
        it->second += ";" + value;
      }
    }
  }

  std::vector<StoreReader> readers_;
};

// Reads a table, recording why it cannot be used. nullopt when absent or malformed.
std::optional<ObservationTable> TryTable(const Sources& reader, const std::string& name, const std::string& what,
                                         SideAnalysis* side) {
  const std::string where = SideName(*side) + ": /observations/" + name;
  if (!reader.has_table(name)) {
    side->missing.push_back(where + ": no such table (" + what + ")");
    return std::nullopt;
  }
  try {
    ObservationTable t = reader.ReadTable(name);
    if (t.rows() == 0) {
      side->missing.push_back(where + ": the table is empty (" + what + ")");
      return std::nullopt;
    }
    return t;
  } catch (const InputError& e) {
    side->missing.push_back(std::string(e.what()) + " (" + what + ")");
    return std::nullopt;
  }
}

// Checks that the named columns exist; records the first that does not.
bool NeedColumns(const ObservationTable& t, std::initializer_list<const char*> names, const std::string& what,
                 SideAnalysis* side) {
  for (const char* n : names) {
    if (t.Find(n) == nullptr) {
      side->missing.push_back(SideName(*side) + ": /observations/" + t.name + "/" + n + ": no such dataset (" + what +
                              ")");
      return false;
    }
  }
  return true;
}

void CheckUnit(const std::string& unit, const std::string& expected, const std::string& dataset, SideAnalysis* side) {
  if (!unit.empty() && unit != expected) {
    side->warnings.push_back(SideName(*side) + ": " + dataset + ": unit '" + unit + "', expected '" + expected +
                             "'; values used as " + expected);
  }
}

void ReadDrift(const Sources& reader, const CompareOptions& options, double bin_width, SideAnalysis* side) {
  const std::string what = "axial drift, Figs. 9a and 13";
  auto t = TryTable(reader, tables::kPasses, what, side);
  if (!t || !NeedColumns(*t, {"z", "dz"}, what, side)) return;
  const TumblerInfo& g = side->tumbler;
  if (!g.known || g.particle_diameter <= 0.0) {
    side->missing.push_back(SideName(*side) +
                            ": /meta: no tumbler geometry and particle "
                            "diameter (needed for z/w and dz/d; " +
                            what + ")");
    return;
  }
  if (auto src = t->attributes.find("cycle_source"); src != t->attributes.end()) {
    PassCycle pc;
    pc.source = src->second;
    auto num = [&](const char* key) {
      const auto it = t->attributes.find(key);
      if (it == t->attributes.end()) return kNaN;
      try {
        return std::stod(it->second);
      } catch (const std::exception&) {
        return kNaN;
      }
    };
    if (auto o = t->attributes.find("cycle_origin"); o != t->attributes.end()) pc.origin = o->second;
    pc.offset_over_T = num("cycle_offset") / num("period");
    pc.integer_fraction = num("integer_fraction");
    side->pass_cycle = pc;
  }
  if (g.rpm > 0.0) {
    const double period = 60.0 / g.rpm;
    const core::WallCycle wc =
        core::WallCycleFromPasses(*t, Tumbler(g.tumbler), g.level, period, options.cycle_skip_rotations * period,
                                  options.cycle_count_offset_over_T);
    if (wc.ok)
      side->wall_cycle = wc;
    else if (wc.candidates > 0)  // intervals there were, too few of them single cycles
      side->missing.push_back(SideName(*side) + ": wall cycle not measured: " + wc.note);
  }
  std::vector<double> z, dz;
  std::string unit_z, unit_dz;
  NumericColumn(*t, "z", &z, &unit_z);
  NumericColumn(*t, "dz", &dz, &unit_dz);
  CheckUnit(unit_z, "m", "/observations/passes/z", side);
  CheckUnit(unit_dz, "m", "/observations/passes/dz", side);
  std::size_t dropped = 0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    if (!std::isfinite(z[i]) || !std::isfinite(dz[i])) {
      ++dropped;
      continue;
    }
    const double sign = options.fold && z[i] < 0.0 ? -1.0 : 1.0;
    side->z_over_w.push_back(sign * z[i] / g.half_width);
    side->dz_over_d.push_back(sign * dz[i] / g.particle_diameter);
  }
  if (dropped > 0) {
    side->warnings.push_back(
        fmt::format("{}: /observations/passes: {} rows with NaN/inf skipped", SideName(*side), dropped));
  }
  if (side->z_over_w.empty()) {
    side->missing.push_back(SideName(*side) + ": /observations/passes: no finite rows (" + what + ")");
    return;
  }
  if (!(bin_width > 0.0)) bin_width = options.bin_width_d * g.particle_diameter / g.half_width;
  detail::DriftStats s = detail::ComputeDriftStats(side->z_over_w, side->dz_over_d, bin_width, options);
  side->bins = std::move(s.bins);
  side->fit = std::move(s.fit);
  side->master = std::move(s.master);
  side->peak = std::move(s.peak);
  if (!side->fit.ok) {
    side->missing.push_back(SideName(*side) + ": weighted fit not computed: " + side->fit.note);
  }
  if (!side->master.ok) {
    side->missing.push_back(SideName(*side) + ": master curve not computed: " + side->master.note);
  } else if (!side->master.note.empty()) {
    side->warnings.push_back(SideName(*side) + ": master curve: " + side->master.note);
  }
}

void ReadBand(const Sources& reader, SideAnalysis* side) {
  const std::string what = "band centre vs rotations, Fig. 5";
  auto t = TryTable(reader, tables::kBand, what, side);
  if (!t || !NeedColumns(*t, {"rotations", "center"}, what, side)) return;
  std::vector<double> rot, center, sigma, err;
  std::string unit;
  NumericColumn(*t, "rotations", &rot, nullptr);
  NumericColumn(*t, "center", &center, &unit);
  CheckUnit(unit, "m", "/observations/band/center", side);
  const bool has_sigma = NumericColumn(*t, "sigma", &sigma, nullptr);
  const bool has_err = NumericColumn(*t, "center_err", &err, nullptr);
  if (!has_err) {
    side->warnings.push_back(SideName(*side) +
                             ": /observations/band/center_err: absent; band centres compared "
                             "without uncertainty");
  }
  for (std::size_t i = 0; i < rot.size(); ++i) {
    if (!std::isfinite(rot[i]) || !std::isfinite(center[i])) continue;
    BandPoint p;
    p.rotations = rot[i];
    p.center = center[i];
    p.sigma = has_sigma ? sigma[i] : kNaN;
    p.center_err = has_err ? err[i] : kNaN;
    side->band.push_back(p);
  }
  std::stable_sort(side->band.begin(), side->band.end(),
                   [](const BandPoint& a, const BandPoint& b) { return a.rotations < b.rotations; });
}

void ReadSections(const Sources& reader, const std::vector<std::filesystem::path>& extra_images, SideAnalysis* side) {
  const std::string what = "band edges vs depth in yz sections, Fig. 2";
  std::vector<std::filesystem::path> images = extra_images;
  auto t = TryTable(reader, tables::kSectionBand, what, side);
  if (t && NeedColumns(*t, {"plane_x", "depth", "left", "right"}, what, side)) {
    std::vector<double> px, depth, left, right;
    NumericColumn(*t, "plane_x", &px, nullptr);
    NumericColumn(*t, "depth", &depth, nullptr);
    NumericColumn(*t, "left", &left, nullptr);
    NumericColumn(*t, "right", &right, nullptr);
    std::map<double, SectionPlane> planes;
    for (std::size_t i = 0; i < px.size(); ++i) {
      SectionPlane& p = planes[px[i]];
      p.plane_x = px[i];
      p.depth.push_back(depth[i]);
      p.left.push_back(left[i]);
      p.right.push_back(right[i]);
    }
    for (auto& [x, p] : planes) side->sections.push_back(std::move(p));
    // Photos / renders the table refers to: attribute "image" (several separated by ';'),
    // relative to the observation file's folder.
    for (const char* key : {"image", "images", "photo", "render"}) {
      auto it = t->attributes.find(key);
      if (it == t->attributes.end()) continue;
      std::stringstream ss(it->second);
      std::string item;
      while (std::getline(ss, item, ';')) {
        if (item.empty()) continue;
        images.emplace_back(item);  // already resolved against its file's folder (Sources)
      }
    }
  }
  for (const auto& p : images) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) {
      CheckImagePixels(p);  // the figure script decodes it: refuse a huge one up front
      side->section_images.push_back(p);
    } else {
      side->missing.push_back(SideName(*side) + ": cross-section image " + p.string() + ": no such file (Fig. 2)");
    }
  }
}

void ReadResidence(const Sources& reader, SideAnalysis* side) {
  const std::string what = "residence times, Table II";
  auto t = TryTable(reader, tables::kResidence, what, side);
  if (!t || !NeedColumns(*t, {"tau_over_T"}, what, side)) return;
  std::vector<double> tau, tau_fl;
  NumericColumn(*t, "tau_over_T", &tau, nullptr);
  const bool has_fl = NumericColumn(*t, "tau_fl_over_T", &tau_fl, nullptr);
  auto finite = [](const std::vector<double>& v) {
    std::vector<double> out;
    for (double x : v) {
      if (std::isfinite(x)) out.push_back(x);
    }
    return out;
  };
  const detail::Summary s = detail::Summarize(finite(tau));
  ResidenceStats r;
  r.passes = s.n;
  r.tau_mean = s.mean;
  r.tau_sd = s.sd;
  if (auto it = t->attributes.find("method"); it != t->attributes.end()) r.method = it->second;
  if (has_fl) {
    const detail::Summary f = detail::Summarize(finite(tau_fl));
    r.tau_fl_mean = f.mean;
    r.tau_fl_sd = f.sd;
    std::vector<double> cyc;
    for (std::size_t i = 0; i < tau.size() && i < tau_fl.size(); ++i)
      if (std::isfinite(tau[i]) && std::isfinite(tau_fl[i])) cyc.push_back(tau[i] + tau_fl[i]);
    const detail::Summary c = detail::Summarize(cyc);
    r.cycle_mean = c.mean;
    r.cycle_sd = c.sd;
  } else {
    r.tau_fl_mean = r.tau_fl_sd = kNaN;
    r.cycle_mean = r.cycle_sd = kNaN;
    side->missing.push_back(SideName(*side) + ": /observations/residence/tau_fl_over_T: no such dataset (Table II)");
  }
  r.offset_mean = r.offset_se = kNaN;
  if (side->tumbler.known && has_fl && t->Find("z") != nullptr) {
    const core::ResidenceCycle rc = core::CycleFromResidence(*t, Tumbler(side->tumbler.tumbler), side->tumbler.level);
    if (rc.ok) {
      r.offset_mean = rc.offset_over_T;
      r.offset_se = rc.se_over_T;
    }
  }
  if (r.passes > 0) side->residence = r;
}

void ReadRepose(const Sources& reader, const CompareOptions& options, SideAnalysis* side) {
  const std::string what = "dynamic angle of repose";
  if (!reader.has_table("free_surface")) return;  // only simulations measure it today
  auto t = TryTable(reader, "free_surface", what, side);
  if (!t || !NeedColumns(*t, {"time", "angle"}, what, side)) return;
  std::vector<double> time, angle, ok;
  std::string unit;
  NumericColumn(*t, "time", &time, nullptr);
  NumericColumn(*t, "angle", &angle, &unit);
  CheckUnit(unit, "rad", "/observations/free_surface/angle", side);
  const bool has_ok = NumericColumn(*t, "ok", &ok, nullptr);
  std::vector<double> vx;
  std::string vx_unit;
  const bool has_vx = NumericColumn(*t, "surface_vx", &vx, &vx_unit) && vx.size() == time.size();
  if (has_vx) CheckUnit(vx_unit, "m s-1", "/observations/free_surface/surface_vx", side);
  const double period = side->tumbler.rpm > 0.0 ? 60.0 / side->tumbler.rpm : 0.0;
  const double from = options.repose_skip_rotations * period;
  std::vector<double> deg, speed;
  for (std::size_t i = 0; i < time.size(); ++i) {
    if (time[i] < from || !std::isfinite(angle[i]) || (has_ok && ok[i] == 0)) continue;
    deg.push_back(angle[i] * 180.0 / 3.14159265358979323846);
    if (has_vx && std::isfinite(vx[i])) speed.push_back(-vx[i]);  // surface_vx < 0 is downhill
  }
  if (deg.empty()) {
    side->missing.push_back(
        fmt::format("{}: /observations/free_surface: no fitted frame after {:g} "
                    "rotations ({})",
                    SideName(*side), options.repose_skip_rotations, what));
    return;
  }
  const detail::Summary s = detail::Summarize(deg);
  ReposeStats r;
  r.frames = s.n;
  r.mean_deg = s.mean;
  r.sd_deg = s.sd;
  r.se_deg = s.std_error;
  r.from_rotations = period > 0.0 ? options.repose_skip_rotations : 0.0;
  if (speed.size() >= 2) {
    const detail::Summary v = detail::Summarize(speed);
    r.speed_frames = v.n;
    r.speed_mean = v.mean;
    r.speed_se = v.std_error;
  }
  side->repose = r;
}

// The mean trajectory, when the side has one (a `tumbler trajectory` file among its files).
void ReadTrajectory(const Sources& reader, SideAnalysis* side) {
  const std::string what = "mean trajectory";
  if (!reader.has_table("trajectory")) return;
  auto t = TryTable(reader, "trajectory", what, side);
  if (!t || !NeedColumns(*t, {"t", "x", "y", "z"}, what, side)) return;
  TrajectoryPath p;
  NumericColumn(*t, "t", &p.t, nullptr);
  NumericColumn(*t, "x", &p.x, nullptr);
  NumericColumn(*t, "y", &p.y, nullptr);
  NumericColumn(*t, "z", &p.z, nullptr);
  if (auto it = t->attributes.find("start_from"); it != t->attributes.end()) p.start = it->second;
  if (reader.has_table("trajectory_passes")) {
    auto passes = TryTable(reader, "trajectory_passes", what, side);
    if (passes) NumericColumn(*passes, "t", &p.pass_t, nullptr);
  }
  if (!p.t.empty()) side->trajectory = std::move(p);
}

// The side's tumbler: from the first of its files that describes one.
TumblerInfo PeekTumbler(const std::vector<std::filesystem::path>& paths) {
  for (const auto& p : paths) {
    const StoreReader reader(p);  // throws InputError for unreadable files
    TumblerInfo t = TumblerFromMeta(reader.meta());
    if (t.known) return t;
  }
  return TumblerInfo{};
}

bool Agree(double diff, double combined, double z) {
  return std::isfinite(diff) && std::isfinite(combined) && std::abs(diff) <= z * combined;
}

}  // namespace

bool CompareOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!(bin_width_d > 0.0) || !std::isfinite(bin_width_d)) {
    return fail(fmt::format("bin width: expected a positive number of diameters, got {}", bin_width_d));
  }
  if (!(confidence > 0.0 && confidence < 1.0)) {
    return fail(fmt::format("confidence: expected a level in (0, 1), got {}", confidence));
  }
  if (fit_degree < 1 || fit_degree > 4) {
    return fail(fmt::format("fit degree: expected 1..4, got {}", fit_degree));
  }
  if (!(lack_of_fit_alpha > 0.0 && lack_of_fit_alpha < 1.0)) {
    return fail(fmt::format("lack-of-fit alpha: expected a level in (0, 1), got {}", lack_of_fit_alpha));
  }
  if (min_bin_count < 2) {
    return fail(fmt::format("minimum bin count: expected at least 2, got {}", min_bin_count));
  }
  if (peak_replicas < 0 || peak_replicas > 100000) {
    return fail(fmt::format("peak replicas: expected 0..100000, got {}", peak_replicas));
  }
  if (!(cycle_skip_rotations >= 0.0) || !std::isfinite(cycle_skip_rotations))
    return fail(fmt::format("wall-cycle spin-up: expected rotations >= 0, got {}", cycle_skip_rotations));
  if (!(repose_skip_rotations >= 0.0) || !std::isfinite(repose_skip_rotations)) {
    return fail(fmt::format("repose spin-up: expected rotations >= 0, got {}", repose_skip_rotations));
  }
  return true;
}

double DriftFit::Evaluate(double x) const {
  double y = 0.0;
  for (std::size_t k = coefficients.size(); k-- > 0;) y = y * x + coefficients[k];
  return y;
}

SideAnalysis AnalyzeSide(const std::filesystem::path& path, const std::string& role, const CompareOptions& options,
                         double bin_width_over_w, const TumblerInfo* fallback_tumbler) {
  return AnalyzeSide(std::vector<std::filesystem::path>{path}, role, options, bin_width_over_w, fallback_tumbler);
}

SideAnalysis AnalyzeSide(const std::vector<std::filesystem::path>& paths, const std::string& role,
                         const CompareOptions& options, double bin_width_over_w, const TumblerInfo* fallback_tumbler) {
  if (paths.empty()) throw InputError("compare: no " + role + " file given");
  const Sources reader(paths);  // InputError: unreadable / not a tumbler store
  SideAnalysis side;
  side.role = role;
  side.path = paths.front();
  side.paths = paths;
  side.meta = reader.readers().front().meta();
  side.tables = reader.table_names();
  for (const StoreReader& r : reader.readers()) {
    const FileMeta& m = r.meta();
    if (ToString(m.kind) != role) {
      side.warnings.push_back(FileName(r.path()) + ": /meta kind is '" + ToString(m.kind) +
                              "', but the file is given as the " + role + " side");
    }
    const TumblerInfo t = TumblerFromMeta(m);
    if (!t.known) continue;
    std::string diff;
    if (!side.tumbler.known) {
      side.tumbler = t;
      side.meta = m;  // the file that describes the tumbler speaks for the side
    } else if (!SameTumbler(side.tumbler, t, 1e-3, &diff)) {
      side.warnings.push_back(FileName(r.path()) +
                              ": describes another tumbler than the side's "
                              "other files (" +
                              diff + "); the first one is used");
    }
  }
  if (!side.tumbler.known && fallback_tumbler != nullptr && fallback_tumbler->known) {
    side.tumbler = *fallback_tumbler;
    side.warnings.push_back(Names(paths) +
                            ": /meta gives no tumbler geometry; using the other "
                            "side's (" +
                            side.tumbler.Describe() + ")");
    side.tumbler.from = "borrowed from the other side";
  } else if (side.tumbler.known && side.tumbler.particle_diameter <= 0.0 && fallback_tumbler != nullptr &&
             fallback_tumbler->particle_diameter > 0.0) {
    side.tumbler.particle_diameter = fallback_tumbler->particle_diameter;
    side.warnings.push_back(Names(paths) +
                            ": /meta gives no particle diameter; using the other "
                            "side's");
  }
  if (side.tables.empty()) {
    side.missing.push_back(Names(paths) +
                           ": /observations: no observation tables at all (an "
                           "empty " +
                           role + " side)");
  }
  ReadDrift(reader, options, bin_width_over_w, &side);
  ReadBand(reader, &side);
  ReadSections(reader, role == "experiment" ? options.experiment_section_images : options.simulation_section_images,
               &side);
  ReadResidence(reader, &side);
  ReadRepose(reader, options, &side);
  ReadTrajectory(reader, &side);
  auto seed = side.meta.extra.find("seed");
  if (seed != side.meta.extra.end()) side.seed = seed->second.ToText();
  return side;
}

namespace {

// The seed replicas of the simulation: analysed like it, with a warning when one is not a
// replica (another tumbler, the same seed, no seed recorded).
void AddReplicas(const CompareOptions& options, Comparison& c) {
  for (const auto& path : options.simulation_replicas) {
    SideAnalysis r = AnalyzeSide(std::vector<std::filesystem::path>{path}, "simulation", options, c.bin_width_over_w,
                                 &c.simulation.tumbler);
    r.role = "replica";
    const std::string name = FileName(path);
    std::string diff;
    if (r.tumbler.known && c.simulation.tumbler.known && !SameTumbler(r.tumbler, c.simulation.tumbler, 1e-3, &diff)) {
      c.warnings.push_back("seed replica " + name +
                           " describes another tumbler than the "
                           "simulation (" +
                           diff + "): its spread is not a null for this run");
    }
    if (!r.seed.empty() && r.seed == c.simulation.seed) {
      c.warnings.push_back("seed replica " + name + " has the simulation's seed (" + r.seed +
                           "): it repeats the run instead of showing the spread of chance");
    } else if (r.seed.empty() || c.simulation.seed.empty()) {
      c.warnings.push_back("seed replica " + name +
                           ": /meta gives no seed for it or for the "
                           "simulation; assumed to be another seed");
    }
    for (const auto& m : r.missing) c.warnings.push_back("seed replica: " + m);
    c.replicas.push_back(std::move(r));
  }
}

// Warnings when the two sides describe different tumblers, beads or rotation speeds, or are
// of one kind; the sides' own missing items and warnings.
void CheckSides(const std::vector<std::filesystem::path>& experiment,
                const std::vector<std::filesystem::path>& simulation, const TumblerInfo& te, const TumblerInfo& ts,
                Comparison& c) {
  if (te.known && ts.known) {
    std::string diff;
    if (!SameTumbler(te, ts, 1e-3, &diff)) {
      c.same_tumbler = false;
      c.warnings.push_back("DIFFERENT TUMBLERS: " + Names(experiment) + " and " + Names(simulation) + " differ in " +
                           diff + "; drift is compared in normalised units (z/w, dz/d) only");
    }
    if (te.particle_diameter > 0.0 && ts.particle_diameter > 0.0 &&
        std::abs(te.particle_diameter - ts.particle_diameter) > 1e-3 * ts.particle_diameter) {
      c.warnings.push_back(
          fmt::format("bead diameters differ: experiment d = {:.3g} mm, simulation "
                      "d = {:.3g} mm (drift is compared as dz/d)",
                      te.particle_diameter * 1e3, ts.particle_diameter * 1e3));
    }
    if (te.rpm > 0.0 && ts.rpm > 0.0 && std::abs(te.rpm - ts.rpm) > 1e-3 * ts.rpm) {
      c.warnings.push_back(
          fmt::format("rotation speeds differ: experiment {:.3g} rpm, simulation "
                      "{:.3g} rpm",
                      te.rpm, ts.rpm));
    }
  }
  if (c.experiment.meta.kind == c.simulation.meta.kind) {
    c.warnings.push_back(std::string("both files are of kind '") + ToString(c.experiment.meta.kind) + "' in /meta");
  }
  for (const SideAnalysis* s : {&c.experiment, &c.simulation}) {
    for (const auto& m : s->missing) c.missing.push_back(s->role + ": " + m);
    for (const auto& w : s->warnings) c.warnings.push_back(s->role + ": " + w);
  }
}

// Drift, bin by bin (both sides use the same edges: match by the bin's lower edge).
void CompareDrift(const CompareOptions& options, Comparison& c) {
  const double tol = 1e-6 * std::max(c.bin_width_over_w, 1e-12);
  for (const DriftBin& be : c.experiment.bins) {
    for (const DriftBin& bs : c.simulation.bins) {
      if (std::abs(be.lo - bs.lo) > tol) continue;
      if (be.n < options.min_bin_count || bs.n < options.min_bin_count) break;
      BinComparison b;
      b.lo = be.lo;
      b.hi = be.hi;
      b.center = be.center;
      b.n_experiment = be.n;
      b.n_simulation = bs.n;
      b.mean_experiment = be.mean;
      b.mean_simulation = bs.mean;
      b.se_experiment = be.std_error;
      b.se_simulation = bs.std_error;
      b.difference = bs.mean - be.mean;
      b.combined_se = std::sqrt(be.std_error * be.std_error + bs.std_error * bs.std_error);
      if (!std::isfinite(b.combined_se)) break;
      b.score = b.combined_se > 0.0 ? std::abs(b.difference) / b.combined_se : (b.difference == 0.0 ? 0.0 : kNaN);
      b.agree = Agree(b.difference, b.combined_se, c.agreement_quantile);
      c.bins_agree += b.agree ? 1 : 0;
      c.bins.push_back(b);
      break;
    }
  }
}

// Band centre at the rotation numbers both sides measured.
void CompareBand(Comparison& c) {
  for (const BandPoint& pe : c.experiment.band) {
    for (const BandPoint& ps : c.simulation.band) {
      if (std::abs(pe.rotations - ps.rotations) > 1e-6) continue;
      BandComparison b;
      b.rotations = pe.rotations;
      b.center_experiment = pe.center;
      b.center_simulation = ps.center;
      b.difference = ps.center - pe.center;
      b.combined_err = std::hypot(pe.center_err, ps.center_err);
      b.agree = Agree(b.difference, b.combined_err, c.agreement_quantile);
      c.band.push_back(b);
      break;
    }
  }
}

// Residence times: tau/T, tau_fl/T and the cycle, with the combined standard errors.
void CompareResidence(Comparison& c) {
  if (!c.experiment.residence || !c.simulation.residence) return;
  const ResidenceStats& e = *c.experiment.residence;
  const ResidenceStats& s = *c.simulation.residence;
  auto se = [](double sd, std::size_t n) { return n > 0 ? sd / std::sqrt(double(n)) : kNaN; };
  ResidenceComparison r;
  r.tau_difference = s.tau_mean - e.tau_mean;
  r.tau_combined_se = std::hypot(se(e.tau_sd, e.passes), se(s.tau_sd, s.passes));
  r.tau_agree = Agree(r.tau_difference, r.tau_combined_se, c.agreement_quantile);
  r.tau_fl_difference = s.tau_fl_mean - e.tau_fl_mean;
  r.tau_fl_combined_se = std::hypot(se(e.tau_fl_sd, e.passes), se(s.tau_fl_sd, s.passes));
  r.tau_fl_agree = Agree(r.tau_fl_difference, r.tau_fl_combined_se, c.agreement_quantile);
  r.cycle_difference = s.cycle_mean - e.cycle_mean;
  r.cycle_combined_se = std::hypot(se(e.cycle_sd, e.passes), se(s.cycle_sd, s.passes));
  r.cycle_agree = Agree(r.cycle_difference, r.cycle_combined_se, c.agreement_quantile);
  r.same_method = e.method == s.method;
  if (!r.same_method)
    c.warnings.push_back(fmt::format(
        "residence: the sides cut the stays differently (experiment method '{}', simulation '{}'): tau/T and "
        "tau_fl/T are not comparable, their sum (the cycle) is",
        e.method.empty() ? "unrecorded" : e.method, s.method.empty() ? "unrecorded" : s.method));
  c.residence = r;
}

// The wall cycle at the equator, both sides measured alike from their passes.
void CompareWallCycle(Comparison& c) {
  if (!c.experiment.wall_cycle || !c.simulation.wall_cycle) return;
  const core::WallCycle &e = *c.experiment.wall_cycle, &s = *c.simulation.wall_cycle;
  ScalarComparison w;
  w.experiment = e.cycle_equator_over_T;
  w.simulation = s.cycle_equator_over_T;
  w.difference = w.simulation - w.experiment;
  w.combined_se = std::hypot(e.se_over_T, s.se_over_T);
  w.agree = Agree(w.difference, w.combined_se, c.agreement_quantile);
  c.wall_cycle = w;
}

// The experiment's passes were counted with a cycle; the simulation's tracer measured one: a
// warning when they differ by more than 0.02 T (or 3 standard errors).
void CheckPassCycle(Comparison& c) {
  if (c.experiment.pass_cycle && c.simulation.residence && std::isfinite(c.simulation.residence->offset_mean)) {
    const PassCycle& pc = *c.experiment.pass_cycle;
    const ResidenceStats& s = *c.simulation.residence;
    const double diff = pc.offset_over_T - s.offset_mean;
    const double tol = std::max(0.02, 3.0 * (std::isfinite(s.offset_se) ? s.offset_se : 0.0));
    if (!(std::abs(diff) <= tol))
      c.warnings.push_back(fmt::format(
          "passes: the experiment's passes were counted with a cycle offset of {:.3f} T ({}), the simulation's "
          "tracer cycles give {:.3f} T: dz per pass differs by the ratio of the cycles; recount with `tumbler track "
          "--cycle-from` the simulation file",
          pc.offset_over_T, pc.source, s.offset_mean));
  }
}

// The one summary line.
std::string SummaryLine(const CompareOptions& options, const Comparison& c) {
  const int pct = static_cast<int>(std::lround(options.confidence * 100.0));
  std::vector<std::string> parts;
  if (!c.bins.empty()) {
    double max_score = 0.0;
    for (const auto& b : c.bins) {
      if (std::isfinite(b.score)) max_score = std::max(max_score, b.score);
    }
    parts.push_back(
        fmt::format("drift: {} of {} bins agree within {} % (|diff| <= {:.2f} "
                    "combined SE; largest |diff|/SE = {:.2f})",
                    c.bins_agree, c.bins.size(), pct, c.agreement_quantile, max_score));
    if (const SpreadFamily* f = c.spread ? c.spread->Find("drift") : nullptr; f && f->pairs) {
      parts.push_back(fmt::format("{} of {} within the seed spread (chance ratio {:.2f})", f->agree_null, f->compared,
                                  f->chance_ratio));
    }
  } else {
    parts.push_back("drift: no bin compared (see missing)");
  }
  if (!c.band.empty()) {
    const auto n = std::count_if(c.band.begin(), c.band.end(), [](const auto& b) { return b.agree; });
    parts.push_back(fmt::format("band centre: {} of {} rotations agree", n, c.band.size()));
    if (const SpreadFamily* f = c.spread ? c.spread->Find("band") : nullptr; f && f->pairs) {
      parts.push_back(fmt::format("{} of {} within the seed spread (chance ratio {:.2f})", f->agree_null, f->compared,
                                  f->chance_ratio));
    }
  }
  if (c.residence) {
    parts.push_back(fmt::format("tau/T: diff {:+.3f} +- {:.3f} ({})", c.residence->tau_difference,
                                c.residence->tau_combined_se, c.residence->tau_agree ? "agree" : "differ"));
    parts.push_back(fmt::format("cycle/T: diff {:+.3f} +- {:.3f} ({})", c.residence->cycle_difference,
                                c.residence->cycle_combined_se, c.residence->cycle_agree ? "agree" : "differ"));
  }
  if (c.wall_cycle)
    parts.push_back(fmt::format("wall cycle/T: diff {:+.3f} +- {:.3f} ({})", c.wall_cycle->difference,
                                c.wall_cycle->combined_se, c.wall_cycle->agree ? "agree" : "differ"));
  if (!c.same_tumbler) parts.push_back("DIFFERENT TUMBLERS");
  if (!c.missing.empty()) parts.push_back(fmt::format("{} items missing", c.missing.size()));
  std::string line;
  for (std::size_t i = 0; i < parts.size(); ++i) line += (i ? "; " : "") + parts[i];
  return line;
}

}  // namespace

Comparison Compare(const std::filesystem::path& experiment, const std::filesystem::path& simulation,
                   const CompareOptions& options) {
  return Compare(std::vector<std::filesystem::path>{experiment}, std::vector<std::filesystem::path>{simulation},
                 options);
}

Comparison Compare(const std::vector<std::filesystem::path>& experiment,
                   const std::vector<std::filesystem::path>& simulation, const CompareOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("compare: " + why);
  Comparison c;
  c.options = options;
  c.agreement_quantile = detail::TwoSidedNormalQuantile(options.confidence);

  const TumblerInfo te = PeekTumbler(experiment);
  const TumblerInfo ts = PeekTumbler(simulation);
  // One bin grid for both sides, in z/w: 1.25 d / w of the simulation (else the experiment).
  const TumblerInfo& ref = (ts.known && ts.particle_diameter > 0.0) ? ts : te;
  const TumblerInfo* ref_d = ts.particle_diameter > 0.0 ? &ts : (te.particle_diameter > 0.0 ? &te : nullptr);
  if (ref.known && ref_d != nullptr) {
    c.bin_width_over_w = options.bin_width_d * ref_d->particle_diameter / ref.half_width;
  }
  c.experiment = AnalyzeSide(experiment, "experiment", options, c.bin_width_over_w, &ts);
  // The simulation's wall-cycle intervals counted with the experiment's cycle: one rule for both.
  CompareOptions sim_options = options;
  if (c.experiment.wall_cycle && !sim_options.cycle_count_offset_over_T)
    sim_options.cycle_count_offset_over_T = c.experiment.wall_cycle->count_offset_over_T;
  c.simulation = AnalyzeSide(simulation, "simulation", sim_options, c.bin_width_over_w, &te);
  AddReplicas(sim_options, c);
  CheckSides(experiment, simulation, te, ts, c);
  CompareDrift(options, c);
  CompareBand(c);
  CompareResidence(c);
  CompareWallCycle(c);
  CheckPassCycle(c);
  detail::ApplySeedSpread(&c);
  c.summary = SummaryLine(options, c);
  return c;
}

}  // namespace tumbler::report
