// `tumbler fit-material EXP.h5... --scene SCENE.toml --vary friction=0.3:1.0 [--vary ...] -o FIT.json
// [--report FIT.html]`: the material that makes the matched simulation agree with the experiment
// (material/fit_material.h). Each design point is one DEM run, cached in --cache.
#include "tumbler/material/fit_material.h"

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"
#include "tumbler/material/fit_output.h"

namespace tumbler::app {
namespace {

struct FitMaterialArgs {
  std::vector<std::string> experiment;
  std::string scene, output, report, cache;
  std::vector<std::string> vary, observables;
  std::string method = "factorial";
  int levels = 0, runs = 0;
  double rotations = 0.0;
  int threads = 1;
  bool no_fold = false;
};

std::filesystem::path DefaultCache(const std::filesystem::path& output) {
  std::filesystem::path c = output;
  c.replace_extension(".runs");
  return c;
}

int RunFitMaterial(const FitMaterialArgs& a, const GlobalFlags& flags) {
  material::FitMaterialOptions o;
  for (const std::string& e : a.experiment) o.experiment.push_back(e);
  o.scene = a.scene;
  for (const std::string& v : a.vary) o.vary.push_back(material::ParseVary(v));
  const std::optional<material::Method> method = material::ParseMethod(a.method);
  if (!method) throw InputError(fmt::format("--method: expected factorial, bobyqa or nelder-mead, got '{}'", a.method));
  o.method = *method;
  o.levels = a.levels;
  o.runs = a.runs;
  if (a.rotations > 0.0) o.rotations = a.rotations;
  o.threads = a.threads;
  o.cache = a.cache.empty() ? DefaultCache(a.output) : std::filesystem::path(a.cache);
  o.families = a.observables;
  o.compare.fold = !a.no_fold;
  o.progress = [&flags](const std::string& line) { PrintProgress(flags, line); };
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  OutputSet outputs{.inputs = o.experiment, .files = {a.output, a.report}, .folders = {o.cache}};
  outputs.inputs.push_back(o.scene);
  CheckOutputs(outputs);

  const material::FitMaterialResult r = material::FitMaterial(o);
  const nlohmann::json j = material::FitJson(r);
  OutputBatch batch;
  batch.Add(a.output, j.dump(2) + "\n");
  if (!a.report.empty()) batch.Add(a.report, material::FitReportHtml(r));
  batch.Commit();
  if (flags.json) {
    PrintJson(j);
    return 0;
  }
  std::printf("%s: %zu runs (%.0f CPU s), %zu observables, chi2_min = %.3g (dof %d)\n", a.output.c_str(),
              r.evaluations.size(), r.cpu_seconds, r.estimate.observables.size(), r.estimate.chi2_min, r.estimate.dof);
  if (!r.estimate.ok) std::printf("no fit: %s\n", r.estimate.failure.c_str());
  for (const material::ParameterEstimate& p : r.estimate.parameters) {
    if (p.identifiable)
      std::printf("%-14s %.4g  (%g %% interval %.4g .. %.4g)%s%s\n", p.key.c_str(), p.value, 100 * r.confidence,
                  p.interval_lo, p.interval_hi, p.note.empty() ? "" : ": ", p.note.c_str());
    else
      std::printf("%-14s %s\n", p.key.c_str(), p.note.c_str());
  }
  if (r.search) {
    std::string best;
    for (std::size_t i = 0; i < r.vary.size(); ++i)
      best += fmt::format("{}{} = {:.4g}", i ? ", " : "", r.vary[i].key, r.search->best[i]);
    std::printf("%s's lowest-misfit run: %s (misfit %.3g; %s)\n", std::string(material::MethodName(r.method)).c_str(),
                best.c_str(), r.search->best_misfit, r.search->stop.c_str());
  }
  for (const std::string& f : r.estimate.flat_directions) std::printf("flat direction: %s\n", f.c_str());
  for (const std::string& w : r.warnings) std::printf("note: %s\n", w.c_str());
  return 0;
}

}  // namespace

Action AttachFitMaterial(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<FitMaterialArgs>();
  cmd.add_option(
         "EXPERIMENT", a->experiment,
         "Observation files of one experiment (what track, band, observe write; or a simulation's own "
         "RUN.h5 as a synthetic experiment); their passes (drift per pass, in d; the wall cycle at the equator, in "
         "T), band (centre, m), "
         "section_band (band edges, m) and free_surface (angle of repose, deg) tables are the observables")
      ->required();
  cmd.add_option("--scene", a->scene, "The matched tumbler scene (TOML): same tumbler as the experiment's /meta")
      ->required();
  cmd.add_option("--vary", a->vary,
                 "KEY=LO:HI, repeatable (1 to 3): a [material] key and its range; KEY is friction (mu, >= 0), "
                 "restitution (e, in (0, 1]) or wall_friction (mu_w, >= 0)")
      ->required();
  cmd.add_option("-o,--output", a->output, "FIT.json: fitted values, 95 % intervals, correlations, every run")
      ->required();
  cmd.add_option("--report", a->report, "FIT.html: the same with the misfit landscape as a figure");
  cmd.add_option("--levels", a->levels,
                 "Values per parameter in the full factorial design (default 5 for one parameter, 3 for more; "
                 "runs = levels^parameters)");
  cmd.add_option("--method", a->method,
                 "How the runs are chosen: factorial (default: a full grid, --levels), bobyqa or nelder-mead (NLopt "
                 "minimising the single-run misfit, --runs of them); the estimate is made from the runs either way");
  cmd.add_option("--runs", a->runs, "A search's budget of runs (default: levels^parameters, as the factorial)");
  cmd.add_option("--rotations", a->rotations, "Tumbler rotations per run after settling (default: the scene's)");
  cmd.add_option("--threads", a->threads, "Threads per DEM run")->check(CLI::Range(1, 256));
  cmd.add_option("--cache", a->cache,
                 "Folder of the runs (default: FIT.runs beside FIT.json); a finished run is reused, a stopped one "
                 "resumes");
  cmd.add_option("--observables", a->observables,
                 "Only these families: drift, band, sections, repose, surface_speed (the surface beads' mean downhill "
                 "speed, m/s, from a free_surface table with surface_vx: a simulation's), wall_cycle (the tracers' "
                 "cycle at the equator from the passes' single-cycle intervals, in T = 60/rpm s: it carries the "
                 "restitution) (default: all present)")
      ->delimiter(',');
  cmd.add_flag("--no-fold", a->no_fold, "Do not fold the drift about the equator (default: folded, poleward > 0)");
  return [a, &flags] { return RunFitMaterial(*a, flags); };
}

}  // namespace tumbler::app
