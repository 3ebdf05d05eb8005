#pragma once
// The paper's Fig. 9: the mean trajectory of a run, from the mean velocity field its field
// observer stored ([observe] field), integrated from a start point for a number of rotations
// (velocity_field.h MeanTrajectory), with its passes through the flowing layer counted.
//
//   RunTrajectoryOptions o;  o.z_over_W = 0.53;  o.depth = 0.6e-3;  o.rotations = 35;
//   RunTrajectory t = TraceRunTrajectory("cone.h5", o);   // t.passes, t.pass_z, t.trajectory
//
// The start, unless given: under the axis (x = 0) at z = z_over_W W, `depth` below the run's
// mean free surface there (the free-surface observer's height at x = z = 0, frames from
// skip_rotations on; the surface is a plane). A pass is a crossing of x = 0 against the solid
// body's motion there: the flowing layer runs downhill, the fixed bed turns with the wall.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tumbler/core/store.h"
#include "tumbler/sim/velocity_field.h"

namespace tumbler::sim {

struct RunTrajectoryOptions {
  std::optional<Eigen::Vector3d> start;  // m; absent: from z_over_W and depth
  double z_over_W = 0.53;                // the paper's Fig. 9: z/W = 0.53
  double depth = 0.6e-3;                 // m below the free surface (the paper: 0.6 mm)
  double rotations = 35.0;               // integrated time, in tumbler periods
  int steps_per_rotation = 400;          // integration step T / steps_per_rotation
  double skip_rotations = 0.25;          // free-surface frames before this are the spin-up
  double min_weight = 0.5;               // of the sampled corners in the interpolation (velocity_field.h)
  bool IsValid(std::string* why) const;
};

struct RunTrajectory {
  Trajectory trajectory;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  std::string start_from;   // how the start was chosen, one line
  double period = 0.0;      // T, s
  double level = 0.0;       // m: the free surface at x = z = 0 (NaN when the start was given)
  double half_width = 0.0;  // W, m
  double particle_diameter = 0.0;
  std::vector<double> pass_t, pass_z;  // each pass through the flowing layer: time, s, and z, m
  // (z of the last pass - z of the first) / (passes - 1) / d: the mean trajectory's drift per
  // pass (NaN for fewer than two passes).
  double drift_per_pass_d = 0.0;
  std::string run;    // the run's file, as given
  FileMeta run_meta;  // the run's /meta (its tumbler keys go into the trajectory's file)
};

// Throws InputError naming the file: no field in it (the scene had no [observe] field), no
// tumbler in its /meta, no free surface to start from (without options.start), bad options.
RunTrajectory TraceRunTrajectory(const std::filesystem::path& run, const RunTrajectoryOptions& options);

// TRAJ.h5: /meta (kind simulation, the run's tumbler keys, source: the run and the start) and the
// tables `trajectory` (t [s], x, y, z [m]; attributes start, stop, dt, start_from, passes,
// drift_per_pass_d) and `trajectory_passes` (t [s], z [m], z_over_W [1]). Nothing appears at
// `file` unless the whole file was written.
void WriteTrajectoryStore(const std::filesystem::path& file, const RunTrajectory& t, const std::string& author);

}  // namespace tumbler::sim
