// Benchmark results for the report: knob files (docs/formats.md "Accuracy-cost benchmark
// files"), and the older Google Benchmark JSON and plain row lists, read as one knob.
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tumbler/core/error.h"
#include "tumbler/core/input_file.h"
#include "tumbler/report/report.h"

namespace tumbler::report {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double UnitSeconds(const std::string& unit) {
  if (unit == "ns") return 1e-9;
  if (unit == "us") return 1e-6;
  if (unit == "ms") return 1e-3;
  if (unit == "s") return 1.0;
  return kNaN;
}

bool IsErrorName(const std::string& key) {
  for (const char* k : {"err", "rms", "bias"}) {
    if (key.find(k) != std::string::npos) return true;
  }
  return false;
}

// ---- knob files -----------------------------------------------------------------------------

class KnobReader {
 public:
  explicit KnobReader(const std::filesystem::path& path) : file_(path.string()) {}

  [[noreturn]] void Fail(const std::string& where, const std::string& what) const {
    throw InputError(file_ + ": " + where + ": " + what);
  }
  std::string String(const json& o, const char* key, const std::string& where, bool required) const {
    if (!o.contains(key)) {
      if (required) Fail(where, std::string("expected \"") + key + "\" (a string)");
      return "";
    }
    if (!o[key].is_string()) Fail(where + "." + key, "expected a string");
    return o[key].get<std::string>();
  }
  // A number or null (NaN); absent: NaN.
  double Number(const json& v, const std::string& where) const {
    if (v.is_null()) return kNaN;
    if (!v.is_number()) Fail(where, "expected a number or null");
    return v.get<double>();
  }
  bool Flag(const json& o, const char* key, const std::string& where) const {
    if (!o.contains(key)) return false;
    if (!o[key].is_boolean()) Fail(where + "." + key, "expected true or false");
    return o[key].get<bool>();
  }

  Knob ReadKnob(const json& k, const std::string& where) const {
    if (!k.is_object()) Fail(where, "expected an object");
    Knob out;
    out.key = String(k, "key", where, true);
    out.name = String(k, "name", where, true);
    out.unit = String(k, "unit", where, false);
    out.context = String(k, "context", where, false);
    if (!k.contains("time") || !k["time"].is_object()) Fail(where + ".time", "expected {\"label\", \"unit\"}");
    out.time_label = String(k["time"], "label", where + ".time", true);
    out.time_unit = String(k["time"], "unit", where + ".time", true);
    if (!k.contains("metrics") || !k["metrics"].is_array()) Fail(where + ".metrics", "expected a list");
    for (std::size_t i = 0; i < k["metrics"].size(); ++i) {
      const json& m = k["metrics"][i];
      const std::string w = fmt::format("{}.metrics[{}]", where, i);
      if (!m.is_object()) Fail(w, "expected an object");
      KnobMetric km;
      km.key = String(m, "key", w, true);
      km.label = String(m, "label", w, true);
      km.unit = String(m, "unit", w, false);
      km.kind = m.contains("kind") ? String(m, "kind", w, true) : "error";
      if (km.kind != "error" && km.kind != "value")
        Fail(w + ".kind", "expected \"error\" or \"value\", got \"" + km.kind + "\"");
      out.metrics.push_back(km);
    }
    if (!k.contains("rows") || !k["rows"].is_array()) Fail(where + ".rows", "expected a list");
    int defaults = 0;
    for (std::size_t i = 0; i < k["rows"].size(); ++i) {
      const json& r = k["rows"][i];
      const std::string w = fmt::format("{}.rows[{}]", where, i);
      if (!r.is_object()) Fail(w, "expected an object");
      KnobRow row;
      row.value = String(r, "value", w, true);
      row.time = r.contains("time") ? Number(r["time"], w + ".time") : kNaN;
      row.is_default = Flag(r, "default", w);
      row.reference = Flag(r, "reference", w);
      defaults += row.is_default ? 1 : 0;
      row.note = String(r, "note", w, false);
      auto map = [&](const char* key, std::map<std::string, double>* into) {
        if (!r.contains(key)) return;
        if (!r[key].is_object()) Fail(w + "." + key, "expected an object of numbers");
        for (const auto& [name, v] : r[key].items()) {
          bool known = false;
          for (const KnobMetric& m : out.metrics) known = known || m.key == name;
          if (!known) Fail(w + "." + key + "." + name, "no such metric in the knob's \"metrics\"");
          (*into)[name] = Number(v, w + "." + key + "." + name);
        }
      };
      map("metrics", &row.metrics);
      map("ci", &row.ci);
      if (r.contains("extra")) {
        if (!r["extra"].is_object()) Fail(w + ".extra", "expected an object of numbers");
        for (const auto& [name, v] : r["extra"].items()) row.extra.emplace_back(name, Number(v, w + ".extra." + name));
      }
      out.rows.push_back(std::move(row));
    }
    if (defaults > 1)
      Fail(where + ".rows", fmt::format("{} rows say \"default\": true, expected at most one", defaults));
    return out;
  }

