// `tumbler info FILE.h5 [--json] [--table NAME [--csv]]`: what a tumbler HDF5 file holds (meta,
// snapshots, tables), or one observation table: its columns, or (--csv) its rows as CSV for
// pandas (`pandas.read_csv`). Also the quickest check that a file is a readable tumbler store:
// bad files give one line, exit code 2.
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/store.h"

namespace tumbler::app {
namespace {

struct InfoArgs {
  std::string path;
  std::string table;  // "": the whole file
  bool csv = false;
};

const char* TypeName(ColumnType t) {
  switch (t) {
    case ColumnType::kInt64:
      return "int64";
    case ColumnType::kBool:
      return "bool";
    default:
      return "float64";
  }
}

nlohmann::json MetaJson(const MetaValue& v) {
  switch (v.kind()) {
    case MetaValue::Kind::kReal:
      return v.real();  // NaN -> null
    case MetaValue::Kind::kInteger:
      return v.integer();
    default:
      return v.text();
  }
}

// One CSV cell: floats as the shortest text that reads back exactly, always with a '.' or an
// exponent so pandas keeps the column float ("1.0", not "1"); NaN "nan"; booleans True/False.
std::string Cell(const Column& c, std::size_t i) {
  switch (c.type) {
    case ColumnType::kInt64:
      return fmt::format("{}", c.integer[i]);
    case ColumnType::kBool:
      return c.integer[i] != 0 ? "True" : "False";
    default: {
      std::string s = ShortestText(c.real[i]);
      if (s.find_first_of(".eni") == std::string::npos) s += ".0";
      return s;
    }
  }
}

int PrintTable(const StoreReader& r, const InfoArgs& a, const GlobalFlags& flags) {
  const ObservationTable t = r.ReadTable(a.table);  // InputError naming the tables there are
  if (a.csv) {
    std::string line;
    for (const Column& c : t.columns) line += (line.empty() ? "" : ",") + c.name;
    std::printf("%s\n", line.c_str());
    for (std::size_t i = 0; i < t.rows(); ++i) {
      line.clear();
      for (std::size_t k = 0; k < t.columns.size(); ++k) line += (k == 0 ? "" : ",") + Cell(t.columns[k], i);
      std::printf("%s\n", line.c_str());
    }
    return 0;
  }
  if (flags.json) {
    nlohmann::json cols = nlohmann::json::array();
    for (const Column& c : t.columns) {
      nlohmann::json col = {{"name", c.name}, {"unit", c.unit}, {"type", TypeName(c.type)}};
      if (!c.nan_meaning.empty()) col["nan_meaning"] = c.nan_meaning;
      if (c.type == ColumnType::kFloat64)
        col["values"] = c.real;
      else if (c.type == ColumnType::kInt64)
        col["values"] = c.integer;
      else {
        std::vector<bool> b;
        for (std::int64_t v : c.integer) b.push_back(v != 0);
        col["values"] = b;
      }
      cols.push_back(col);
    }
    PrintJson(
        {{"file", a.path}, {"table", t.name}, {"rows", t.rows()}, {"columns", cols}, {"attributes", t.attributes}});
    return 0;
  }
  std::printf("%s: table %s, %zu rows\n", a.path.c_str(), t.name.c_str(), t.rows());
  for (const Column& c : t.columns) {
    const std::string unit = c.type == ColumnType::kBool ? "" : " [" + c.unit + "]";
    std::printf("  %s%s %s%s\n", c.name.c_str(), unit.c_str(), TypeName(c.type),
                c.nan_meaning.empty() ? "" : ("; NaN: " + c.nan_meaning).c_str());
  }
  for (const auto& [k, v] : t.attributes)
    std::printf("  attribute %s = %s\n", k.c_str(), MetaValue(v).Display().c_str());
  return 0;
}

int RunInfo(const InfoArgs& a, const GlobalFlags& flags) {
  if (a.csv && a.table.empty()) throw InputError("--csv: give the table to print with --table NAME");
  const StoreReader r(a.path);  // throws InputError for missing/non-HDF5/truncated/foreign files
  if (!a.table.empty()) return PrintTable(r, a, flags);
  const FileMeta& m = r.meta();
  const std::vector<double> times = r.times();
  if (flags.json) {
    nlohmann::json j;
    j["file"] = a.path;
    j["kind"] = ToString(m.kind);
    j["tool_version"] = m.tool_version;
    j["source_name"] = m.source_name;
    j["source_bytes"] = m.source.size();
    j["effects"] = m.effects;
    nlohmann::json extra = nlohmann::json::object();
    for (const auto& [k, v] : m.extra) extra[k] = MetaJson(v);
    j["extra"] = extra;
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
      for (const Column& c : t.columns)
        cols.push_back({{"name", c.name}, {"unit", c.unit}, {"type", TypeName(c.type)}});
      tables.push_back({{"name", name}, {"rows", t.rows()}, {"columns", cols}});
    }
    j["tables"] = tables;
    PrintJson(j);
    return 0;
  }
  std::printf("%s: %s file, tumbler %s%s\n", a.path.c_str(), ToString(m.kind), m.tool_version.c_str(),
              m.source_name.empty() ? "" : (", from " + m.source_name).c_str());
  if (!m.effects.empty()) std::printf("effects: %s\n", fmt::format("{}", fmt::join(m.effects, ", ")).c_str());
  if (r.has_snapshots()) {
    std::printf("snapshots: %zu frames of %zu particles, t = %s .. %s s\n", r.frame_count(), r.particle_count(),
                ShortestText(times.front()).c_str(), ShortestText(times.back()).c_str());
  } else {
    std::printf("snapshots: none\n");
  }
  for (const auto& [k, v] : m.extra) std::printf("meta %s = %s\n", k.c_str(), v.Display().c_str());
  for (const std::string& name : r.table_names()) {
    const ObservationTable t = r.ReadTable(name);
    std::string cols;
    for (const Column& c : t.columns) {
      cols += (cols.empty() ? "" : ", ") + c.name;
      cols += c.type == ColumnType::kBool ? " (bool)" : " [" + c.unit + "]";
    }
    std::printf("table %s: %zu rows: %s\n", name.c_str(), t.rows(), cols.c_str());
  }
  return 0;
}

}  // namespace

Action AttachInfo(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<InfoArgs>();
  cmd.add_option("FILE", a->path, "A tumbler HDF5 file (RUN.h5 from `sim`, TRACKS.h5 from `track`, ...)")->required();
  cmd.add_option("--table", a->table,
                 "One observation table (e.g. passes): its columns, units and what a NaN means; with --json "
                 "also its values");
  cmd.add_flag("--csv", a->csv,
               "With --table: the table's rows as CSV on stdout (header = column names; floats as the shortest "
               "text that reads back exactly; NaN as nan; booleans True/False): pandas.read_csv reads it");
  return [a, &flags] { return RunInfo(*a, flags); };
}

}  // namespace tumbler::app
