#include "tumbler/sim/checkpoint.h"

#include <cmath>
#include <type_traits>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/step.h"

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

void WriteCheckpoint(const std::filesystem::path& path, const std::string& scene_text,
                     const State& state_in, const RunBookkeeping& book) {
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
  ForEachCheckpointArray(state, [&](const char* name, auto& v) {
    w.WriteArray(std::string(kGroup) + name, ToArray(v));
  });
  const Warnings& wn = state.warnings;
  w.WriteArray(std::string(kGroup) + "scalars_int",
               IntArray({state.n, state.n_moving, state.step, state.rebuilds, state.forces_valid ? 1 : 0,
                         wn.nonfinite, wn.overlap, wn.outside, book.threads, book.rotation_start_step,
                         book.settle_steps, book.settle_converged ? 1 : 0, book.band_count,
                         book.snapshots, book.checkpoints, book.initial_beads, book.fill_settles}));
  w.WriteArray(std::string(kGroup) + "scalars_real",
               RealArray({state.time, state.wall_angle, wn.max_overlap_fraction, book.rotation_start_time,
                          book.settle_time, book.settle_kinetic, book.settle_threshold,
                          book.settled_level, book.predicted_level, book.achieved_fill, book.bead_tops_level,
                          book.bed_packing}));
  w.WriteArray(std::string(kGroup) + "species", ToArray(book.species));
  w.Commit();
}

void ReadCheckpoint(const std::filesystem::path& path, const std::string& scene_text,
                    const Model& model, State* state, RunBookkeeping* book) {
  StoreReader r(path);
  if (r.meta().source != scene_text)
    throw InputError(fmt::format("{}: checkpoint of another scene (the scene text differs); remove "
                                 "it or run without --resume", path.string()));
  auto need = [&](const std::string& name) {
    const std::string p = std::string(kGroup) + name;
    if (!r.has_array(p)) throw InputError(fmt::format("{}: {}: missing (damaged checkpoint)", path.string(), p));
    return r.ReadArray(p);
  };
  const Array si = need("scalars_int"), sr = need("scalars_real");
  if (si.type != ColumnType::kInt64 || si.integer.size() != kScalarsInt || sr.type != ColumnType::kFloat64 ||
      sr.real.size() != kScalarsReal)
    throw InputError(fmt::format("{}: /checkpoint scalars: unexpected layout (damaged checkpoint)", path.string()));
  State s;
  const auto& I = si.integer;
  const auto& R = sr.real;
  s.n = static_cast<int>(I[0]);
  s.n_moving = static_cast<int>(I[1]);
  s.step = I[2];
  s.rebuilds = I[3];
  s.forces_valid = I[4] != 0;
  s.warnings.nonfinite = I[5];
  s.warnings.overlap = I[6];
  s.warnings.outside = I[7];
  book->threads = static_cast<int>(I[8]);
  book->rotation_start_step = I[9];
  book->settle_steps = I[10];
  book->settle_converged = I[11] != 0;
  book->band_count = static_cast<int>(I[12]);
  book->snapshots = I[13];
  book->checkpoints = I[14];
  book->initial_beads = I[15];
  book->fill_settles = I[16];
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
  if (s.n != model.n)
    throw InputError(fmt::format("{}: checkpoint holds {} particles, the scene builds {}", path.string(), s.n, model.n));
  ForEachCheckpointArray(s, [&](const char* name, auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    const Array a = need(name);
    if constexpr (std::is_same_v<T, double>) {
      if (a.type != ColumnType::kFloat64)
        throw InputError(fmt::format("{}: /checkpoint/{}: expected float64", path.string(), name));
      v = a.real;
    } else {
      if (a.type != ColumnType::kInt64)
        throw InputError(fmt::format("{}: /checkpoint/{}: expected int64", path.string(), name));
      v.assign(a.integer.begin(), a.integer.end());
    }
  });
  const Array sp = need("species");
  book->species.assign(sp.integer.begin(), sp.integer.end());
  if (book->species.size() != static_cast<std::size_t>(model.n))
    throw InputError(fmt::format("{}: /checkpoint/species: expected {} entries", path.string(), model.n));
  RestoreDerived(model, s);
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
