// `tumbler observe RUN.h5`: observers over a stored run (observer.h, ObserveFile).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <system_error>

#include <fmt/format.h>

#include "tumbler/core/cleanup.h"
#include "tumbler/core/error.h"
#include "tumbler/core/species.h"
#include "tumbler/sim/observer.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

// The tracers' particle ids: /meta tracer_ids ("12,40,77"; `tumbler sim` writes it), else
// /meta tracer_id (files before several tracers), else the first frame's species-2 beads.
std::vector<int> TracersFromRun(const StoreReader& reader, const std::string& file) {
  const auto& extra = reader.meta().extra;
  if (auto it = extra.find("tracer_ids"); it != extra.end() && !it->second.ToText().empty()) {
    std::vector<int> ids;
    const std::string text = it->second.ToText();
    for (std::size_t a = 0; a <= text.size();) {
      const std::size_t b = std::min(text.find(',', a), text.size());
      const MetaValue item(text.substr(a, b - a));
      const std::optional<std::int64_t> v = item.Integer();
      if (!v || *v < 0 || *v > std::numeric_limits<int>::max())
        throw InputError(
            fmt::format("{}: /meta tracer_ids: expected particle ids separated by commas, got '{}'", file, text));
      ids.push_back(static_cast<int>(*v));
      a = b + 1;
    }
    return ids;
  }
  if (auto it = extra.find("tracer_id"); it != extra.end()) {
    if (const std::optional<std::int64_t> v = it->second.Integer()) {
      if (*v >= 0) return {static_cast<int>(*v)};
      return {};
    }
  }
  std::vector<int> ids;
  const Frame f = reader.ReadFrame(0);
  for (std::size_t i = 0; i < f.species.size(); ++i)
    if (f.species[i] == kSpeciesTracer) ids.push_back(static_cast<int>(i));
  return ids;
}

double DtFromRun(const StoreReader& reader) {
  auto it = reader.meta().extra.find("dt");
  if (it == reader.meta().extra.end()) return 0.0;
  const std::optional<double> v = it->second.Number();
  return v && *v > 0 ? *v : 0.0;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }

// "" when the two tables hold the same columns and values; else what differs first.
std::string TableDifference(const ObservationTable& stored, const ObservationTable& now) {
  if (stored.rows() != now.rows())
    return fmt::format("{} rows stored, {} from the snapshots", stored.rows(), now.rows());
  for (const Column& c : now.columns) {
    const Column* s = stored.Find(c.name);
    if (s == nullptr) return fmt::format("column {} is not in the stored table", c.name);
    const bool real = c.type == ColumnType::kFloat64;
    if (real != (s->type == ColumnType::kFloat64)) return fmt::format("column {} has another type", c.name);
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (real ? !SameBits(c.real[i], s->real[i]) : c.integer[i] != s->integer[i])
        return fmt::format("column {} differs from row {} on", c.name, i);
    }
  }
  return "";
}

// What /meta says about how a run's observer made its tables ("" when it says nothing).
std::string HowObserved(const FileMeta& meta, const std::string& observer) {
  const std::string key = "observer." + observer;
  const auto from = meta.extra.find(key + ".from"), frames = meta.extra.find(key + ".frames"),
             unstored = meta.extra.find(key + ".frames_not_stored");
  if (from == meta.extra.end() || frames == meta.extra.end()) return "";
  std::string s =
      fmt::format("computed {} from {} frames",
                  from->second.ToText() == "inline" ? "during the run" : "from the snapshots", frames->second.ToText());
  if (unstored != meta.extra.end() && unstored->second.Integer().value_or(0) > 0)
    s += fmt::format(", {} of which are not stored", unstored->second.ToText());
  return s;
}

}  // namespace

bool ObserveFileOptions::IsValid(std::string* why) const {
  if (input.empty()) {
    if (why) *why = "RUN.h5: an input run file is required";
    return false;
  }
  if (tracer_id < -2) {
    if (why) *why = fmt::format("--tracer-id: expected a particle id >= 0 (or -1: none), got {}", tracer_id);
    return false;
  }
  return true;
}

