#include "tumbler/sim/velocity_field.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/species.h"

namespace tumbler::sim {
namespace {

bool Fail(std::string* why, const std::string& m) {
  if (why) *why = m;
  return false;
}

bool Finite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

bool VelocityFieldOptions::IsValid(std::string* why) const {
  if (!Finite(box_min) || !Finite(box_max)) return Fail(why, "box: expected finite corners (m)");
  for (int a = 0; a < 3; ++a)
    if (!(box_max[a] > box_min[a])) return Fail(why, "box: expected box_max > box_min on every axis (m)");
  if (!(bin > 0) || !std::isfinite(bin)) return Fail(why, fmt::format("bin: expected > 0 m, got {:g}", bin));
  if (min_count < 1) return Fail(why, fmt::format("min_count: expected >= 1, got {}", min_count));
  if (!(min_weight > 0 && min_weight <= 1))
    return Fail(why, fmt::format("min_weight: expected (0, 1], got {:g}", min_weight));
  double bins = 1;
  for (int a = 0; a < 3; ++a) bins *= std::ceil((box_max[a] - box_min[a]) / bin);
  if (bins > static_cast<double>(max_bins))
    return Fail(why, fmt::format("bin: {:g} m gives {:.3g} bins, more than max_bins = {}", bin, bins, max_bins));
  return true;
}

void BoxAround(const Tumbler& tumbler, double margin, Eigen::Vector3d* box_min, Eigen::Vector3d* box_max) {
  const double r = tumbler.max_radius() + margin, w = tumbler.half_width() + margin;
  *box_min = Eigen::Vector3d(-r, -r, -w);
  *box_max = Eigen::Vector3d(r, r, w);
}

const char* ToString(InterpolationStatus s) {
  switch (s) {
    case InterpolationStatus::kOk:
      return "ok";
    case InterpolationStatus::kOutsideGrid:
      return "outside grid";
    case InterpolationStatus::kUnsampled:
      return "unsampled";
  }
  return "?";
}

const char* ToString(TrajectoryStop s) {
  switch (s) {
    case TrajectoryStop::kMaxTime:
      return "max time";
    case TrajectoryStop::kLeftSampled:
      return "left sampled region";
    case TrajectoryStop::kLeftTumbler:
      return "left tumbler";
    case TrajectoryStop::kStalled:
      return "stalled";
    case TrajectoryStop::kStartOutside:
      return "start outside";
    case TrajectoryStop::kMaxPoints:
      return "max points";
  }
  return "?";
}

VelocityField::VelocityField(const VelocityFieldOptions& options) : options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("velocity field: " + why);
  const Eigen::Vector3d centre = 0.5 * (options.box_min + options.box_max);
  for (int a = 0; a < 3; ++a) {
    n_[a] = std::max(1, static_cast<int>(std::ceil((options.box_max[a] - options.box_min[a]) / options.bin - 1e-9)));
    origin_[a] = centre[a] - 0.5 * n_[a] * options.bin;
  }
  const std::size_t bins = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  sum_.assign(3 * bins, 0.0);
  count_.assign(bins, 0);
}

void VelocityField::Add(const FrameView& frame) {
  const std::size_t n = frame.position.size() / 3;
  if (n > 0 && frame.velocity.size() != 3 * n)
    throw InputError(fmt::format("velocity field: frame at step {} has no velocities", frame.step));
  const bool has_species = frame.species.size() == n;
  const double inv = 1.0 / options_.bin;
  for (std::size_t p = 0; p < n; ++p) {
    if (has_species && frame.species[p] == kSpeciesWall) continue;
    const double* x = &frame.position[3 * p];
    const double* v = &frame.velocity[3 * p];
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
      ++outside_;
      continue;
    }
    int idx[3];
    bool in = true;
    for (int a = 0; a < 3; ++a) {
      const double u = (x[a] - origin_[a]) * inv;
      if (!(u >= 0 && u < n_[a])) {
        in = false;
        break;
      }
      idx[a] = std::min(n_[a] - 1, static_cast<int>(u));
    }
    if (!in) {
      ++outside_;
      continue;
    }
    const std::int64_t b = Index(idx[0], idx[1], idx[2]);
    sum_[3 * b] += v[0];
    sum_[3 * b + 1] += v[1];
    sum_[3 * b + 2] += v[2];
    ++count_[b];
    ++samples_;
  }
  ++frames_;
}

