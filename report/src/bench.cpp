// Benchmark results for the report: Google Benchmark JSON or a plain list of rows.
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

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

BenchRow Row(const json& o) {
  BenchRow r;
  r.time_s = kNaN;
  r.error = kNaN;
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
      "name", "method", "run_name", "run_type", "repetitions", "repetition_index", "threads",
      "iterations", "real_time", "cpu_time", "time_unit", "time_s", "seconds", "wall_seconds",
      "family_index", "per_family_instance_index", "aggregate_name", "aggregate_unit"};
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
  const json* list = nullptr;
  if (j.is_object() && j.contains("benchmarks") && j["benchmarks"].is_array()) {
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
    list = &j["rows"];
  } else if (j.is_array()) {
    list = &j;
  }
  if (list == nullptr) return out;
  for (const json& o : *list) {
    if (!o.is_object()) continue;
    // Google Benchmark aggregates (mean/median/stddev) repeat the runs: keep plain iterations
    // and means only.
    if (o.value("run_type", std::string()) == "aggregate" &&
        o.value("aggregate_name", std::string()) != "mean") {
      continue;
    }
    out.rows.push_back(Row(o));
  }
  return out;
}

}  // namespace tumbler::report
