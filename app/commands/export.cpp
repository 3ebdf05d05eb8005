// `tumbler export liggghts SCENE.toml -o DIR [--ranks N] [--mesh-edge E] [--json]`
// Writes a LIGGGHTS 3.8 run of the scene (sim/liggghts_export.h): the deck, the initial beads,
// the wall mesh (STL), run.sh (mpirun), the scene and tumbler_export.json for the way back
// (`tumbler import liggghts`).
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"
#include "tumbler/sim/liggghts_export.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::app {
namespace {

struct ExportArgs {
  std::string scene;
  sim::LiggghtsExportOptions options;
  std::string output_dir;
};

int RunExportLiggghts(const ExportArgs& a, const GlobalFlags& flags) {
  {
    OutputSet outs;
    outs.inputs = {a.scene};
    outs.folders = {a.output_dir};
    const std::filesystem::path dir(a.output_dir);
    for (const char* f :
         {"in.tumbler", "particles.data", "tumbler_wall.stl", "run.sh", "scene.toml", "tumbler_export.json"})
      outs.files.push_back(dir / f);
    // The files go into DIR, which may not exist yet: only their names are checked then.
    if (!std::filesystem::is_directory(dir)) outs.files.clear();
    CheckOutputs(outs);
  }
  sim::LiggghtsExportOptions o = a.options;
  o.output_dir = a.output_dir;
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  const sim::Scene scene = sim::LoadScene(a.scene);
  const sim::LiggghtsExportSummary s = sim::ExportLiggghts(scene, o);
  if (flags.json) {
    nlohmann::json files = nlohmann::json::array();
    for (const auto& f : s.files) files.push_back(f.string());
    PrintJson({{"deck", s.deck.string()},
               {"files", files},
               {"particles", s.particles},
               {"wall_triangles", s.wall_triangles},
               {"dt", s.dt},
               {"settle_chunk_steps", s.settle_chunk_steps},
               {"settle_min_chunks", s.settle_min_chunks},
               {"settle_max_chunks", s.settle_max_chunks},
               {"rotation_steps", s.rotation_steps},
               {"snapshot_every", s.snapshot_every},
               {"omega", s.omega},
               {"ranks", o.ranks},
               {"contact", s.contact},
               {"effects", s.effects},
               {"warnings", s.warnings}});
  } else {
    std::printf(
        "export liggghts: %s -> %s (%d beads, wall %zu triangles, dt %g s, %lld rotation steps, "
        "dump every %lld steps)\n  run: bash %s/run.sh   then: tumbler import liggghts %s/dump.*.liggghts -o RUN.h5\n",
        a.scene.c_str(), s.deck.string().c_str(), s.particles, s.wall_triangles, s.dt,
        static_cast<long long>(s.rotation_steps), static_cast<long long>(s.snapshot_every), a.output_dir.c_str(),
        a.output_dir.c_str());
    for (const auto& w : s.warnings) std::printf("  warning: %s\n", w.c_str());
  }
  return 0;
}

}  // namespace

Action AttachExport(CLI::App& cmd, const GlobalFlags& flags) {
  cmd.require_subcommand(1);
  auto a = std::make_shared<ExportArgs>();
  CLI::App* lig =
      cmd.add_subcommand("liggghts", "A LIGGGHTS 3.8 (MPI) run of a tumbler scene: deck, beads, STL wall, run.sh");
  lig->fallthrough();
  lig->add_option("SCENE", a->scene, "Scene file (TOML; a tumbler scene with a smooth wall; SI units)")->required();
  lig->add_option("-o,--output", a->output_dir, "Output folder DIR (created if missing; its files are replaced)")
      ->required();
  lig->add_option("--ranks", a->options.ranks, "MPI ranks run.sh starts (count, >= 1)")->capture_default_str();
  lig->add_option("--mesh-edge", a->options.mesh_edge, "Wall facet edge, m (0: 0.7 particle diameters)")
      ->capture_default_str();
  lig->add_option("--liggghts", a->options.liggghts, "LIGGGHTS binary run.sh calls (name or path)")
      ->capture_default_str();
  return [a, &flags] { return RunExportLiggghts(*a, flags); };
}

}  // namespace tumbler::app