Eigen::Vector3d VelocityField::BinCenter(int i, int j, int k) const {
  return origin_ + options_.bin * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
}

std::int64_t VelocityField::Count(int i, int j, int k) const { return count_[Index(i, j, k)]; }

Eigen::Vector3d VelocityField::MeanAt(int i, int j, int k) const {
  const std::int64_t b = Index(i, j, k);
  if (count_[b] == 0) return Eigen::Vector3d::Zero();
  return Eigen::Vector3d(sum_[3 * b], sum_[3 * b + 1], sum_[3 * b + 2]) / static_cast<double>(count_[b]);
}

Array VelocityField::Mean() const {
  Array a;
  a.shape = {static_cast<std::size_t>(n_[0]), static_cast<std::size_t>(n_[1]), static_cast<std::size_t>(n_[2]), 3};
  a.unit = "m s-1";
  a.type = ColumnType::kFloat64;
  a.real.resize(sum_.size());
  for (std::size_t b = 0; b < count_.size(); ++b)
    for (int c = 0; c < 3; ++c) a.real[3 * b + c] = count_[b] ? sum_[3 * b + c] / count_[b] : 0.0;
  return a;
}

Array VelocityField::Counts() const {
  Array a;
  a.shape = {static_cast<std::size_t>(n_[0]), static_cast<std::size_t>(n_[1]), static_cast<std::size_t>(n_[2])};
  a.unit = "1";
  a.type = ColumnType::kInt64;
  a.integer = count_;
  return a;
}

ObservationTable VelocityField::GridTable() const {
  ObservationTable t;
  t.name = kFieldGridTable;
  t.AddReal("origin_x", "m", {origin_[0]});
  t.AddReal("origin_y", "m", {origin_[1]});
  t.AddReal("origin_z", "m", {origin_[2]});
  t.AddReal("bin", "m", {options_.bin});
  t.AddInteger("nx", "1", {n_[0]});
  t.AddInteger("ny", "1", {n_[1]});
  t.AddInteger("nz", "1", {n_[2]});
  t.AddInteger("frames", "1", {frames_});
  t.AddInteger("samples", "1", {samples_});
  t.AddInteger("min_count", "1", {options_.min_count});
  t.attributes["velocity"] = kFieldVelocityPath;
  t.attributes["counts"] = kFieldCountsPath;
  return t;
}

VelocityField VelocityField::FromStored(const Array& mean, const Array& counts, const ObservationTable& grid,
                                        double min_weight) {
  const std::string what = std::string("velocity field: /observations/") + kFieldGridTable;
  if (grid.rows() != 1) throw InputError(what + ": expected one row");
  const double bin = grid.Real("bin")[0];
  const int n[3] = {static_cast<int>(grid.Integer("nx")[0]), static_cast<int>(grid.Integer("ny")[0]),
                    static_cast<int>(grid.Integer("nz")[0])};
  const Eigen::Vector3d origin(grid.Real("origin_x")[0], grid.Real("origin_y")[0], grid.Real("origin_z")[0]);
  if (!(bin > 0) || n[0] < 1 || n[1] < 1 || n[2] < 1) throw InputError(what + ": bin or grid size not positive");
  VelocityFieldOptions o;
  o.bin = bin;
  o.box_min = origin;
  o.box_max = origin + bin * Eigen::Vector3d(n[0], n[1], n[2]);
  o.min_count = static_cast<int>(grid.Integer("min_count")[0]);
  o.min_weight = min_weight;
  VelocityField f(o);
  if (f.n_[0] != n[0] || f.n_[1] != n[1] || f.n_[2] != n[2]) throw InputError(what + ": grid size mismatch");
  const std::vector<std::size_t> s4 = {std::size_t(n[0]), std::size_t(n[1]), std::size_t(n[2]), 3};
  const std::vector<std::size_t> s3 = {std::size_t(n[0]), std::size_t(n[1]), std::size_t(n[2])};
  if (mean.shape != s4 || mean.type != ColumnType::kFloat64 || mean.real.size() != f.sum_.size())
    throw InputError(
        fmt::format("velocity field: {}: expected float64 ({} x {} x {} x 3)", kFieldVelocityPath, n[0], n[1], n[2]));
  if (counts.shape != s3 || counts.type != ColumnType::kInt64 || counts.integer.size() != f.count_.size())
    throw InputError(
        fmt::format("velocity field: {}: expected int64 ({} x {} x {})", kFieldCountsPath, n[0], n[1], n[2]));
  f.count_ = counts.integer;
  for (std::size_t b = 0; b < f.count_.size(); ++b)
    for (int c = 0; c < 3; ++c) f.sum_[3 * b + c] = mean.real[3 * b + c] * static_cast<double>(f.count_[b]);
  f.frames_ = grid.Integer("frames")[0];
  f.samples_ = grid.Integer("samples")[0];
  return f;
}

