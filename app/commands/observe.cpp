// `tumbler observe RUN.h5 [-o OUT.h5] [--passes] [--residence] [--repose] [--field BIN,EVERY]
//  [--band-rotations R,...] [--sections X,...] [--shape ... tumbler options] [--json]`:
// (re)compute the observations of a run from its snapshots (sim/observer.h, ObserveFile).
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"
#include "tumbler/sim/observer.h"

namespace tumbler::app {
namespace {

struct ObserveArgs {
  std::string input, output;
  bool passes = false, residence = false, repose = false;
  std::vector<double> field;  // bin (d), every (steps)
  std::vector<double> band_rotations, sections;
  std::string shape;
  double diameter = 0, equator_diameter = 0, pole_diameter = 0, width = 0, fill = 0, rpm = 0, particle_diameter = 0;
  int tracer_id = -2;
  double skip_before = -1e300;
};

int RunObserve(const ObserveArgs& a, const GlobalFlags& flags) {
  // -o naming the input itself is the in-place mode (as without -o): not an output to check.
  std::error_code same_ec;
  if (!a.output.empty() && !std::filesystem::equivalent(a.output, a.input, same_ec)) {
    const std::filesystem::path out(a.output);
    CheckOutputs({{a.input}, {out, std::filesystem::path(out).replace_extension(".xdmf")}});
  }
  sim::ObserveFileOptions o;
  o.input = a.input;
  o.author = flags.author;
  o.output = a.output;
  o.tracer_id = a.tracer_id;
  o.skip_before = a.skip_before;
  const bool asked =
      a.passes || a.residence || a.repose || !a.field.empty() || !a.band_rotations.empty() || !a.sections.empty();
  if (asked) {
    sim::ObserverRequest r;
    r.spec.passes = a.passes;
    r.residence = a.residence;
    r.free_surface = a.repose;
    if (!a.field.empty()) {
      if (a.field.size() != 2 || !(a.field[0] > 0) || !(a.field[1] >= 1) || a.field[1] != std::floor(a.field[1]))
        throw InputError(
            "--field: expected BIN,EVERY (bin width in particle diameters > 0, sampling interval "
            "in steps, an integer >= 1)");
      r.spec.field = sim::FieldObserveSpec{a.field[0], static_cast<int>(a.field[1])};
    }
    r.spec.band_rotations = a.band_rotations;
    r.spec.sections = a.sections;
    o.request = r;
  }
  if (!a.shape.empty()) {
    TumblerKeys k;
    if (!ParseTumblerShape(a.shape, &k.tumbler.shape))
      throw InputError(fmt::format("--shape: expected sphere, double-cone or cylinder, got '{}'", a.shape));
    k.tumbler.diameter = a.diameter;
    k.tumbler.equator_diameter = a.equator_diameter;
    k.tumbler.pole_diameter = a.pole_diameter;
    k.tumbler.width = a.width;
    std::string why;
    if (!k.tumbler.IsValid(&why)) throw InputError("--shape/--diameter/--width: " + why);
    k.fill = a.fill;
    k.rpm = a.rpm;
    k.particle_diameter = a.particle_diameter;
    o.keys = k;
  }
  const sim::ObserveFileSummary s = sim::ObserveFile(o);
  if (flags.json) {
    nlohmann::json tables = nlohmann::json::array();
    for (const auto& [name, rows] : s.tables) tables.push_back({{"name", name}, {"rows", rows}});
    nlohmann::json used = nlohmann::json::object();
    for (std::size_t i = 0; i < s.observers.size() && i < s.frames_used.size(); ++i)
      used[s.observers[i]] = s.frames_used[i];
    PrintJson({{"input", a.input},
               {"output", s.output.string()},
               {"frames", s.frames},
               {"observers", s.observers},
               {"frames_used", used},
               {"unavailable", s.unavailable},
               {"tables", tables},
               {"observe_seconds", s.seconds},
               {"warnings", s.warnings},
               {"notes", s.notes}});
  } else {
    std::printf("observe: %zu frames, observers %s -> %s\n", s.frames,
                fmt::format("{}", fmt::join(s.observers, ", ")).c_str(), s.output.string().c_str());
    for (const auto& [name, rows] : s.tables) std::printf("  /observations/%s: %zu rows\n", name.c_str(), rows);
    for (const auto& n : s.notes) std::printf("  %s\n", n.c_str());
    for (const auto& w : s.warnings) std::printf("  warning: %s\n", w.c_str());
  }
  return 0;
}

}  // namespace

Action AttachObserve(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<ObserveArgs>();
  cmd.add_option("RUN", a->input, "Run file RUN.h5 with snapshots (tumbler sim, or tumbler import liggghts)")
      ->required();
  cmd.add_option("-o,--output", a->output,
                 "Write /meta + the observation tables to this new file instead of adding them to RUN.h5 in place");
  cmd.add_flag("--passes", a->passes, "Passes at the wall: dz per fixed-bed pass (m), table `passes`");
  cmd.add_flag("--residence", a->residence, "Tracer residence times tau/T and tau_fl/T (1), table `residence`");
  cmd.add_flag("--repose", a->repose, "Free surface: dynamic angle of repose (rad) vs time (s), table `free_surface`");
  cmd.add_option("--field", a->field, "Mean velocity field: BIN,EVERY (bin width in particle diameters, steps)")
      ->delimiter(',')
      ->expected(2);
  cmd.add_option("--band-rotations", a->band_rotations,
                 "Band on the free surface at these rotations (1), comma-separated")
      ->delimiter(',');
  cmd.add_option("--sections", a->sections, "x offsets of yz section planes (m), comma-separated")->delimiter(',');
  cmd.add_option("--shape", a->shape,
                 "Tumbler shape (sphere | double-cone | cylinder) when /meta has no tumbler keys; with --diameter, "
                 "--fill, --rpm, --particle-diameter");
  cmd.add_option("--diameter", a->diameter, "Tumbler diameter, m (sphere, cylinder)");
  cmd.add_option("--equator-diameter", a->equator_diameter, "Double cone equator diameter D_e, m");
  cmd.add_option("--pole-diameter", a->pole_diameter, "Double cone pole diameter D_p, m");
  cmd.add_option("--width", a->width, "Double cone total width 2W / cylinder length, m");
  cmd.add_option("--fill", a->fill, "Fill fraction by volume (1)");
  cmd.add_option("--rpm", a->rpm, "Rotation rate, rev/min");
  cmd.add_option("--particle-diameter", a->particle_diameter, "Bead diameter d, m");
  cmd.add_option("--tracer-id", a->tracer_id,
                 "Particle id of the one tracer to observe (default: every tracer: /meta tracer_ids, else the "
                 "species-2 beads; -1: none)");
  cmd.add_option("--skip-before", a->skip_before, "Observe only frames at or after this time since rotation start, s");
  return [a, &flags] { return RunObserve(*a, flags); };
}

}  // namespace tumbler::app
