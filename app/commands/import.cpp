// `tumbler import liggghts DUMP... -o RUN.h5 [--dt DT] [--scene SCENE.toml] [--json]`
// LIGGGHTS text dumps -> H5MD snapshots (sim/liggghts_import.h), so `tumbler observe` and
// `tumbler compare` read a LIGGGHTS run like a tumbler one.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"
#include "tumbler/sim/liggghts_import.h"

namespace tumbler::app {
namespace {

struct ImportArgs {
  std::vector<std::string> dumps;
  std::string output, scene;
  double dt = 0.0;
};

int RunImportLiggghts(const ImportArgs& a, const GlobalFlags& flags) {
  {
    OutputSet outs;
    outs.inputs.assign(a.dumps.begin(), a.dumps.end());
    outs.inputs.push_back(a.scene);
    const std::filesystem::path out(a.output);
    outs.files = {out, std::filesystem::path(out).replace_extension(".xdmf")};
    CheckOutputs(outs);
  }
  sim::LiggghtsImportOptions o;
  o.author = flags.author;
  for (const auto& d : a.dumps) o.dumps.emplace_back(d);
  o.output = a.output;
  o.dt = a.dt;
  o.scene = a.scene;
  const sim::LiggghtsImportSummary s = sim::ImportLiggghts(o);
  if (flags.json) {
    PrintJson(
        {{"output", a.output},
         {"frames", s.frames},
         {"particles", s.particles},
         {"first_step", s.first_step},
         {"last_step", s.last_step},
         {"first_time", s.first_time},
         {"last_time", s.last_time},
         {"dt", s.dt},
         {"dt_source", s.dt_source},
         {"scene", s.scene},
         {"rotation_start_step", s.rotation_start_step ? nlohmann::json(*s.rotation_start_step) : nlohmann::json()},
         {"warnings", s.warnings}});
  } else {
    std::printf("import liggghts: %zu frames x %zu particles (t = %g .. %g s, dt %g s) -> %s\n", s.frames, s.particles,
                s.first_time, s.last_time, s.dt, a.output.c_str());
    for (const auto& w : s.warnings) std::printf("  warning: %s\n", w.c_str());
  }
  return 0;
}

}  // namespace

Action AttachImport(CLI::App& cmd, const GlobalFlags& flags) {
  cmd.require_subcommand(1);
  auto a = std::make_shared<ImportArgs>();
  CLI::App* lig = cmd.add_subcommand("liggghts", "LIGGGHTS/LAMMPS text dumps -> H5MD snapshots (RUN.h5)");
  lig->fallthrough();
  lig->add_option("DUMP", a->dumps, "LIGGGHTS text dump files (one or several frames each, any order)")->required();
  lig->add_option("-o,--output", a->output, "Output run file RUN.h5 (H5MD snapshots + /meta; RUN.xdmf beside it)")
      ->required();
  lig->add_option("--dt", a->dt, "LIGGGHTS time step, s (0: from tumbler_export.json beside the dumps)")
      ->capture_default_str();
  lig->add_option("--scene", a->scene, "Scene file stored in /meta (default: scene.toml beside the dumps)");
  return [a, &flags] { return RunImportLiggghts(*a, flags); };
}

}  // namespace tumbler::app