InterpolationStatus VelocityField::Interpolate(const Eigen::Vector3d& p, Eigen::Vector3d* v) const {
  int i0[3];
  double fr[3];
  for (int a = 0; a < 3; ++a) {
    const double u = (p[a] - origin_[a]) / options_.bin;
    if (!(u >= 0 && u <= n_[a])) return InterpolationStatus::kOutsideGrid;
    const double c = u - 0.5;  // bin centres at integers
    const double fl = std::floor(c);
    i0[a] = static_cast<int>(fl);
    fr[a] = c - fl;
  }
  double wsum = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  for (int c = 0; c < 8; ++c) {
    int idx[3];
    double w = 1;
    bool ok = true;
    for (int a = 0; a < 3; ++a) {
      const int hi = (c >> a) & 1;
      idx[a] = i0[a] + hi;
      w *= hi ? fr[a] : 1 - fr[a];
      if (idx[a] < 0 || idx[a] >= n_[a]) ok = false;
    }
    if (w == 0 || !ok) continue;
    const std::int64_t b = Index(idx[0], idx[1], idx[2]);
    if (count_[b] < options_.min_count) continue;
    const double inv = 1.0 / static_cast<double>(count_[b]);
    acc += w * inv * Eigen::Vector3d(sum_[3 * b], sum_[3 * b + 1], sum_[3 * b + 2]);
    wsum += w;
  }
  if (!(wsum >= options_.min_weight - 1e-12) || wsum <= 0) return InterpolationStatus::kUnsampled;
  *v = acc / wsum;
  return InterpolationStatus::kOk;
}

bool TrajectoryOptions::IsValid(std::string* why) const {
  if (!(dt > 0) || !std::isfinite(dt)) return Fail(why, fmt::format("dt: expected > 0 s, got {:g}", dt));
  if (!(max_time > 0) || !std::isfinite(max_time))
    return Fail(why, fmt::format("max_time: expected > 0 s, got {:g}", max_time));
  if (tumbler && !tumbler->IsValid(why)) return false;
  if (!(wall_margin >= 0) || !std::isfinite(wall_margin))
    return Fail(why, fmt::format("wall_margin: expected >= 0 m, got {:g}", wall_margin));
  if (!(min_speed >= 0) || !std::isfinite(min_speed))
    return Fail(why, fmt::format("min_speed: expected >= 0 m/s, got {:g}", min_speed));
  if (boundary_refinements < 0 || boundary_refinements > 40)
    return Fail(why, fmt::format("boundary_refinements: expected 0..40, got {}", boundary_refinements));
  if (max_points < 1) return Fail(why, "max_points: expected >= 1");
  return true;
}

ObservationTable Trajectory::ToTable() const {
  ObservationTable tab;
  tab.name = kTrajectoryTable;
  std::vector<double> xs(x.size()), ys(x.size()), zs(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    xs[i] = x[i].x();
    ys[i] = x[i].y();
    zs[i] = x[i].z();
  }
  tab.AddReal("t", "s", t);
  tab.AddReal("x", "m", xs);
  tab.AddReal("y", "m", ys);
  tab.AddReal("z", "m", zs);
  tab.attributes["stop"] = ToString(stop);
  tab.attributes["integrator"] = "midpoint RK2";
  return tab;
}

