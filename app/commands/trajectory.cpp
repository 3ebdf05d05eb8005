// `tumbler trajectory RUN.h5 [--at Z_OVER_W] [--depth MM | --start X,Y,Z] [--rotations 35]
// [-o TRAJ.h5] [--json]`: the paper's Fig. 9, the mean trajectory through the run's mean velocity
// field from a start under the free surface, and its passes through the flowing layer
// (sim/run_trajectory.h).
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"
#include "tumbler/sim/run_trajectory.h"

namespace tumbler::app {
namespace {

struct TrajectoryArgs {
  std::string run, output;
  double at = 0.53, depth_mm = 0.6, rotations = 35.0;
  std::vector<double> start;
  int steps_per_rotation = 400;
};

int RunTrajectoryCommand(const TrajectoryArgs& a, const GlobalFlags& flags) {
  sim::RunTrajectoryOptions o;
  if (!a.start.empty()) o.start = Eigen::Vector3d(a.start[0], a.start[1], a.start[2]);
  o.z_over_W = a.at;
  o.depth = 1e-3 * a.depth_mm;
  o.rotations = a.rotations;
  o.steps_per_rotation = a.steps_per_rotation;
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  if (!a.output.empty()) CheckOutputs({{a.run}, {a.output}});
  const sim::RunTrajectory t = sim::TraceRunTrajectory(a.run, o);
  if (!a.output.empty()) sim::WriteTrajectoryStore(a.output, t, flags.author);
  const sim::Trajectory& tr = t.trajectory;
  const double duration = tr.t.empty() ? 0.0 : tr.t.back();
  if (flags.json) {
    nlohmann::json j;
    j["run"] = a.run;
    j["start"] = {t.start.x(), t.start.y(), t.start.z()};
    j["start_from"] = t.start_from;
    j["points"] = tr.t.size();
    j["duration_rotations"] = duration / t.period;
    j["stop"] = sim::ToString(tr.stop);
    j["message"] = tr.message;
    j["passes"] = t.pass_z.size();
    std::vector<double> zw;
    for (double z : t.pass_z) zw.push_back(z / t.half_width);
    j["pass_z_over_W"] = zw;
    j["drift_per_pass_d"] = JsonNumber(t.drift_per_pass_d);
    if (!a.output.empty()) j["output"] = a.output;
    PrintJson(j);
    return 0;
  }
  std::printf("%s: start %s at (%.4g, %.4g, %.4g) m; %zu points over %.2f rotations (%s)\n", a.run.c_str(),
              t.start_from.c_str(), t.start.x(), t.start.y(), t.start.z(), tr.t.size(), duration / t.period,
              sim::ToString(tr.stop));
  if (t.pass_z.size() >= 2)
    std::printf("%zu passes through the flowing layer: z/W %.3f -> %.3f, %.3f d per pass (%s)\n", t.pass_z.size(),
                t.pass_z.front() / t.half_width, t.pass_z.back() / t.half_width, t.drift_per_pass_d,
                t.drift_per_pass_d * t.start.z() > 0 ? "poleward" : "equatorward");
  else
    std::printf("%zu passes through the flowing layer\n", t.pass_z.size());
  if (!a.output.empty()) std::printf("wrote %s\n", a.output.c_str());
  return 0;
}

}  // namespace

Action AttachTrajectory(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<TrajectoryArgs>();
  cmd.add_option("RUN", a->run, "A run with a mean velocity field (a scene with [observe] field; tumbler sim/observe)")
      ->required();
  cmd.add_option("--at", a->at, "Start under the axis at this z/W (W: the tumbler's half width; the paper: 0.53)")
      ->check(CLI::Range(-1.0, 1.0));
  cmd.add_option("--depth", a->depth_mm,
                 "Start this far below the run's mean free surface, mm (the paper: 0.6; needs a free_surface table)")
      ->check(CLI::Range(0.0, 1000.0));
  cmd.add_option("--start", a->start, "X,Y,Z: start here instead, m (the tumbler's frame: axis z, gravity -y)")
      ->delimiter(',')
      ->expected(3);
  cmd.add_option("--rotations", a->rotations, "Integrate for this many tumbler periods (the paper: 35)")
      ->check(CLI::Range(0.01, 10000.0));
  cmd.add_option("--steps-per-rotation", a->steps_per_rotation, "Integration step T/N (midpoint rule)")
      ->check(CLI::Range(10, 100000));
  cmd.add_option("-o,--output", a->output, "TRAJ.h5: the trajectory (t, x, y, z) and its passes (t, z, z/W)");
  return [a, &flags] { return RunTrajectoryCommand(*a, flags); };
}

}  // namespace tumbler::app