 private:
  std::string file_;
};

// ---- the older forms: one row per object, read as one knob ----------------------------------

struct OldRow {
  std::string name;
  double time_s = kNaN;
  double error = kNaN;
  std::string error_label;
  std::vector<std::pair<std::string, double>> counters;
};

OldRow ReadOldRow(const json& o) {
  OldRow r;
  for (const char* k : {"name", "method", "run_name"}) {
    if (o.contains(k) && o[k].is_string()) {
      r.name = o[k].get<std::string>();
      break;
    }
  }
  const std::string unit = o.value("time_unit", std::string("ns"));
  for (const char* k : {"time_s", "seconds", "wall_seconds"}) {
    if (o.contains(k) && o[k].is_number()) {
      r.time_s = o[k].get<double>();
      break;
    }
  }
  if (!std::isfinite(r.time_s) && o.contains("real_time") && o["real_time"].is_number()) {
    r.time_s = o["real_time"].get<double>() * UnitSeconds(unit);
  }
  static const char* const kStandard[] = {
      "name",           "method",           "run_name",     "run_type",
      "repetitions",    "repetition_index", "threads",      "iterations",
      "real_time",      "cpu_time",         "time_unit",    "time_s",
      "seconds",        "wall_seconds",     "family_index", "per_family_instance_index",
      "aggregate_name", "aggregate_unit"};
  for (const auto& [key, value] : o.items()) {
    if (!value.is_number()) continue;
    bool standard = false;
    for (const char* s : kStandard) standard = standard || key == s;
    if (standard) continue;
    const double v = value.get<double>();
    if (!std::isfinite(r.error) && IsErrorName(key)) {
      r.error = v;
      r.error_label = key;
    } else {
      r.counters.emplace_back(key, v);
    }
  }
  return r;
}

Knob OldRowsAsKnob(const std::vector<OldRow>& rows, const std::string& stem) {
  Knob k;
  k.key = stem;
  k.name = "benchmark rows of " + stem;
  k.time_label = "wall time per iteration";
  k.time_unit = "s";
  for (const OldRow& r : rows) {
    KnobRow kr;
    kr.value = r.name;
    kr.time = r.time_s;
    if (!r.error_label.empty()) {
      kr.metrics[r.error_label] = r.error;
      bool known = false;
      for (const KnobMetric& m : k.metrics) known = known || m.key == r.error_label;
      if (!known) k.metrics.push_back({r.error_label, r.error_label, "", "error"});
    }
    kr.extra = r.counters;
    k.rows.push_back(std::move(kr));
  }
  return k;
}

}  // namespace

BenchResults ReadBench(const std::filesystem::path& path) {
  CheckInputFile(path, "a benchmark file (JSON)");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path.string() + ": cannot read the benchmark file");
  std::stringstream ss;
  ss << f.rdbuf();
  json j;
  try {
    j = json::parse(ss.str());
  } catch (const json::parse_error& e) {
    throw InputError(path.string() + ": expected benchmark results as JSON (" + e.what() + ")");
  }
  BenchResults out;
  out.path = path;
  out.benchmark = path.stem().string();

  if (j.is_object() && j.contains("format")) {
    const KnobReader reader(path);
    if (!j["format"].is_string() || j["format"].get<std::string>() != "tumbler-knobs") {
      reader.Fail("format", "expected \"tumbler-knobs\"");
    }
    if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1) {
      reader.Fail("version", "expected 1");
    }
    out.form = "knobs";
    out.benchmark = reader.String(j, "benchmark", "top level", true);
    out.context = reader.String(j, "context", "top level", false);
    if (!j.contains("knobs") || !j["knobs"].is_array()) reader.Fail("knobs", "expected a list");
    for (std::size_t i = 0; i < j["knobs"].size(); ++i) {
      out.knobs.push_back(reader.ReadKnob(j["knobs"][i], fmt::format("knobs[{}]", i)));
    }
    return out;
  }

  const json* list = nullptr;
  if (j.is_object() && j.contains("benchmarks") && j["benchmarks"].is_array()) {
    out.form = "google-benchmark";
    list = &j["benchmarks"];
    if (j.contains("context") && j["context"].is_object()) {
      const json& c = j["context"];
      std::string ctx;
      if (c.contains("num_cpus")) ctx += std::to_string(c["num_cpus"].get<long long>()) + " CPUs";
      if (c.contains("mhz_per_cpu")) ctx += " at " + std::to_string(c["mhz_per_cpu"].get<long long>()) + " MHz";
      if (c.contains("date") && c["date"].is_string()) ctx += ", " + c["date"].get<std::string>();
      if (c.contains("library_build_type") && c["library_build_type"].is_string()) {
        ctx += ", benchmark library " + c["library_build_type"].get<std::string>();
      }
      out.context = ctx;
    }
  } else if (j.is_object() && j.contains("rows") && j["rows"].is_array()) {
    out.form = "rows";
    list = &j["rows"];
    if (j.contains("context") && j["context"].is_string()) out.context = j["context"].get<std::string>();
  } else if (j.is_array()) {
    out.form = "rows";
    list = &j;
  }
  if (list == nullptr) return out;
  std::vector<OldRow> rows;
  for (const json& o : *list) {
    if (!o.is_object()) continue;
    // Google Benchmark aggregates (mean/median/stddev) repeat the runs: keep plain iterations
    // and means only.
    if (o.value("run_type", std::string()) == "aggregate" && o.value("aggregate_name", std::string()) != "mean") {
      continue;
    }
    rows.push_back(ReadOldRow(o));
  }
  if (!rows.empty()) out.knobs.push_back(OldRowsAsKnob(rows, out.benchmark));
  return out;
}

}  // namespace tumbler::report
