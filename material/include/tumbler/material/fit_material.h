#pragma once
// Fit the material to an experiment: run the matched scene over a design of parameter values,
// measure in each run what the experiment files hold (the report's own analysis, report/compare.h:
// drift per pass in bins of 1.25 d, band centre vs rotations, the section band's edges every d of
// depth, the dynamic angle of repose, the wall cycle at the equator from the passes), and
// estimate the values that make simulation and experiment agree (estimate.h).
//
//   FitMaterialOptions o;  o.experiment = {"tracks.h5"};  o.scene = "scene.toml";
//   o.vary = {ParseVary("friction=0.3:1.0"), ParseVary("restitution=0.4:0.95")};
//   o.cache = "fit.runs";
//   FitMaterialResult r = FitMaterial(o);
//
// The runs are a full factorial grid of `levels` values per parameter (the range's ends and
// equal steps between), or the points a derivative-free optimiser (NLopt's BOBYQA or
// Nelder-Mead, search.h) visits while it minimises the single-run misfit, `runs` of them; the
// estimate is made from whichever runs were made, the same way. Each evaluation is one `tumbler sim` run of the scene
// with the varied [material] keys set, [integration] rotations = options.rotations (when given), the observers the
// experiment's tables call for switched on, and a seed of its own (derived from the values, so the runs' noise is
// independent and the surface's scatter measures it). Runs are cached in options.cache by a hash of their whole scene
// text: an interrupted fit resumes (a run stopped mid-way continues from its checkpoint when the scene writes
// checkpoints) and a refit with other observables or another experiment costs no new run. When the experiment's angle
// of repose was measured on photos (`tumbler repose`), each run is pictured end on and measured by the same code
// instead of by the simulation's plane-fit observer (src/image_repose.h).
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tumbler/material/estimate.h"
#include "tumbler/material/search.h"
#include "tumbler/material/vary.h"
#include "tumbler/report/compare.h"

namespace tumbler::material {

struct FitMaterialOptions {
  std::vector<std::filesystem::path> experiment;  // observation files, one side (required)
  std::filesystem::path scene;                    // the matched tumbler scene TOML (required)
  std::vector<VaryRange> vary;                    // 1..3 parameters
  Method method = Method::kFactorial;             // how the runs are chosen
  int levels = 0;                                 // per parameter; 0 = 5 for one parameter, 3 for more
  int runs = 0;                                   // a search's budget; 0 = levels^parameters (as the factorial)
  std::optional<double> rotations;                // per evaluation; absent: the scene's
  int threads = 1;                                // per run
  std::filesystem::path cache;                    // folder of the runs (required; created)
  std::vector<std::string> families;              // observables used: "drift", "band", "sections", "repose",
                                                  // "surface_speed", "wall_cycle"; empty = all
  report::CompareOptions compare = DefaultCompare();
  EstimateOptions estimate;
  std::function<void(const std::string&)> progress;  // one line per run; may be empty

  static report::CompareOptions DefaultCompare();  // the report's, folded about the equator
  bool IsValid(std::string* why) const;
};

struct Evaluation {
  std::vector<double> values;      // per options.vary
  std::filesystem::path run;       // RUN.h5 in the cache
  std::filesystem::path pictured;  // RUN.end_repose.h5: its end views measured like the photos ("" if not)
  bool cached = false;             // found finished in the cache
  double cpu_seconds = 0.0;        // of the run (when it was made)
  double wall_seconds = 0.0;
  double misfit = 0.0;  // sum over the observables of (sim - exp)^2 / (se_exp^2 + se_sim^2), this run alone
  std::vector<double> simulated, simulated_se;  // per FitMaterialResult::observables key
};

struct SearchOutcome {       // what the optimiser itself found (method bobyqa or nelder-mead)
  std::vector<double> best;  // the values of the run with the lowest misfit
  double best_misfit = 0.0;  // Evaluation::misfit of that run
  std::string stop;          // why it stopped
};

struct FitMaterialResult {
  std::vector<std::string> experiment;  // files
  std::string scene;                    // path as given
  std::string tumbler;                  // TumblerInfo::Describe() of the scene
  std::vector<VaryRange> vary;
  Method method = Method::kFactorial;
  int levels = 0;          // of the factorial (0 for a search)
  double rotations = 0.0;  // per evaluation
  std::optional<SearchOutcome> search;
  double confidence = 0.95;
  std::vector<std::string> observable_keys;
  std::vector<Evaluation> evaluations;
  Estimate estimate;
  double cpu_seconds = 0.0;  // all evaluations (cached ones as recorded)
  std::vector<std::string> warnings;
  std::string description;  // one line: how the fit was made
};

// Throws InputError before any run for: invalid options, an unreadable experiment file, an
// experiment with none of the observables, a scene that does not load or whose tumbler differs
// from the experiment's /meta, a range the scene refuses.
FitMaterialResult FitMaterial(const FitMaterialOptions& options);

}  // namespace tumbler::material
