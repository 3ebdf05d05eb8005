// `tumbler sim SCENE.toml -o RUN.h5 [--threads N] [--resume] [--json]`: run a scene (DEM).
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/checkpoint.h"
#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::app {
namespace {

struct SimArgs {
  std::string scene;
  std::string output;
  int threads = 1;
  bool resume = false;
  double progress_interval = 2.0;
  std::optional<std::int64_t> seed;
};

nlohmann::json LawJson(const sim::ContactLaw& l) {
  return {{"m_eff", l.m_eff},
          {"stiffness", l.stiffness},
          {"damping", l.damping},
          {"tangential_stiffness", l.tangential_stiffness},
          {"friction", l.friction},
          {"collision_time", l.collision_time},
          {"restitution", l.restitution}};
}

int RunSim(const SimArgs& a, const GlobalFlags& flags) {
  const std::filesystem::path out(a.output);
  CheckOutputs({{a.scene},
                {out, std::filesystem::path(out).replace_extension(".xdmf"), sim::CheckpointPath(out),
                 StoreWriter::PartialPath(out)}});
  const sim::Scene scene = sim::LoadScene(a.scene);
  sim::RunOptions opt;
  opt.output = a.output;
  opt.threads = a.threads;
  opt.resume = a.resume;
  opt.author = flags.author;
  opt.progress_interval = a.progress_interval;
  if (a.seed) {
    if (*a.seed < 0) throw InputError(fmt::format("--seed: expected an integer >= 0, got {}", *a.seed));
    opt.seed = static_cast<std::uint64_t>(*a.seed);
  }
  std::string why;
  if (!opt.IsValid(&why)) throw InputError(why);
  if (!flags.quiet) {
    PrintProgress(flags, "sim: " + scene.contact.Describe());
    for (const std::string& w : scene.contact.warnings) PrintProgress(flags, "sim: warning: " + w);
    opt.progress = [&flags](const sim::Progress& p) { PrintProgress(flags, p.Line()); };
  }
  const sim::RunSummary s = sim::RunScene(scene, opt);
  if (flags.json) {
    nlohmann::json j;
    j["steps"] = s.steps;
    j["particles"] = s.particles;
    j["wall_particles"] = s.wall_particles;
    j["wall_seconds"] = s.wall_seconds;
    j["particle_steps_per_second"] = s.particle_steps_per_second;
    j["particle_steps_per_second_phase"] = scene.is_tumbler() ? "rotation" : "whole run";
    j["timing"] = {{"pair", s.timing.pair},         {"wall", s.timing.wall},       {"integrate", s.timing.integrate},
                   {"neighbor", s.timing.neighbor}, {"observe", s.timing.observe}, {"output", s.timing.output}};
    j["warnings"] = {{"total", s.warnings.total()},
                     {"nonfinite", s.warnings.nonfinite},
                     {"overlap", s.warnings.overlap},
                     {"outside", s.warnings.outside},
                     {"max_overlap_fraction", s.warnings.max_overlap_fraction},
                     {"messages", s.warning_messages}};
    j["effects"] = s.effects;
    j["contact"] = {{"source", sim::ToString(s.contact.source)},
                    {"reference_mass", s.contact.reference_mass},
                    {"particle_particle", LawJson(s.contact.particle)},
                    {"particle_wall", LawJson(s.contact.wall)},
                    {"warnings", s.contact.warnings}};
    j["dt"] = s.dt;
    j["simulated_time"] = s.simulated_time;
    j["resumed"] = s.resumed;
    j["snapshots"] = s.snapshots;
    j["output"] = a.output;
    if (s.settled) {
      j["settled_level"] = JsonNumber(s.settled_level);
      j["predicted_level"] = JsonNumber(s.predicted_level);
      j["achieved_fill"] = JsonNumber(s.achieved_fill);
      j["fill_settles"] = s.fill_settles;
      j["settle"] = {{"converged", s.settle_converged}, {"steps", s.settle_steps}, {"time", s.settle_time}};
      j["band_particles"] = s.band_particles;
      j["tracer_id"] = s.tracer_id;
    }
    PrintJson(j);
  } else {
    std::fprintf(stdout, "%s\n", s.BriefReport().c_str());
    for (const std::string& m : s.warning_messages) std::fprintf(stdout, "note: %s\n", m.c_str());
    std::fprintf(stdout, "wrote %s\n", a.output.c_str());
  }
  return 0;
}

}  // namespace

Action AttachSim(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<SimArgs>();
  cmd.add_option("SCENE", a->scene, "Scene file (TOML; every table and key with its unit: docs/scenes.md; SI units)")
      ->required();
  cmd.add_option("-o,--output", a->output, "Output run file RUN.h5 (H5MD snapshots + /meta; RUN.xdmf beside it)")
      ->required();
  cmd.add_option("--threads", a->threads,
                 "OpenMP threads (count, >= 1). A run gives the same bits on any count. Every step waits for "
                 "every thread: give no more threads than cores that are free of other work, or it runs far slower")
      ->capture_default_str();
  cmd.add_flag("--resume", a->resume,
               "Continue an interrupted run from RUN.h5.checkpoint (same scene; any --threads); "
               "ends bitwise identical to an uninterrupted run");
  cmd.add_option("--seed", a->seed,
                 "Seed of the initial packing (integer >= 0), instead of the scene's `seed`: the "
                 "same scene run again with another seed is the spread chance alone gives "
                 "(`tumbler compare --sim-replica`); /meta seed and seed_source record it");
  cmd.add_option("--progress-interval", a->progress_interval, "Wall seconds between progress lines on stderr (s)")
      ->capture_default_str();
  return [a, &flags] { return RunSim(*a, flags); };
}

}  // namespace tumbler::app
