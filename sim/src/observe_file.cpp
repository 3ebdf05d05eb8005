// `tumbler observe RUN.h5`: observers over a stored run (observer.h, ObserveFile).
#include <algorithm>
#include <cstdlib>
#include <system_error>

#include <fmt/format.h>

#include "tumbler/core/cleanup.h"
#include "tumbler/core/error.h"
#include "tumbler/sim/observer.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

int TracerFromRun(const StoreReader& reader) {
  auto it = reader.meta().extra.find("tracer_id");
  if (it != reader.meta().extra.end() && !it->second.empty()) {
    char* end = nullptr;
    const long v = std::strtol(it->second.c_str(), &end, 10);
    if (end != it->second.c_str() && *end == '\0') return static_cast<int>(v);
  }
  const Frame f = reader.ReadFrame(0);
  for (std::size_t i = 0; i < f.species.size(); ++i)
    if (f.species[i] == 2) return static_cast<int>(i);
  return -1;
}

double DtFromRun(const StoreReader& reader) {
  auto it = reader.meta().extra.find("dt");
  if (it == reader.meta().extra.end()) return 0.0;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  return end != it->second.c_str() && *end == '\0' && v > 0 ? v : 0.0;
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

  std::optional<TumblerKeys> keys = o.keys;
  if (!keys) {
    try {
      keys = ReadTumblerKeys(reader.meta());
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}", file, e.what()));
    }
  }
  if (!keys)
    throw InputError(fmt::format("{}: /meta tumbler.shape: no tumbler keys (give --shape, --diameter, --fill, --rpm "
                                 "and --particle-diameter)",
                                 file));
  const int tracer = o.tracer_id >= -1 ? o.tracer_id : TracerFromRun(reader);
  ObserverContext ctx;
  try {
    ctx = ObserverContext::FromKeys(*keys, DtFromRun(reader), tracer);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", file, e.what()));
  }

  ObserverRequest request;
  if (o.request) {
    request = *o.request;
  } else {
    if (reader.meta().source.empty())
      throw InputError(fmt::format("{}: /meta source: no scene stored, so no [observe]: say what to observe "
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
      throw InputError(fmt::format("{}: /meta source: the scene has no [observe]: say what to observe "
                                   "(--passes, --residence, --repose, ...)",
                                   file));
  }
  if (!request.any()) throw InputError(fmt::format("{}: nothing to observe", file));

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

  FileMeta meta = reader.meta();
  WriteTumblerKeys(*keys, &meta);
  for (const std::string& n : sum.observers) {
    const std::string e = "observer: " + n;
    if (std::find(meta.effects.begin(), meta.effects.end(), e) == meta.effects.end()) meta.effects.push_back(e);
  }
  meta.extra["observers"] = fmt::format("{}", fmt::join(sum.observers, ","));
  meta.extra["observed_by"] = "tumbler observe";
  meta.extra["observe_warnings"] = fmt::format("{}", fmt::join(sum.warnings, " | "));
  meta.tool_version.clear();
  const std::int64_t last_step = reader.steps().back();

  std::error_code ec;
  const bool in_place = o.output.empty() || fs::weakly_canonical(o.output, ec) == fs::weakly_canonical(o.input, ec);
  std::optional<StoreWriter> writer;
  ScopedTemporary partial_guard;
  if (in_place) {
    const fs::path partial = StoreWriter::PartialPath(o.input);
    if (fs::exists(partial))
      throw InputError(fmt::format("{}: exists (an interrupted run?); remove it, or write elsewhere with -o",
                                   partial.string()));
    reader_opt.reset();  // close the input before copying it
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
    writer.emplace(o.output);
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
  return sum;
}

}  // namespace tumbler::sim
