#pragma once
// Mean velocity field and mean trajectories (paper Sec. IV A).
//
// VelocityField: a regular grid of cubic bins of edge `bin` covering a box (normally the
// tumbler's bounding box, BoxAround). The grid is centred on the box: n_i = ceil(extent_i / bin)
// bins along axis i, origin = box centre - n bin / 2, so a box symmetric about z = 0 gives bins
// symmetric about the equator. Add(frame) accumulates, per bin, the velocity sum and the number
// of moving particles (species != -1; fixed wall particles are ignored) whose centre lies in the
// bin; Mean() is sum / count (0 where count = 0: read Counts() to know which bins are sampled).
//
// Interpolate(p): trilinear interpolation between bin centres. A corner bin with fewer than
// `min_count` samples (or off the grid) drops out and the remaining weights are renormalised;
// when the weight left is below `min_weight` the point counts as unsampled (min_weight = 1:
// strict trilinear, all 8 corners sampled). Points outside the grid box are kOutsideGrid.
// A linear field sampled symmetrically in each bin is reproduced exactly.
//
// MeanTrajectory: explicit midpoint rule (second-order Runge–Kutta)
//   k1 = v(x_n), k2 = v(x_n + dt/2 k1), x_{n+1} = x_n + dt k2
// through the interpolated field. It stops cleanly, with a reason, when an evaluation point is
// unsampled / off the grid, leaves the tumbler (if given), at max_time, or when the speed falls
// below `min_speed`. At a boundary the last step is retried with dt halved up to
// `boundary_refinements` times, so the trajectory ends within |v| dt / 2^k of the boundary; every
// stored point is inside and finite.
//
// Storage (for the observer): Mean() at kFieldVelocityPath, Counts() at kFieldCountsPath,
// GridTable() as table kFieldGridTable; FromStored() rebuilds the field from the three.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tumbler/core/geometry.h"
#include "tumbler/core/observations.h"
#include "tumbler/core/store.h"

namespace tumbler::sim {

inline constexpr const char* kFieldVelocityPath = "/observations/field/velocity";
inline constexpr const char* kFieldCountsPath = "/observations/field/counts";
inline constexpr const char* kFieldGridTable = "field_grid";
inline constexpr const char* kTrajectoryTable = "trajectory";

struct VelocityFieldOptions {
  Eigen::Vector3d box_min = Eigen::Vector3d::Zero();  // m, corner of the box to cover
  Eigen::Vector3d box_max = Eigen::Vector3d::Zero();  // m, > box_min on every axis
  double bin = 0.0;                                   // cubic bin edge, m (> 0; scenes give 1.3 d)
  int min_count = 1;                                  // samples a bin needs to take part in the interpolation, >= 1
  double min_weight = 0.5;                            // trilinear weight of the sampled corners needed, (0, 1]
  std::int64_t max_bins = 50'000'000;                 // refuse grids larger than this
  bool IsValid(std::string* why) const;
};

// Bounding box of a tumbler centred at the origin (axis z), grown by `margin` (m) on every side.
void BoxAround(const Tumbler& tumbler, double margin, Eigen::Vector3d* box_min, Eigen::Vector3d* box_max);

enum class InterpolationStatus { kOk, kOutsideGrid, kUnsampled };
const char* ToString(InterpolationStatus s);  // "ok" | "outside grid" | "unsampled"

class VelocityField {
 public:
  // Throws InputError ("velocity field: <field>: ...") if !options.IsValid.
  explicit VelocityField(const VelocityFieldOptions& options);

  // Accumulates one snapshot. Needs frame.velocity (InputError "velocity field: frame at step
  // S has no velocities"); species optional (absent = all moving). Particles outside the grid
  // are counted in outside_samples().
  void Add(const FrameView& frame);

