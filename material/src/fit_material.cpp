#include "tumbler/material/fit_material.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include "image_repose.h"
#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::material {

report::CompareOptions FitMaterialOptions::DefaultCompare() {
  report::CompareOptions o;
  o.fold = true;
  return o;
}

bool FitMaterialOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string s) {
    if (why) *why = std::move(s);
    return false;
  };
  if (experiment.empty()) return fail("no experiment file");
  if (scene.empty()) return fail("no scene (--scene SCENE.toml)");
  if (vary.empty() || vary.size() > 3) return fail("a fit varies one to three parameters (--vary KEY=LO:HI)");
  for (std::size_t i = 0; i < vary.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (vary[i].key == vary[j].key) return fail(fmt::format("--vary {}: given twice", vary[i].key));
  if (levels != 0 && (levels < 3 || levels > 15)) return fail(fmt::format("--levels: expected 3..15, got {}", levels));
  const int k = static_cast<int>(vary.size());
  if (method == Method::kFactorial && runs != 0)
    return fail("--runs: the factorial design's runs are levels^parameters (--levels); --runs is a search's budget");
  if (method != Method::kFactorial && runs != 0 && (runs < k + 2 || runs > 1000))
    return fail(fmt::format("--runs: expected {}..1000 for {} parameter(s), got {}", k + 2, k, runs));
  if (rotations && !(*rotations > 0.0 && *rotations <= 1000.0))
    return fail(fmt::format("--rotations: expected a number in (0, 1000], got {}", *rotations));
  if (threads < 1) return fail("--threads: expected >= 1");
  if (cache.empty()) return fail("no cache folder for the runs");
  for (const std::string& f : families)
    if (f != "drift" && f != "band" && f != "sections" && f != "repose" && f != "surface_speed" && f != "wall_cycle")
      return fail(
          fmt::format("--observables: '{}' is not one of drift, band, sections, repose, surface_speed, wall_cycle", f));
  if (!(estimate.confidence > 0.0 && estimate.confidence < 1.0)) return fail("confidence must be in (0, 1)");
  return compare.IsValid(why);
}

