#include "tumbler/sim/run_trajectory.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"

namespace tumbler::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Mean height at x = z = 0 of the fitted free-surface frames after the spin-up.
double SurfaceLevel(const StoreReader& rd, double period, double skip_rotations) {
  const std::string name = rd.path().string();
  if (!rd.has_table("free_surface"))
    throw InputError(
        fmt::format("{}: no free_surface table to start under the surface from (a scene with [observe] "
                    "repose = true), and no --start",
                    name));
  const ObservationTable t = rd.ReadTable("free_surface");
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < t.rows(); ++i)
    if (t.Real("time")[i] >= skip_rotations * period && t.Integer("ok")[i] != 0 && std::isfinite(t.Real("height")[i]))
      sum += t.Real("height")[i], ++n;
  if (n == 0) throw InputError(fmt::format("{}: free_surface: no fitted frame after the spin-up", name));
  return sum / n;
}

}  // namespace

bool RunTrajectoryOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (start && !start->allFinite()) return fail("start: expected three finite numbers");
  if (!(std::abs(z_over_W) <= 1.0)) return fail(fmt::format("z/W: expected -1..1, got {}", z_over_W));
  if (!(depth >= 0.0) || !std::isfinite(depth)) return fail(fmt::format("depth: expected >= 0 m, got {}", depth));
  if (!(rotations > 0.0 && rotations <= 10000.0))
    return fail(fmt::format("rotations: expected (0, 10000], got {}", rotations));
  if (steps_per_rotation < 10 || steps_per_rotation > 100000)
    return fail(fmt::format("steps per rotation: expected 10..100000, got {}", steps_per_rotation));
  if (!(skip_rotations >= 0.0)) return fail("skip rotations: expected >= 0");
  if (!(min_weight > 0.0 && min_weight <= 1.0)) return fail("min weight: expected (0, 1]");
  return true;
}

RunTrajectory TraceRunTrajectory(const std::filesystem::path& run, const RunTrajectoryOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("trajectory: " + why);
  const StoreReader rd(run);
  const std::string name = run.string();
  const std::optional<TumblerKeys> keys = ReadTumblerKeys(rd.meta());
  if (!keys) throw InputError(fmt::format("{}: /meta names no tumbler (tumbler.shape)", name));
  if (!(keys->rpm > 0.0)) throw InputError(fmt::format("{}: /meta gives no rotation rate (tumbler.rpm)", name));
  if (!rd.has_array(kFieldVelocityPath) || !rd.has_table(kFieldGridTable))
    throw InputError(
        fmt::format("{}: no mean velocity field ({}): run the scene with [observe] field", name, kFieldVelocityPath));
  const VelocityField field = VelocityField::FromStored(
      rd.ReadArray(kFieldVelocityPath), rd.ReadArray(kFieldCountsPath), rd.ReadTable(kFieldGridTable), o.min_weight);
  RunTrajectory out;
  out.run = name;
  out.run_meta = rd.meta();
  const Tumbler tumbler(keys->tumbler);
  out.period = 60.0 / keys->rpm;
  out.half_width = tumbler.half_width();
  out.particle_diameter = keys->particle_diameter;
  out.level = kNaN;
  if (o.start) {
    out.start = *o.start;
    out.start_from = "given";
  } else {
    out.level = SurfaceLevel(rd, out.period, o.skip_rotations);
    out.start = Eigen::Vector3d(0.0, out.level - o.depth, o.z_over_W * out.half_width);
    out.start_from = fmt::format("under the axis at z/W = {:g}, {:g} mm below the mean free surface ({:.4g} m)",
                                 o.z_over_W, 1e3 * o.depth, out.level);
  }
  TrajectoryOptions to;
  to.dt = out.period / o.steps_per_rotation;
  to.max_time = o.rotations * out.period;
  to.tumbler = keys->tumbler;
  out.trajectory = MeanTrajectory(field, out.start, to);
  // Passes: x crosses 0 against the solid body's motion there (omega about +z: v_x = -omega y).
  const std::vector<Eigen::Vector3d>& x = out.trajectory.x;
  for (std::size_t i = 1; i < x.size(); ++i) {
    if ((x[i - 1].x() < 0.0) == (x[i].x() < 0.0)) continue;
    const double a = x[i - 1].x() / (x[i - 1].x() - x[i].x());
    const double y = x[i - 1].y() + a * (x[i].y() - x[i - 1].y());
    const double solid_vx = -y;  // sign of -omega y for omega > 0
    const double moved = x[i].x() - x[i - 1].x();
    if (moved * solid_vx >= 0.0) continue;  // with the fixed bed
    out.pass_t.push_back(out.trajectory.t[i - 1] + a * (out.trajectory.t[i] - out.trajectory.t[i - 1]));
    out.pass_z.push_back(x[i - 1].z() + a * (x[i].z() - x[i - 1].z()));
  }
  const std::size_t n = out.pass_z.size();
  out.drift_per_pass_d = n >= 2 && out.particle_diameter > 0.0 ? (out.pass_z.back() - out.pass_z.front()) /
                                                                     static_cast<double>(n - 1) / out.particle_diameter
                                                               : kNaN;
  return out;
}

void WriteTrajectoryStore(const std::filesystem::path& file, const RunTrajectory& t, const std::string& author) {
  ObservationTable table = t.trajectory.ToTable();
  table.name = "trajectory";
  table.attributes["start"] = fmt::format("{:.9g},{:.9g},{:.9g}", t.start.x(), t.start.y(), t.start.z());
  table.attributes["start_from"] = t.start_from;
  table.attributes["passes"] = std::to_string(t.pass_z.size());
  table.attributes["drift_per_pass_d"] = fmt::format("{:.17g}", t.drift_per_pass_d);
  ObservationTable passes;
  passes.name = "trajectory_passes";
  std::vector<double> zw;
  for (double z : t.pass_z) zw.push_back(z / t.half_width);
  passes.AddReal("t", "s", t.pass_t);
  passes.AddReal("z", "m", t.pass_z);
  passes.AddReal("z_over_W", "1", zw);
  passes.attributes["meaning"] = "crossings of x = 0 against the solid body's motion: passes through the flowing layer";
  FileMeta meta;
  meta.kind = FileKind::kSimulation;
  meta.source_name = "tumbler trajectory " + t.run + " (" + t.start_from + ")";
  meta.source = t.run_meta.source;  // the run's scene
  meta.effects = t.run_meta.effects;
  meta.extra = t.run_meta.extra;
  StoreWriterOptions so;
  so.author = author;
  StoreWriter w(file, so);
  w.WriteMeta(meta);
  w.WriteTable(table);
  w.WriteTable(passes);
  w.Commit();
}

}  // namespace tumbler::sim