  const VelocityFieldOptions& options() const { return options_; }
  int nx() const { return n_[0]; }
  int ny() const { return n_[1]; }
  int nz() const { return n_[2]; }
  const Eigen::Vector3d& origin() const { return origin_; }  // m, lower corner of bin (0,0,0)
  double bin() const { return options_.bin; }
  std::int64_t frames() const { return frames_; }
  std::int64_t samples() const { return samples_; }          // particle samples in bins
  std::int64_t outside_samples() const { return outside_; }  // moving particles off the grid
  Eigen::Vector3d BinCenter(int i, int j, int k) const;      // m
  std::int64_t Count(int i, int j, int k) const;
  Eigen::Vector3d MeanAt(int i, int j, int k) const;  // m/s; 0 when Count = 0

  // (nx x ny x nz x 3), m/s, row-major (i slowest). Unsampled bins hold 0.
  Array Mean() const;
  // (nx x ny x nz), int64, unit "1".
  Array Counts() const;
  // One row: origin_x, origin_y, origin_z [m], bin [m], nx, ny, nz, frames, samples,
  // min_count [1] (int). Name kFieldGridTable.
  ObservationTable GridTable() const;
  // Rebuilds a field from what Mean/Counts/GridTable stored (min_weight from the argument).
  // Throws InputError when the shapes do not match the grid.
  static VelocityField FromStored(const Array& mean, const Array& counts, const ObservationTable& grid,
                                  double min_weight = 0.5);

  // Interpolated mean velocity at p (m) into *v (m/s); *v untouched unless kOk.
  InterpolationStatus Interpolate(const Eigen::Vector3d& p, Eigen::Vector3d* v) const;

 private:
  std::int64_t Index(int i, int j, int k) const { return (static_cast<std::int64_t>(i) * n_[1] + j) * n_[2] + k; }
  VelocityFieldOptions options_;
  int n_[3] = {0, 0, 0};
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::vector<double> sum_;          // (bins x 3), m/s
  std::vector<std::int64_t> count_;  // (bins)
  std::int64_t frames_ = 0, samples_ = 0, outside_ = 0;
};

struct TrajectoryOptions {
  double dt = 0.0;                         // integration step, s (> 0)
  double max_time = 0.0;                   // s (> 0)
  std::optional<TumblerGeometry> tumbler;  // if set: stop when leaving it (centred at origin)
  double wall_margin = 0.0;                // m: "inside" = at least this far inside the tumbler wall (>= 0)
  double min_speed = 0.0;                  // m/s: stop when |v| falls below (0 = never)
  int boundary_refinements = 12;           // dt halvings of the last step at a boundary, 0..40
  std::size_t max_points = 10'000'000;     // safety cap on stored points
  bool IsValid(std::string* why) const;
};

enum class TrajectoryStop {
  kMaxTime,       // reached max_time
  kLeftSampled,   // the next step would use an unsampled / off-grid point
  kLeftTumbler,   // the next step would leave the tumbler
  kStalled,       // |v| < min_speed
  kStartOutside,  // the start point itself is unsampled, off the grid or outside the tumbler
  kMaxPoints,     // max_points reached
};
const char* ToString(TrajectoryStop s);  // "max time" | "left sampled region" | ...

struct Trajectory {
  std::vector<double> t;           // (points), s, from 0
  std::vector<Eigen::Vector3d> x;  // (points), m; x[0] = start (if inside)
  TrajectoryStop stop = TrajectoryStop::kStartOutside;
  InterpolationStatus last_status = InterpolationStatus::kOk;  // why the field said no
  int steps = 0;                                               // accepted steps (refined ones included)
  std::string message;                                         // one line
  // Table kTrajectoryTable: t [s], x, y, z [m]; attributes "stop" (ToString(stop)), "dt".
  ObservationTable ToTable() const;
};

// Throws InputError if !options.IsValid or start is not finite.
Trajectory MeanTrajectory(const VelocityField& field, const Eigen::Vector3d& start, const TrajectoryOptions& options);

}  // namespace tumbler::sim
