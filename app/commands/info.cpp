// `tumbler info FILE.h5 [--json]`: what a tumbler HDF5 file holds (meta, snapshots, tables).
// Also the quickest check that a file is a readable tumbler store: bad files give one line,
// exit code 2.
#include <memory>
#include <string>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/store.h"

namespace tumbler::app {
namespace {

int RunInfo(const std::string& path, const GlobalFlags& flags) {
  const StoreReader r(path);  // throws InputError for missing/non-HDF5/truncated/foreign files
  const FileMeta& m = r.meta();
  const std::vector<double> times = r.times();
  if (flags.json) {
    nlohmann::json j;
    j["file"] = path;
    j["kind"] = ToString(m.kind);
    j["tool_version"] = m.tool_version;
    j["source_name"] = m.source_name;
    j["source_bytes"] = m.source.size();
    j["effects"] = m.effects;
    j["extra"] = m.extra;
    j["frames"] = r.frame_count();
    j["particles"] = r.particle_count();
    if (!times.empty()) {
      j["time_first"] = times.front();
      j["time_last"] = times.back();
    }
    nlohmann::json tables = nlohmann::json::array();
    for (const std::string& name : r.table_names()) {
      const ObservationTable t = r.ReadTable(name);
      nlohmann::json cols = nlohmann::json::array();
      for (const Column& c : t.columns) {
        cols.push_back({{"name", c.name}, {"unit", c.unit}, {"type", c.type == ColumnType::kInt64 ? "int64" : "float64"}});
      }
      tables.push_back({{"name", name}, {"rows", t.rows()}, {"columns", cols}});
    }
    j["tables"] = tables;
    PrintJson(j);
    return 0;
  }
  std::printf("%s: %s file, tumbler %s%s\n", path.c_str(), ToString(m.kind), m.tool_version.c_str(),
              m.source_name.empty() ? "" : (", from " + m.source_name).c_str());
  if (!m.effects.empty()) std::printf("effects: %s\n", fmt::format("{}", fmt::join(m.effects, ", ")).c_str());
  if (r.has_snapshots()) {
    std::printf("snapshots: %zu frames of %zu particles, t = %g .. %g s\n", r.frame_count(), r.particle_count(),
                times.front(), times.back());
  } else {
    std::printf("snapshots: none\n");
  }
  for (const std::string& name : r.table_names()) {
    const ObservationTable t = r.ReadTable(name);
    std::string cols;
    for (const Column& c : t.columns) cols += (cols.empty() ? "" : ", ") + c.name + " [" + c.unit + "]";
    std::printf("table %s: %zu rows: %s\n", name.c_str(), t.rows(), cols.c_str());
  }
  return 0;
}

}  // namespace

Action AttachInfo(CLI::App& cmd, const GlobalFlags& flags) {
  auto path = std::make_shared<std::string>();
  cmd.add_option("FILE", *path, "A tumbler HDF5 file (RUN.h5 from `sim`, TRACKS.h5 from `track`, ...)")
      ->required();
  return [path, &flags] { return RunInfo(*path, flags); };
}

}  // namespace tumbler::app
