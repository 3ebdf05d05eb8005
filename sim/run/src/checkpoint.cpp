#include "tumbler/sim/checkpoint.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/step.h"
#include "tumbler/sim/walls.h"

namespace tumbler::sim {
namespace {

constexpr const char* kGroup = "/checkpoint/";
constexpr std::size_t kScalarsInt = 17, kScalarsReal = 12;  // the scalars' layout (Write/Read below)

Array RealArray(const std::vector<double>& v) {
  Array a;
  a.shape = {v.size()};
  a.unit = "1";
  a.type = ColumnType::kFloat64;
  a.real = v;
  return a;
}
Array IntArray(const std::vector<std::int64_t>& v) {
  Array a;
  a.shape = {v.size()};
  a.unit = "1";
  a.type = ColumnType::kInt64;
  a.integer = v;
  return a;
}
template <class T>
Array ToArray(const std::vector<T>& v) {
  if constexpr (std::is_same_v<T, double>) {
    return RealArray(v);
  } else {
    return IntArray(std::vector<std::int64_t>(v.begin(), v.end()));
  }
}

}  // namespace

std::filesystem::path CheckpointPath(const std::filesystem::path& run) {
  std::filesystem::path p = run;
  p += ".checkpoint";
  return p;
}

void WriteCheckpoint(const std::filesystem::path& path, const std::string& scene_text, const State& state_in,
                     const RunBookkeeping& book) {
  StoreWriterOptions opt;
  opt.write_xdmf = false;
  opt.deflate_level = 1;
  StoreWriter w(path, opt);
  FileMeta meta;
  meta.kind = FileKind::kSimulation;
  meta.source = scene_text;
  meta.source_name = "checkpoint";
  w.WriteMeta(meta);
  State& state = const_cast<State&>(state_in);  // ForEachCheckpointArray takes State&; read only
  ForEachCheckpointArray(state,
                         [&](const char* name, auto& v) { w.WriteArray(std::string(kGroup) + name, ToArray(v)); });
  const Warnings& wn = state.warnings;
  w.WriteArray(std::string(kGroup) + "scalars_int",
               IntArray({state.n, state.n_moving, state.step, state.rebuilds, state.forces_valid ? 1 : 0, wn.nonfinite,
                         wn.overlap, wn.outside, book.threads, book.rotation_start_step, book.settle_steps,
                         book.settle_converged ? 1 : 0, book.band_count, book.snapshots, book.checkpoints,
                         book.initial_beads, book.fill_settles}));
  w.WriteArray(std::string(kGroup) + "scalars_real",
               RealArray({state.time, state.wall_angle, wn.max_overlap_fraction, book.rotation_start_time,
                          book.settle_time, book.settle_kinetic, book.settle_threshold, book.settled_level,
                          book.predicted_level, book.achieved_fill, book.bead_tops_level, book.bed_packing}));
  w.WriteArray(std::string(kGroup) + "species", ToArray(book.species));
  w.Commit();
}

namespace {

// Every value read from a checkpoint is checked before it is used or sized for: a damaged or
// edited file ends in one line naming the file and the array, never in a crash or a huge
// allocation. Bounds that no real packing reaches: a sphere has fewer than kMaxPartners
// list partners (about 50 in a dense monodisperse bed at the largest skin).
constexpr std::size_t kMaxPartnersPerParticle = 256;

class CheckpointCheck {
 public:
  CheckpointCheck(const std::filesystem::path& path, const StoreReader& r) : path_(path), r_(r) {}

  [[noreturn]] void Fail(const std::string& where, const std::string& what) const {
    throw InputError(fmt::format("{}: /checkpoint/{}: {} (damaged checkpoint; remove it or run without --resume)",
                                 path_.string(), where, what));
  }

  // The array `name`, after checking that it is a 1-D dataset of at most `max` values (and of
  // exactly `exact` values unless exact < 0) of the expected type.
  Array Read(const std::string& name, std::size_t max, long long exact, ColumnType type) const {
    const std::string p = std::string(kGroup) + name;
    if (!r_.has_array(p)) Fail(name, "missing");
    const std::vector<std::size_t> shape = r_.ArrayShape(p);
    if (shape.size() != 1) Fail(name, fmt::format("expected a 1-D array, got {} dimensions", shape.size()));
    if (shape[0] > max) Fail(name, fmt::format("{} values, more than the {} this scene can have", shape[0], max));
    if (exact >= 0 && shape[0] != static_cast<std::size_t>(exact))
      Fail(name, fmt::format("expected {} values, got {}", exact, shape[0]));
    Array a = r_.ReadArray(p);
    if (a.type != type) Fail(name, type == ColumnType::kInt64 ? "expected int64" : "expected float64");
    return a;
  }