namespace {

// The tumbler keys: the options', or the file's /meta.
TumblerKeys KeysOf(const StoreReader& reader, const ObserveFileOptions& o, const std::string& file) {
  std::optional<TumblerKeys> keys = o.keys;
  if (!keys) {
    try {
      keys = ReadTumblerKeys(reader.meta());
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}", file, e.what()));
    }
  }
  if (!keys)
    throw InputError(
        fmt::format("{}: /meta tumbler.shape: no tumbler keys (give --shape, --diameter, --fill, --rpm "
                    "and --particle-diameter)",
                    file));
  return *keys;
}

// What to observe: the options' request, or the [observe] of the scene stored in /meta.
ObserverRequest RequestOf(const StoreReader& reader, const ObserveFileOptions& o, const ObserverContext& ctx,
                          const std::string& file) {
  ObserverRequest request;
  if (o.request) {
    request = *o.request;
  } else {
    if (reader.meta().source.empty())
      throw InputError(
          fmt::format("{}: /meta source: no scene stored, so no [observe]: say what to observe "
                      "(--passes, --residence, --repose, ...)",
                      file));
    Scene scene;
    try {
      scene = ParseScene(reader.meta().source, reader.meta().source_name.empty() ? "scene" : reader.meta().source_name);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: /meta source: {}", file, e.what()));
    }
    request = ObserverRequest::FromScene(scene.observe, ctx);
    if (!request.any())
      throw InputError(
          fmt::format("{}: /meta source: the scene has no [observe]: say what to observe "
                      "(--passes, --residence, --repose, ...)",
                      file));
  }
  if (!request.any()) throw InputError(fmt::format("{}: nothing to observe", file));

  return request;
}

// A stored table the snapshots do not give again (an observer that ran inline on frames that
// were not stored, or with other options) is worth a warning: it is about to be replaced.
void WarnIrreproducibleTables(const StoreReader& reader, const ObserveRunSummary& rs, const ObserveFileOptions& o,
                              ObserveFileSummary& sum) {
  for (std::size_t j = 0; j < rs.outputs.size(); ++j) {
    for (const ObservationTable& t : rs.outputs[j].tables) {
      if (!reader.has_table(t.name)) continue;
      const std::string diff = TableDifference(reader.ReadTable(t.name), t);
      if (diff.empty()) continue;
      const std::string how = HowObserved(reader.meta(), j < rs.names.size() ? rs.names[j] : "");
      sum.warnings.push_back(
          fmt::format("{}: the stored table cannot be reproduced from the {} stored snapshots ({}){}; {}", t.name,
                      sum.frames, diff, how.empty() ? "" : "; it was " + how,
                      o.output.empty() ? "replaced by the recomputed one" : "the output gets the recomputed one"));
    }
  }
}

// The input's /meta with the keys, the observers and how they saw the run.
FileMeta ObservedMeta(const StoreReader& reader, const TumblerKeys& keys, const ObserveRunSummary& rs,
                      const ObserveFileSummary& sum) {
  FileMeta meta = reader.meta();
  WriteTumblerKeys(keys, &meta);
  for (std::size_t j = 0; j < rs.names.size() && j < rs.frames_used.size(); ++j) {
    const std::string key = "observer." + rs.names[j];
    meta.extra[key + ".from"] = "snapshots";
    meta.extra[key + ".frames"] = rs.frames_used[j];
    meta.extra[key + ".frames_not_stored"] = 0;
  }
  for (const std::string& n : sum.observers) {
    const std::string e = "observer: " + n;
    if (std::find(meta.effects.begin(), meta.effects.end(), e) == meta.effects.end()) meta.effects.push_back(e);
  }
  meta.extra["observers"] = fmt::format("{}", fmt::join(sum.observers, ","));
  meta.extra["observed_by"] = "tumbler observe";
  meta.extra["observe_warnings"] = fmt::format("{}", fmt::join(sum.warnings, " | "));
  meta.tool_version.clear();
  return meta;
}