namespace {

// The midpoint (RK2) steps of a mean trajectory through the field, kept a wall margin inside the
// tumbler (when one is given).
enum class StepResult { kOk, kField, kWall };
class MidpointStepper {
 public:
  MidpointStepper(const VelocityField& field, const TrajectoryOptions& options)
      : field_(field), margin_(options.wall_margin) {
    if (options.tumbler) tumbler_.emplace(*options.tumbler);
  }
  bool Inside(const Eigen::Vector3d& p) const {
    if (!tumbler_) return true;
    if (std::abs(p.z()) > tumbler_->half_width() - margin_) return false;
    return std::hypot(p.x(), p.y()) <= tumbler_->Radius(p.z()) - margin_;
  }
  // One step of size h from x (with k1 = v(x)); on success *xn and *kn = v(xn), else why not
  // (the field's status in *fail).
  StepResult Step(const Eigen::Vector3d& x, const Eigen::Vector3d& k1, double h, Eigen::Vector3d* xn,
                  Eigen::Vector3d* kn, InterpolationStatus* fail) const {
    const Eigen::Vector3d xm = x + 0.5 * h * k1;
    if (!Inside(xm)) return StepResult::kWall;
    Eigen::Vector3d k2;
    InterpolationStatus s = field_.Interpolate(xm, &k2);
    if (s != InterpolationStatus::kOk) {
      *fail = s;
      return StepResult::kField;
    }
    *xn = x + h * k2;
    if (!Inside(*xn)) return StepResult::kWall;
    s = field_.Interpolate(*xn, kn);
    if (s != InterpolationStatus::kOk) {
      *fail = s;
      return StepResult::kField;
    }
    return StepResult::kOk;
  }

 private:
  const VelocityField& field_;
  const double margin_;
  std::optional<Tumbler> tumbler_;
};

}  // namespace

Trajectory MeanTrajectory(const VelocityField& field, const Eigen::Vector3d& start, const TrajectoryOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("mean trajectory: " + why);
  if (!Finite(start)) throw InputError("mean trajectory: start: expected a finite point (m)");
  const MidpointStepper stepper(field, options);
  auto inside = [&](const Eigen::Vector3d& p) { return stepper.Inside(p); };

  Trajectory tr;
  Eigen::Vector3d k1;
  if (!inside(start)) {
    tr.stop = TrajectoryStop::kStartOutside;
    tr.message = "mean trajectory: the start point is outside the tumbler";
    return tr;
  }
  tr.last_status = field.Interpolate(start, &k1);
  if (tr.last_status != InterpolationStatus::kOk) {
    tr.stop = TrajectoryStop::kStartOutside;
    tr.message = std::string("mean trajectory: the start point is ") + ToString(tr.last_status);
    return tr;
  }
  Eigen::Vector3d x = start;
  double t = 0;
  tr.t.push_back(t);
  tr.x.push_back(x);

  InterpolationStatus fail_status = InterpolationStatus::kOk;
  auto step = [&](double h, Eigen::Vector3d* xn, Eigen::Vector3d* kn) {
    return stepper.Step(x, k1, h, xn, kn, &fail_status);
  };

  const double eps_t = 1e-12 * options.max_time;
  double h_scale = 1.0;  // current fraction of dt (halved near a boundary)
  int halvings = 0;      // halvings since the step was last back at dt
  int good = 0;          // successful steps at the current (reduced) scale
  while (true) {
    if (t >= options.max_time - eps_t) {
      tr.stop = TrajectoryStop::kMaxTime;
      break;
    }
    if (tr.x.size() >= options.max_points) {
      tr.stop = TrajectoryStop::kMaxPoints;
      break;
    }
    if (options.min_speed > 0 && k1.norm() < options.min_speed) {
      tr.stop = TrajectoryStop::kStalled;
      break;
    }
    const double h = std::min(options.dt * h_scale, options.max_time - t);
    Eigen::Vector3d xn, kn;
    const StepResult r = step(h, &xn, &kn);
    if (r == StepResult::kOk) {
      x = xn;
      k1 = kn;
      t += h;
      tr.t.push_back(t);
      tr.x.push_back(x);
      ++tr.steps;
      // Grazed a boundary and moved on: grow the step back after two good steps.
      if (h_scale < 1 && ++good >= 2) {
        h_scale = std::min(1.0, 2 * h_scale);
        good = 0;
        if (h_scale == 1.0) halvings = 0;
      }
      continue;
    }
    if (halvings < options.boundary_refinements) {
      ++halvings;
      h_scale *= 0.5;
      good = 0;
      continue;
    }
    if (r == StepResult::kWall) {
      tr.stop = TrajectoryStop::kLeftTumbler;
    } else {
      tr.stop = TrajectoryStop::kLeftSampled;
      tr.last_status = fail_status;
    }
    break;
  }
  const Eigen::Vector3d& e = tr.x.back();
  tr.message = fmt::format("mean trajectory: {} after {:.4g} s, {} steps, at ({:.4g}, {:.4g}, {:.4g}) m",
                           ToString(tr.stop), t, tr.steps, e.x(), e.y(), e.z());
  return tr;
}

}  // namespace tumbler::sim