  void Finite(const std::string& name, const std::vector<double>& v) const {
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k])) Fail(name, fmt::format("value {} is {} (expected a finite number)", k, v[k]));
  }

  // int64 values in [lo, hi], as int32.
  std::vector<std::int32_t> Ints(const std::string& name, const std::vector<std::int64_t>& v, std::int64_t lo,
                                 std::int64_t hi) const {
    std::vector<std::int32_t> out(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (v[k] < lo || v[k] > hi) Fail(name, fmt::format("value {} = {} is outside [{}, {}]", k, v[k], lo, hi));
      out[k] = static_cast<std::int32_t>(v[k]);
    }
    return out;
  }

 private:
  const std::filesystem::path& path_;
  const StoreReader& r_;
};

// The checkpoint's scalars (the counters, times and the run's bookkeeping), each checked against
// its range.
void ReadScalars(const std::filesystem::path& path, const CheckpointCheck& check, const Model& model, State* state,
                 RunBookkeeping* book) {
  State& s = *state;
  const Array si = check.Read("scalars_int", kScalarsInt, kScalarsInt, ColumnType::kInt64);
  const Array sr = check.Read("scalars_real", kScalarsReal, kScalarsReal, ColumnType::kFloat64);
  const auto& I = si.integer;
  const auto& R = sr.real;
  auto in_range = [&](int k, std::int64_t lo, std::int64_t hi) {
    if (I[k] < lo || I[k] > hi)
      check.Fail("scalars_int", fmt::format("entry {} = {} is outside [{}, {}]", k, I[k], lo, hi));
    return I[k];
  };
  if (I[0] != model.n)
    throw InputError(
        fmt::format("{}: checkpoint holds {} particles, the scene builds {}", path.string(), I[0], model.n));
  int n_moving_model = 0;
  for (int i = 0; i < model.n; ++i) n_moving_model += model.fixed[i] ? 0 : 1;
  s.n = model.n;
  s.n_moving = static_cast<int>(in_range(1, n_moving_model, n_moving_model));
  s.step = in_range(2, 0, std::numeric_limits<std::int64_t>::max());
  s.rebuilds = in_range(3, 0, 2 * s.step + 2);
  s.forces_valid = in_range(4, 0, 1) != 0;
  s.warnings.nonfinite = in_range(5, 0, std::numeric_limits<std::int64_t>::max());
  s.warnings.overlap = in_range(6, 0, std::numeric_limits<std::int64_t>::max());
  s.warnings.outside = in_range(7, 0, std::numeric_limits<std::int64_t>::max());
  book->threads = static_cast<int>(in_range(8, 1, 1 << 16));
  book->rotation_start_step = in_range(9, 0, s.step);
  book->settle_steps = in_range(10, 0, s.step);
  book->settle_converged = in_range(11, 0, 1) != 0;
  book->band_count = static_cast<int>(in_range(12, 0, model.n));
  book->snapshots = in_range(13, 0, s.step + 1);
  book->checkpoints = in_range(14, 0, s.step + 1);
  book->initial_beads = in_range(15, 0, std::numeric_limits<std::int32_t>::max());
  book->fill_settles = in_range(16, 0, 1 << 16);
  // settled_level, predicted_level, achieved_fill, bead_tops_level, bed_packing (R[7] to R[11]) are NaN in a scene that
  // does not settle.
  for (int k = 0; k < 7; ++k)
    if (!std::isfinite(R[k]))
      check.Fail("scalars_real", fmt::format("entry {} is {} (expected a finite number)", k, R[k]));
  s.time = R[0];
  s.wall_angle = R[1];
  s.warnings.max_overlap_fraction = R[2];
  book->rotation_start_time = R[3];
  book->settle_time = R[4];
  book->settle_kinetic = R[5];
  book->settle_threshold = R[6];
  book->settled_level = R[7];
  book->predicted_level = R[8];
  book->achieved_fill = R[9];
  book->bead_tops_level = R[10];
  book->bed_packing = R[11];
}