// Writes the observations: into the input (through RUN.h5.partial, so an interruption leaves
// the input as it was) or into -o. The reader is closed before the input is copied.
void WriteObserved(const ObserveFileOptions& o, std::optional<StoreReader>& reader_opt, const FileMeta& meta,
                   const ObserveRunSummary& rs, ObserveFileSummary& sum) {
  const std::string file = o.input.string();
  const std::int64_t last_step = reader_opt->steps().back();
  std::error_code ec;
  const bool in_place = o.output.empty() || fs::weakly_canonical(o.output, ec) == fs::weakly_canonical(o.input, ec);
  std::optional<StoreWriter> writer;
  ScopedTemporary partial_guard;
  if (in_place) {
    const fs::path partial = StoreWriter::PartialPath(o.input);
    if (fs::exists(partial))
      throw InputError(
          fmt::format("{}: exists (an interrupted run?); remove it, or write elsewhere with -o", partial.string()));
    reader_opt.reset();                        // close the input before copying it
    partial_guard = ScopedTemporary(partial);  // removed if a signal stops the command
    fs::copy_file(o.input, partial, ec);
    if (ec) throw InputError(fmt::format("{}: cannot copy to {} ({})", file, partial.string(), ec.message()));
    try {
      writer.emplace(StoreWriter::Resume(o.input, last_step));
    } catch (...) {
      fs::remove(partial, ec);
      throw;
    }
    sum.output = o.input;
  } else {
    StoreWriterOptions wo;
    wo.author = o.author;
    writer.emplace(o.output, wo);
    sum.output = o.output;
  }
  try {
    writer->WriteMeta(meta);
    for (const Observations& out : rs.outputs) {
      for (const ObservationTable& t : out.tables) {
        writer->WriteTable(t);
        sum.tables.emplace_back(t.name, t.rows());
      }
      for (const auto& [path, a] : out.arrays) writer->WriteArray(path, a);
      for (const std::string& n : out.notes) sum.notes.push_back(n);
    }
    writer->Commit();
  } catch (...) {
    writer->Discard();
    throw;
  }
}

}  // namespace

ObserveFileSummary ObserveFile(const ObserveFileOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  const std::string file = o.input.string();
  ObserveFileSummary sum;
  std::optional<StoreReader> reader_opt;
  reader_opt.emplace(o.input);  // InputError for a missing / foreign / damaged file
  const StoreReader& reader = *reader_opt;
  if (!reader.has_snapshots() || reader.frame_count() == 0)
    throw InputError(fmt::format("{}: /particles/all/position: no snapshots to observe", file));
  sum.frames = reader.frame_count();

  const TumblerKeys keys = KeysOf(reader, o, file);
  std::vector<int> tracers;
  if (o.tracer_id >= 0) tracers = {o.tracer_id};
  if (o.tracer_id == -2) tracers = TracersFromRun(reader, file);
  ObserverContext ctx;
  try {
    ctx = ObserverContext::FromKeys(keys, DtFromRun(reader), std::move(tracers));
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", file, e.what()));
  }

  const ObserverRequest request = RequestOf(reader, o, ctx, file);
  std::vector<std::unique_ptr<Observer>> observers;
  try {
    observers = MakeObservers(request, ctx, &sum.unavailable);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", file, e.what()));
  }
  for (const auto& ob : observers) sum.observers.push_back(ob->name());
  for (const std::string& u : sum.unavailable)
    sum.warnings.push_back(u + ": not computed (its measurement module is not in this build yet)");
  if (observers.empty()) throw InputError(fmt::format("{}: none of the requested observers is available", file));

  ObserveRunOptions ro;
  ro.skip_before = o.skip_before;
  ObserveRunSummary rs = ObserveStore(reader, observers, ro);
  sum.seconds = rs.seconds;
  sum.frames_used = rs.frames_used;
  for (const std::string& w : rs.warnings) sum.warnings.push_back(w);

  WarnIrreproducibleTables(reader, rs, o, sum);
  const FileMeta meta = ObservedMeta(reader, keys, rs, sum);
  WriteObserved(o, reader_opt, meta, rs, sum);
  return sum;
}

}  // namespace tumbler::sim
