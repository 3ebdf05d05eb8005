// `tumbler compare EXP.h5 SIM.h5 -o REPORT.html [--exp-file F.h5]... [--sim-file F.h5]...
// [--sim-replica RUN2.h5]... [--bench FILE.json]...`: experiment vs simulation, side by side, in
// a self-contained HTML report with its figures beside it.
#include "tumbler/report/compare.h"

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"
#include "tumbler/report/report.h"

namespace tumbler::app {
namespace {

struct CompareArgs {
  std::string experiment, simulation, output, figures_dir;
  std::vector<std::string> bench, replicas;
  std::string python = "/usr/bin/python3";
  bool no_figures = false, no_paper = false;
  std::vector<std::string> exp_sections, sim_sections;
  std::vector<std::string> exp_files, sim_files;  // more files of each side
  report::CompareOptions options;
};

// The inputs exist and no output is one of them, before anything is read.
void CheckCompareOutputs(const CompareArgs& a) {
  OutputSet outs;
  outs.inputs = {a.experiment, a.simulation};
  for (const auto* v : {&a.exp_files, &a.sim_files, &a.exp_sections, &a.sim_sections, &a.bench, &a.replicas})
    outs.inputs.insert(outs.inputs.end(), v->begin(), v->end());
  const std::filesystem::path out(a.output);
  outs.files = {out};
  outs.folders = {a.figures_dir.empty() ? out.parent_path() / (out.stem().string() + "_figures")
                                        : std::filesystem::path(a.figures_dir)};
  CheckOutputs(outs);
}

// --json: the drift bins.
nlohmann::json BinsJson(const report::Comparison& c) {
  nlohmann::json bins = nlohmann::json::array();
  for (const auto& b : c.bins) {
    bins.push_back({{"lo", b.lo},
                    {"hi", b.hi},
                    {"n_experiment", b.n_experiment},
                    {"n_simulation", b.n_simulation},
                    {"mean_experiment", JsonNumber(b.mean_experiment)},
                    {"mean_simulation", JsonNumber(b.mean_simulation)},
                    {"se_experiment", JsonNumber(b.se_experiment)},
                    {"se_simulation", JsonNumber(b.se_simulation)},
                    {"difference", JsonNumber(b.difference)},
                    {"combined_se", JsonNumber(b.combined_se)},
                    {"agree", b.agree}});
  }
  return bins;
}

// --json: each side's residence times and their comparison (null when neither side has them).
nlohmann::json ResidenceJson(const report::Comparison& c) {
  nlohmann::json res;
  for (const report::SideAnalysis* side : {&c.experiment, &c.simulation}) {
    if (!side->residence) continue;
    const report::ResidenceStats& r = *side->residence;
    res[side->role] = {{"cycles", r.passes},
                       {"method", r.method},
                       {"tau_over_T", JsonNumber(r.tau_mean)},
                       {"tau_over_T_sd", JsonNumber(r.tau_sd)},
                       {"tau_fl_over_T", JsonNumber(r.tau_fl_mean)},
                       {"tau_fl_over_T_sd", JsonNumber(r.tau_fl_sd)},
                       {"cycle_over_T", JsonNumber(r.cycle_mean)},
                       {"cycle_over_T_sd", JsonNumber(r.cycle_sd)},
                       {"cycle_offset_over_T", JsonNumber(r.offset_mean)}};
  }
  if (c.residence) {
    const report::ResidenceComparison& r = *c.residence;
    res["comparison"] = {{"same_method", r.same_method},
                         {"tau_difference", JsonNumber(r.tau_difference)},
                         {"tau_combined_se", JsonNumber(r.tau_combined_se)},
                         {"tau_agree", r.tau_agree},
                         {"tau_fl_difference", JsonNumber(r.tau_fl_difference)},
                         {"tau_fl_combined_se", JsonNumber(r.tau_fl_combined_se)},
                         {"tau_fl_agree", r.tau_fl_agree},
                         {"cycle_difference", JsonNumber(r.cycle_difference)},
                         {"cycle_combined_se", JsonNumber(r.cycle_combined_se)},
                         {"cycle_agree", r.cycle_agree}};
  }
  return res;
}

// --json: the seed spread per family.
nlohmann::json SpreadJson(const report::SeedSpread& spread) {
  nlohmann::json fam = nlohmann::json::array();
  for (const auto& f : spread.families) {
    fam.push_back({{"family", f.family},
                   {"unit", f.unit},
                   {"pairs", f.pairs},
                   {"chance_ratio", JsonNumber(f.chance_ratio)},
                   {"inflation", f.inflation},
                   {"rms_sim_sim", JsonNumber(f.rms_sim_sim)},
                   {"rms_exp_sim", JsonNumber(f.rms_exp_sim)},
                   {"compared", f.compared},
                   {"agree", f.agree},
                   {"agree_null", f.agree_null}});
  }
  return fam;
}

// --json: the whole summary of a comparison and its report.
nlohmann::json CompareJson(const report::Comparison& c, const report::ReportSummary& s) {
  nlohmann::json j;
  j["report"] = s.report.string();
  j["figures_dir"] = s.figures_dir.string();
  nlohmann::json figs = nlohmann::json::array();
  for (const auto& f : s.figures) figs.push_back(f.string());
  j["figures"] = figs;
  j["figure_names"] = s.figure_names;
  j["bins_compared"] = s.bins_compared;
  j["bins_agree"] = s.bins_agree;
  j["same_tumbler"] = c.same_tumbler;
  j["summary"] = s.summary;
  j["missing"] = s.missing;
  j["warnings"] = c.warnings;
  j["bins"] = BinsJson(c);
  const nlohmann::json res = ResidenceJson(c);
  if (!res.is_null()) j["residence"] = res;
  nlohmann::json wall = nlohmann::json::object();  // the cycle at the equator from the passes, in T
  for (const report::SideAnalysis* side : {&c.experiment, &c.simulation})
    if (side->wall_cycle)
      wall[side->role] = {{"cycle_equator_over_T", JsonNumber(side->wall_cycle->cycle_equator_over_T)},
                          {"offset_over_T", JsonNumber(side->wall_cycle->offset_over_T)},
                          {"se_over_T", JsonNumber(side->wall_cycle->se_over_T)},
                          {"intervals", side->wall_cycle->intervals},
                          {"beads", side->wall_cycle->beads}};
  if (c.wall_cycle)
    wall["comparison"] = {{"difference", JsonNumber(c.wall_cycle->difference)},
                          {"combined_se", JsonNumber(c.wall_cycle->combined_se)},
                          {"agree", c.wall_cycle->agree}};
  if (!wall.empty()) j["wall_cycle"] = wall;
  if (c.experiment.pass_cycle) {
    const report::PassCycle& pc = *c.experiment.pass_cycle;
    j["experiment_pass_cycle"] = {{"source", pc.source},
                                  {"origin", pc.origin},
                                  {"offset_over_T", JsonNumber(pc.offset_over_T)},
                                  {"integer_fraction", JsonNumber(pc.integer_fraction)}};
  }
  if (c.spread) j["seed_spread"] = SpreadJson(*c.spread);
  return j;
}

int RunCompare(const CompareArgs& a, const GlobalFlags& flags) {
  CheckCompareOutputs(a);
  report::CompareOptions options = a.options;
  for (const auto& p : a.exp_sections) options.experiment_section_images.emplace_back(p);
  for (const auto& p : a.sim_sections) options.simulation_section_images.emplace_back(p);
  for (const auto& p : a.replicas) options.simulation_replicas.emplace_back(p);
  std::string why;
  if (!options.IsValid(&why)) throw InputError("compare: " + why);
  report::ReportOptions ro;
  ro.output = a.output;
  ro.figures_dir = a.figures_dir;
  for (const auto& b : a.bench) ro.bench.emplace_back(b);
  ro.paper = !a.no_paper;
  ro.python = a.python;
  ro.draw_figures = !a.no_figures;
  if (!ro.IsValid(&why)) throw InputError("compare: " + why);

  std::vector<std::filesystem::path> exp{a.experiment}, sim{a.simulation};
  exp.insert(exp.end(), a.exp_files.begin(), a.exp_files.end());
  sim.insert(sim.end(), a.sim_files.begin(), a.sim_files.end());
  PrintProgress(flags, fmt::format("compare: reading {} experiment and {} simulation file(s)", exp.size(), sim.size()));
  const report::Comparison c = report::Compare(exp, sim, options);
  PrintProgress(flags, "compare: drawing figures and writing " + a.output);
  const report::ReportSummary s = report::WriteReport(c, ro);

  // Missing data and warnings always reach stderr (even with -q): the report was still written.
  for (const auto& w : c.warnings) std::fprintf(stderr, "tumbler compare: warning: %s\n", w.c_str());
  for (const auto& m : s.missing) std::fprintf(stderr, "tumbler compare: missing: %s\n", m.c_str());

  if (flags.json) {
    PrintJson(CompareJson(c, s));
  } else {
    std::printf("%s\n", s.summary.c_str());
    std::printf("report: %s (%zu figure files in %s)\n", s.report.string().c_str(), s.figures.size(),
                s.figures_dir.string().c_str());
  }
  return 0;
}

}  // namespace

Action AttachCompare(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<CompareArgs>();
  cmd.add_option("experiment", a->experiment, "Experiment observations (HDF5 store, e.g. TRACKS.h5)")->required();
  cmd.add_option("simulation", a->simulation, "Simulation observations (HDF5 store, e.g. RUN.h5)")->required();
  cmd.add_option("-o,--output", a->output,
                 "The HTML report to write; figures go to <name>_figures/ beside it (PNG, PDF)")
      ->required();
  cmd.add_option("--exp-file", a->exp_files,
                 "More experiment observation files, merged into the experiment side (e.g. the "
                 "band.h5 of `tumbler band`, the section.h5 of `tumbler section`; repeatable)");
  cmd.add_option("--sim-file", a->sim_files,
                 "More simulation observation files, merged into the simulation side (e.g. the RUN.trajectory.h5 of "
                 "`tumbler trajectory`: the mean-trajectory section; repeatable)");
  cmd.add_option("--bench", a->bench,
                 "Accuracy-cost benchmark file (the --json FILE of bench/*: docs/formats.md "
                 "\"Accuracy-cost benchmark files\"; also Google Benchmark JSON or {\"rows\": "
                 "[...]}); one figure per knob; repeatable");
  cmd.add_option("--sim-replica", a->replicas,
                 "The simulation's scene run again with another seed (`tumbler sim --seed N`): "
                 "its spread is the null the agreement verdicts are judged against; repeatable");
  cmd.add_option("--figures-dir", a->figures_dir, "Folder for the PNG/PDF figures (default: beside the report)");
  cmd.add_option("--bin-width", a->options.bin_width_d,
                 "Drift bin width in particle diameters d (dimensionless; paper: 1.25)");
  cmd.add_option("--confidence", a->options.confidence,
                 "Confidence level of intervals and of the agreement test (dimensionless, in (0,1))");
  cmd.add_option("--degree", a->options.fit_degree, "Degree of the weighted polynomial fit (1..4)");
  cmd.add_option("--alpha", a->options.lack_of_fit_alpha,
                 "Significance level of the lack-of-fit F-test (dimensionless; paper: 0.01)");
  cmd.add_option("--exp-section", a->exp_sections, "Cross-section photo(s) of the experiment (image files)");
  cmd.add_option("--sim-section", a->sim_sections, "Cross-section render(s) of the simulation (image files)");
  cmd.add_option("--python", a->python, "Python interpreter with matplotlib (default /usr/bin/python3)");
  cmd.add_flag("--no-figures", a->no_figures, "Write the report without figures (no Python)");
  cmd.add_flag("--no-paper", a->no_paper, "Do not draw the paper's values (Zaman et al. 2013) as a third series");
  cmd.add_option("--repose-skip", a->options.repose_skip_rotations,
                 "Rotations of spin-up left out of the angle of repose (rotations, >= 0)")
      ->capture_default_str();
  return [a, &flags] { return RunCompare(*a, flags); };
}

}  // namespace tumbler::app