// The checkpoint's arrays (the 13 of ForEachCheckpointArray and the species), each checked for
// its length, finiteness and range, and the neighbour lists for their order.
void ReadArrays(const CheckpointCheck& check, const Model& model, State* state, RunBookkeeping* book) {
  State& s = *state;
  const std::size_t n = static_cast<std::size_t>(model.n);
  const bool history = model.HasFriction();
  WallPrimitive prims[kMaxPrimitives];
  const int n_prims = BuildPrimitives(model, prims);
  const std::size_t max_pairs =
      std::min<std::size_t>(kMaxPartnersPerParticle * n, std::numeric_limits<std::int32_t>::max());
  const std::size_t max_wall = static_cast<std::size_t>(n_prims) * n;
  auto reals = [&](const char* name, long long exact, std::size_t max, std::vector<double>* out) {
    *out = check.Read(name, max, exact, ColumnType::kFloat64).real;
    check.Finite(name, *out);
  };
  const long long n3 = 3 * static_cast<long long>(n);
  reals("x", n3, 3 * n, &s.x);
  reals("v", n3, 3 * n, &s.v);
  reals("omega", n3, 3 * n, &s.omega);
  reals("force", n3, 3 * n, &s.force);
  reals("torque", n3, 3 * n, &s.torque);
  reals("x_at_build", n3, 3 * n, &s.x_at_build);
  s.id = check.Ints("id", check.Read("id", n, model.n, ColumnType::kInt64).integer, 0, model.n - 1);
  s.pairs.start = check.Ints("pairs_start", check.Read("pairs_start", n + 1, model.n + 1, ColumnType::kInt64).integer,
                             0, static_cast<std::int64_t>(max_pairs));
  const std::size_t n_pairs = static_cast<std::size_t>(s.pairs.start[n]);
  s.pairs.partner =
      check.Ints("pairs_partner",
                 check.Read("pairs_partner", max_pairs, static_cast<long long>(n_pairs), ColumnType::kInt64).integer, 0,
                 model.n - 1);
  reals("pairs_zeta", history ? 3 * static_cast<long long>(n_pairs) : 0, 3 * max_pairs, &s.pairs.zeta);
  if (s.pairs.start[0] != 0) check.Fail("pairs_start", "expected 0 first");
  for (std::size_t i = 0; i < n; ++i) {
    if (s.pairs.start[i + 1] < s.pairs.start[i])
      check.Fail("pairs_start",
                 fmt::format("entry {} decreases ({} after {})", i + 1, s.pairs.start[i + 1], s.pairs.start[i]));
    for (std::int32_t k = s.pairs.start[i]; k < s.pairs.start[i + 1]; ++k) {
      const std::int32_t j = s.pairs.partner[k];
      if (j <= static_cast<std::int32_t>(i) || (k > s.pairs.start[i] && j <= s.pairs.partner[k - 1]))
        check.Fail("pairs_partner", fmt::format("entry {} = {}: expected ascending partners above slot {}", k, j, i));
    }
  }
  const std::vector<std::int64_t> wall_slot = check.Read("wall_slot", max_wall, -1, ColumnType::kInt64).integer;
  s.wall_contacts.slot = check.Ints("wall_slot", wall_slot, 0, model.n - 1);
  s.wall_contacts.primitive = check.Ints(
      "wall_primitive",
      check.Read("wall_primitive", max_wall, static_cast<long long>(wall_slot.size()), ColumnType::kInt64).integer, 0,
      n_prims - 1);
  reals("wall_zeta", history ? 3 * static_cast<long long>(wall_slot.size()) : 0, 3 * max_wall, &s.wall_contacts.zeta);
  for (std::size_t k = 1; k < s.wall_contacts.slot.size(); ++k)
    if (s.wall_contacts.slot[k] < s.wall_contacts.slot[k - 1])
      check.Fail("wall_slot", fmt::format("entry {} = {}: expected ascending slots", k, s.wall_contacts.slot[k]));
  book->species = check.Ints("species", check.Read("species", n, model.n, ColumnType::kInt64).integer, -1, 1000);
}

}  // namespace

void ReadCheckpoint(const std::filesystem::path& path, const std::string& scene_text, const Model& model, State* state,
                    RunBookkeeping* book) {
  StoreReader r(path);
  if (r.meta().source != scene_text)
    throw InputError(
        fmt::format("{}: checkpoint of another scene (the scene text differs); remove "
                    "it or run without --resume",
                    path.string()));
  const CheckpointCheck check(path, r);
  State s;
  int listed = 0;  // this reader checks the 13 arrays ForEachCheckpointArray names
  ForEachCheckpointArray(s, [&](const char*, auto&) { ++listed; });
  if (listed != 13) throw std::logic_error("ReadCheckpoint: ForEachCheckpointArray names arrays it does not check");
  ReadScalars(path, check, model, &s, book);
  ReadArrays(check, model, &s, book);
  RestoreDerived(model, s);  // the id permutation
  *state = std::move(s);
}

int CheckpointMovingParticles(const std::filesystem::path& path) {
  StoreReader r(path);
  const std::string p = std::string(kGroup) + "scalars_int";
  if (!r.has_array(p)) throw InputError(fmt::format("{}: {}: missing (damaged checkpoint)", path.string(), p));
  const Array si = r.ReadArray(p);
  if (si.type != ColumnType::kInt64 || si.integer.size() != kScalarsInt || si.integer[1] < 0 ||
      si.integer[1] > si.integer[0])
    throw InputError(fmt::format("{}: /checkpoint scalars: unexpected layout (damaged checkpoint)", path.string()));
  return static_cast<int>(si.integer[1]);
}

}  // namespace tumbler::sim