namespace {

std::uint64_t Fnv1a(std::string_view s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Measured {
  double value = 0.0, se = 0.0;
  std::string family, unit;
};
struct Observed {
  std::map<std::string, Measured> experiment, simulation;
};

bool Wanted(const std::vector<std::string>& families, const std::string& f) {
  return families.empty() || std::find(families.begin(), families.end(), f) != families.end();
}

const report::BandPoint* BandAt(const std::vector<report::BandPoint>& band, double rotations) {
  for (const report::BandPoint& p : band)
    if (std::abs(p.rotations - rotations) < 1e-6) return &p;
  return nullptr;
}

// Linear interpolation of a band edge at `depth` (rows ascending in depth; NaN outside or at a
// missing edge).
double EdgeAt(const report::SectionPlane& p, const std::vector<double>& edge, double depth) {
  for (std::size_t i = 0; i + 1 < p.depth.size(); ++i)
    if (p.depth[i] <= depth && depth <= p.depth[i + 1] && p.depth[i + 1] > p.depth[i]) {
      const double t = (depth - p.depth[i]) / (p.depth[i + 1] - p.depth[i]);
      return edge[i] + t * (edge[i + 1] - edge[i]);
    }
  return std::nan("");
}

// The section band's edges (left and right, m) every particle diameter of depth the experiment's
// plane and the simulation's plane at the same x both cover. No standard error comes with them:
// the runs' scatter about the surface is their uncertainty.
void SectionObservables(const report::Comparison& c, Observed* o) {
  const double d = c.simulation.tumbler.particle_diameter > 0 ? c.simulation.tumbler.particle_diameter : 0.002;
  for (const report::SectionPlane& e : c.experiment.sections)
    for (const report::SectionPlane& s : c.simulation.sections) {
      if (std::abs(e.plane_x - s.plane_x) > 0.5 * d || e.depth.size() < 2 || s.depth.size() < 2) continue;
      const double lo = std::max(e.depth.front(), s.depth.front()), hi = std::min(e.depth.back(), s.depth.back());
      for (double depth = std::ceil(lo / d) * d; depth <= hi; depth += d)
        for (int side = 0; side < 2; ++side) {
          const double ve = EdgeAt(e, side ? e.right : e.left, depth);
          const double vs = EdgeAt(s, side ? s.right : s.left, depth);
          if (!std::isfinite(ve) || !std::isfinite(vs)) continue;
          const std::string key = fmt::format("section x {:.1f} mm depth {:.1f} mm {}", 1e3 * e.plane_x, 1e3 * depth,
                                              side ? "right" : "left");
          o->experiment[key] = {ve, std::nan(""), "sections", "m"};
          o->simulation[key] = {vs, std::nan(""), "sections", "m"};
        }
    }
}

// What both sides of a comparison measured, by observable key.
Observed ObservablesOf(const report::Comparison& c, const std::vector<std::string>& families) {
  Observed o;
  if (Wanted(families, "drift"))
    for (const report::BinComparison& b : c.bins) {
      const std::string key = fmt::format("drift z/w {:.3f}..{:.3f}", b.lo, b.hi);
      o.experiment[key] = {b.mean_experiment, b.se_experiment, "drift", "d"};
      o.simulation[key] = {b.mean_simulation, b.se_simulation, "drift", "d"};
    }
  if (Wanted(families, "band"))
    for (const report::BandComparison& b : c.band) {
      const report::BandPoint* e = BandAt(c.experiment.band, b.rotations);
      const report::BandPoint* s = BandAt(c.simulation.band, b.rotations);
      if (e == nullptr || s == nullptr) continue;
      const std::string key = fmt::format("band centre {:g} rot", b.rotations);
      o.experiment[key] = {e->center, e->center_err, "band", "m"};
      o.simulation[key] = {s->center, s->center_err, "band", "m"};
    }
  if (Wanted(families, "sections")) SectionObservables(c, &o);
  if (Wanted(families, "repose") && c.experiment.repose && c.simulation.repose) {
    o.experiment["repose"] = {c.experiment.repose->mean_deg, c.experiment.repose->se_deg, "repose", "deg"};
    o.simulation["repose"] = {c.simulation.repose->mean_deg, c.simulation.repose->se_deg, "repose", "deg"};
  }
  if (Wanted(families, "surface_speed") && c.experiment.repose && c.simulation.repose &&
      c.experiment.repose->speed_frames > 0 && c.simulation.repose->speed_frames > 0) {
    const report::ReposeStats &e = *c.experiment.repose, &s = *c.simulation.repose;
    o.experiment["surface speed"] = {e.speed_mean, e.speed_se, "surface_speed", "m/s"};
    o.simulation["surface speed"] = {s.speed_mean, s.speed_se, "surface_speed", "m/s"};
  }
  if (Wanted(families, "wall_cycle") && c.experiment.wall_cycle && c.simulation.wall_cycle) {
    const core::WallCycle &e = *c.experiment.wall_cycle, &s = *c.simulation.wall_cycle;
    o.experiment["wall cycle"] = {e.cycle_equator_over_T, e.se_over_T, "wall_cycle", "T"};
    o.simulation["wall cycle"] = {s.cycle_equator_over_T, s.se_over_T, "wall_cycle", "T"};
  }
  return o;
}

std::vector<std::vector<double>> Design(const std::vector<VaryRange>& vary, int levels) {
  std::vector<std::vector<double>> points{{}};
  for (const VaryRange& r : vary) {
    std::vector<std::vector<double>> next;
    for (const std::vector<double>& p : points)
      for (int l = 0; l < levels; ++l) {
        std::vector<double> q = p;
        q.push_back(r.lo + (r.hi - r.lo) * l / (levels - 1));
        next.push_back(q);
      }
    points = next;
  }
  return points;
}

std::string Describe(const std::vector<VaryRange>& vary, const std::vector<double>& values) {
  std::string s;
  for (std::size_t i = 0; i < vary.size(); ++i)
    s += fmt::format("{}{} = {:.4g}", i ? ", " : "", vary[i].key, values[i]);
  return s;
}

// The checks that come before any run: experiment, scene, tumbler, observables.
struct Prepared {
  report::SideAnalysis experiment;
  std::string scene_text;
  sim::Scene scene;
  EvaluationSetup setup;
  internal::PhotoRepose photo;  // the experiment's repose from photos: each run pictured and measured alike
  std::vector<std::string> families;
  std::vector<std::string> warnings;
};

Prepared Prepare(const FitMaterialOptions& o) {
  Prepared p;
  p.experiment = report::AnalyzeSide(o.experiment, "experiment", o.compare);
  const std::string exp_name = o.experiment.front().string();
  p.scene = sim::LoadScene(o.scene);  // the scene loader's checks (readable, size), its text kept verbatim
  p.scene_text = p.scene.source_text;
  if (!p.scene.tumbler) throw InputError(fmt::format("{}: not a tumbler scene (no [tumbler] table)", o.scene.string()));
  FileMeta m;
  WriteTumblerKeys(p.scene.keys(), &m);
  const report::TumblerInfo scene_tumbler = report::TumblerFromMeta(m);
  std::string why;
  if (p.experiment.tumbler.known && p.experiment.tumbler.from.rfind("borrowed", 0) != 0) {
    if (!report::SameTumbler(p.experiment.tumbler, scene_tumbler, 0.02, &why))
      throw InputError(fmt::format("{}: its tumbler ({}) is not the scene's ({}: {}): {}", exp_name,
                                   p.experiment.tumbler.Describe(), o.scene.string(), scene_tumbler.Describe(), why));
  } else {
    p.warnings.push_back(
        fmt::format("{}: its /meta gives no tumbler; the scene's ({}) is assumed", exp_name, scene_tumbler.Describe()));
  }
  const bool drift = Wanted(o.families, "drift") && !p.experiment.bins.empty();
  const bool repose = Wanted(o.families, "repose") && p.experiment.repose.has_value();
  const bool speed =
      Wanted(o.families, "surface_speed") && p.experiment.repose.has_value() && p.experiment.repose->speed_frames > 0;
  bool band = Wanted(o.families, "band") && !p.experiment.band.empty();
  const bool sections = Wanted(o.families, "sections") && !p.experiment.sections.empty();
  const bool cycle = Wanted(o.families, "wall_cycle") && p.experiment.wall_cycle.has_value();
  if (band && !p.scene.bed.has_band()) {
    p.warnings.push_back(
        fmt::format("{}: has no [particles] band: the experiment's band is not used", o.scene.string()));
    band = false;
  }
  if (!drift && !repose && !speed && !band && !sections && !cycle)
    throw InputError(fmt::format(
        "{}: none of the observables a material fit uses{} (a passes table for the drift and the wall cycle, band "
        "for the band centre, "
        "section_band for the section's band edges, free_surface for the angle of repose and the surface speed)",
        exp_name, o.families.empty() ? "" : " among --observables"));
  p.setup.rotations = o.rotations;
  p.setup.passes = drift || cycle;
  if (repose || speed) p.setup.repose = true;
  if (repose) p.photo = internal::PhotoReposeOf(o.experiment);
  if (p.photo.from_photos) {
    p.setup.repose = false;  // measured on the run's pictures instead of by the plane-fit observer
    if (!p.scene.output.snapshot_interval)
      throw InputError(fmt::format(
          "{}: the experiment's angle of repose was measured on photos, so each run is pictured end on: the scene "
          "needs [output] snapshot_interval",
          o.scene.string()));
  }
  if (band)
    for (const report::BandPoint& b : p.experiment.band) p.setup.band_rotations.push_back(b.rotations);
  if (sections)
    for (const report::SectionPlane& s : p.experiment.sections) p.setup.sections.push_back(s.plane_x);
  if (drift) p.families.push_back("drift");
  if (band) p.families.push_back("band");
  if (sections) p.families.push_back("sections");
  if (repose) p.families.push_back("repose");
  if (speed) p.families.push_back("surface_speed");
  if (cycle) p.families.push_back("wall_cycle");
  return p;
}

// The run measured like the experiment's photos (once; kept beside the run in the cache).
void PictureLikePhotos(const Prepared& p, Evaluation* ev) {
  if (!p.photo.from_photos) return;
  ev->pictured = ev->run;
  ev->pictured.replace_extension(".end_repose.h5");
  if (!std::filesystem::exists(ev->pictured)) internal::MeasureRunLikePhotos(ev->run, ev->pictured, p.photo);
}

// One observable's share of a run's misfit: (sim - exp)^2 / (se_exp^2 + se_sim^2); 0 for an
// observable without standard errors (a section edge).
double PullSquared(double simulated, double simulated_se, double experiment, double experiment_se) {
  const double u2 = experiment_se * experiment_se + simulated_se * simulated_se;
  return u2 > 0.0 && std::isfinite(u2) ? std::pow(simulated - experiment, 2) / u2 : 0.0;
}

// The sum of PullSquared over the observables both sides measured, for one run.
double Misfit(const std::map<std::string, Measured>& experiment, const std::map<std::string, Measured>& simulation) {
  double misfit = 0.0;
  for (const auto& [key, e] : experiment) {
    const auto s = simulation.find(key);
    if (s != simulation.end()) misfit += PullSquared(s->second.value, s->second.se, e.value, e.se);
  }
  return misfit;
}

std::vector<std::filesystem::path> SimulationFiles(const Evaluation& ev) {
  std::vector<std::filesystem::path> sim = {ev.run};
  if (!ev.pictured.empty()) sim.push_back(ev.pictured);
  return sim;
}

// One run of the design: from the cache, or simulated now.
Evaluation Evaluate(const FitMaterialOptions& o, const Prepared& p, const std::vector<double>& values,
                    const std::string& label) {
  Evaluation ev;
  ev.values = values;
  EvaluationSetup setup = p.setup;
  setup.seed = p.scene.seed ^ Fnv1a(Describe(o.vary, values));
  const std::string text = EvaluationSceneText(p.scene_text, o.scene.string(), o.vary, values, setup);
  const std::string id = fmt::format("{:016x}", Fnv1a(text));
  ev.run = o.cache / (id + ".h5");
  const std::filesystem::path record = o.cache / (id + ".json");
  if (std::filesystem::exists(record) && std::filesystem::exists(ev.run)) {
    const nlohmann::json j = nlohmann::json::parse(std::ifstream(record), nullptr, false);
    ev.cached = true;
    ev.cpu_seconds = j.is_object() ? j.value("cpu_seconds", 0.0) : 0.0;
    ev.wall_seconds = j.is_object() ? j.value("wall_seconds", 0.0) : 0.0;
    if (o.progress)
      o.progress(fmt::format("fit-material: {} {}: cached ({})", label, Describe(o.vary, values), ev.run.string()));
    return ev;
  }
  if (o.progress)
    o.progress(fmt::format("fit-material: {} {}: simulating -> {}", label, Describe(o.vary, values), ev.run.string()));
  const sim::Scene scene = sim::ParseScene(text, o.scene.string());
  sim::RunOptions run;
  run.output = ev.run;
  run.threads = o.threads;
  run.resume = true;
  run.progress_interval = 30.0;
  if (o.progress)
    run.progress = [&](const sim::Progress& pr) { o.progress("fit-material: " + label + " " + pr.Line()); };
  const double cpu0 = CpuSeconds();
  const auto wall0 = std::chrono::steady_clock::now();
  sim::RunScene(scene, run);
  ev.cpu_seconds = CpuSeconds() - cpu0;
  ev.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  nlohmann::json j;
  for (std::size_t i = 0; i < o.vary.size(); ++i) j["values"][o.vary[i].key] = values[i];
  j["seed"] = *setup.seed;
  j["cpu_seconds"] = ev.cpu_seconds;
  j["wall_seconds"] = ev.wall_seconds;
  j["scene"] = text;
  WriteFileAtomically(record, j.dump(2) + "\n");
  return ev;
}

void MeasureRuns(const FitMaterialOptions& o, const Prepared& p, FitMaterialResult* r) {
  std::vector<Observed> observed;
  for (const Evaluation& ev : r->evaluations)
    observed.push_back(ObservablesOf(report::Compare(o.experiment, SimulationFiles(ev), o.compare), p.families));
  // The observables every run measured (a drift bin a run left with < 2 passes is dropped).
  for (const auto& [key, m] : observed.front().experiment) {
    bool everywhere = true;
    for (const Observed& ob : observed) everywhere = everywhere && ob.simulation.count(key) > 0;
    if (everywhere)
      r->observable_keys.push_back(key);
    else
      r->warnings.push_back(fmt::format("{}: not measured in every run, left out", key));
  }
  std::vector<ObservableRuns> runs;
  for (const std::string& key : r->observable_keys) {
    const Measured& e = observed.front().experiment.at(key);
    ObservableRuns orun{key, e.family, e.unit, e.value, e.se, {}, {}};
    for (const Observed& ob : observed) {
      orun.simulated.push_back(ob.simulation.at(key).value);
      orun.simulated_se.push_back(ob.simulation.at(key).se);
    }
    runs.push_back(orun);
  }
  for (std::size_t i = 0; i < r->evaluations.size(); ++i) {
    Evaluation& ev = r->evaluations[i];
    for (const ObservableRuns& orun : runs) {
      ev.simulated.push_back(orun.simulated[i]);
      ev.simulated_se.push_back(orun.simulated_se[i]);
      ev.misfit += PullSquared(orun.simulated[i], orun.simulated_se[i], orun.experiment, orun.experiment_se);
    }
  }
  std::vector<std::vector<double>> points;
  for (const Evaluation& ev : r->evaluations) points.push_back(ev.values);
  r->estimate = EstimateParameters(o.vary, points, runs, o.estimate);
}

void RunDesign(const FitMaterialOptions& o, const Prepared& p, FitMaterialResult* r) {
  const std::vector<std::vector<double>> design = Design(o.vary, r->levels);
  for (std::size_t i = 0; i < design.size(); ++i) {
    r->evaluations.push_back(Evaluate(o, p, design[i], fmt::format("run {}/{}", i + 1, design.size())));
    PictureLikePhotos(p, &r->evaluations.back());  // cached or new
    r->cpu_seconds += r->evaluations.back().cpu_seconds;
  }
}

std::vector<double> ValuesAt(const std::vector<VaryRange>& vary, const std::vector<double>& u) {
  std::vector<double> v;
  for (std::size_t i = 0; i < vary.size(); ++i)
    v.push_back(vary[i].lo + 0.5 * (std::clamp(u[i], -1.0, 1.0) + 1.0) * (vary[i].hi - vary[i].lo));
  return v;
}

// NLopt picks each next run from the misfits of the runs before it (a point it asks for twice is
// not run or counted twice).
void RunSearch(const FitMaterialOptions& o, const Prepared& p, FitMaterialResult* r) {
  const int k = static_cast<int>(o.vary.size());
  SearchOptions s;
  s.method = o.method;
  s.budget =
      o.runs > 0 ? o.runs : static_cast<int>(std::lround(std::pow(o.levels > 0 ? o.levels : (k == 1 ? 5 : 3), k)));
  std::vector<double> misfits;
  auto objective = [&](const std::vector<double>& u) {
    const std::vector<double> values = ValuesAt(o.vary, u);
    for (std::size_t i = 0; i < r->evaluations.size(); ++i)
      if (r->evaluations[i].values == values) return misfits[i];
    r->evaluations.push_back(Evaluate(
        o, p, values, fmt::format("run {}/{} ({})", r->evaluations.size() + 1, s.budget, MethodName(o.method))));
    Evaluation& ev = r->evaluations.back();
    PictureLikePhotos(p, &ev);
    r->cpu_seconds += ev.cpu_seconds;
    const Observed ob = ObservablesOf(report::Compare(o.experiment, SimulationFiles(ev), o.compare), p.families);
    misfits.push_back(Misfit(ob.experiment, ob.simulation));
    return misfits.back();
  };
  const SearchResult found = MinimizeNoisy(k, s, objective);
  r->search = SearchOutcome{ValuesAt(o.vary, found.best), found.best_value, found.stop};
}

}  // namespace

FitMaterialResult FitMaterial(const FitMaterialOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  const Prepared p = Prepare(options);
  FitMaterialResult r;
  for (const auto& e : options.experiment) r.experiment.push_back(e.string());
  r.scene = options.scene.string();
  r.vary = options.vary;
  r.confidence = options.estimate.confidence;
  r.method = options.method;
  r.levels = options.levels > 0 ? options.levels : (options.vary.size() == 1 ? 5 : 3);
  r.warnings = p.warnings;
  FileMeta m;
  WriteTumblerKeys(p.scene.keys(), &m);
  r.tumbler = report::TumblerFromMeta(m).Describe();
  // Every run's scene must load before the first run (a search stays inside the same box).
  for (const std::vector<double>& values : Design(options.vary, options.method == Method::kFactorial ? r.levels : 3))
    sim::ParseScene(EvaluationSceneText(p.scene_text, options.scene.string(), options.vary, values, p.setup),
                    options.scene.string());
  r.rotations = options.rotations.value_or(p.scene.integration.rotations.value_or(0.0));
  std::filesystem::create_directories(options.cache);
  if (options.method == Method::kFactorial)
    RunDesign(options, p, &r);
  else
    RunSearch(options, p, &r);
  MeasureRuns(options, p, &r);
  const std::string runs =
      options.method == Method::kFactorial
          ? fmt::format("full factorial design of {} levels per parameter ({} runs of {:g} rotations)", r.levels,
                        r.evaluations.size(), r.rotations)
          : fmt::format("{} runs of {:g} rotations chosen by NLopt's {} minimising the single-run misfit ({})",
                        r.evaluations.size(), r.rotations, options.method == Method::kBobyqa ? "BOBYQA" : "Nelder-Mead",
                        r.search->stop);
  if (options.method != Method::kFactorial) r.levels = 0;
  r.description = fmt::format(
      "{}, a quadratic response surface per observable (least squares), chi2 with each observable's uncertainty "
      "max(experiment se, run-to-run scatter), {:g} % intervals from the chi2 profile (threshold {:.3g} = chi2(1) "
      "quantile x S^2, S^2 = {:.3g}) widened to hold a parametric bootstrap's ({} replicas of the experiment and the "
      "surfaces)",
      runs, 100.0 * options.estimate.confidence, r.estimate.threshold, r.estimate.scale2, options.estimate.bootstrap);
  return r;
}

}  // namespace tumbler::material
