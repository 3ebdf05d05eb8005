#pragma once
// The accuracy-cost file every accuracy benchmark writes with `--json FILE` (a "knob file",
// docs/formats.md "Accuracy-cost benchmark files"): per knob, one row per knob value with its
// error metrics and its time, the default row flagged, and a context string (machine, load,
// size). `tumbler compare --bench FILE` draws one figure per knob from it.
//
//   tumbler::bench::KnobFile f("dem_timestep", "4 cm sphere, 0.5 s of rotation");
//   Knob& k = f.Add("dt", "time step", "s", {"CPU time per simulated second", "s/s"});
//   k.AddMetric("e_err", "restitution error, mean of 16 phases", "%");
//   k.Row("t_c/10", 12.3).Set("e_err", 0.1).Default();
//   f.Write(path);  // false + a line on stderr when it cannot be written
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <unistd.h>

namespace tumbler::bench {

// A number for JSON: null when not finite (not measured, or nothing to measure).
inline nlohmann::json JsonNumber(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// "model name" of /proc/cpuinfo and the online CPU count, e.g. "AMD EPYC 7B13 (2 CPUs)".
inline std::string MachineName() {
  std::ifstream f("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) model = line.substr(colon + 2);
      break;
    }
  }
  return model + " (" + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " CPUs)";
}

// The 1-minute load average (/proc/loadavg), NaN when unreadable.
inline double LoadAverage() {
  std::ifstream f("/proc/loadavg");
  double one = NAN;
  f >> one;
  return one;
}

struct KnobRow {
  std::string value;                      // the knob's value as a label, e.g. "t_c/10", "gaussian"
  double time = NAN;                      // the knob's time metric (KnobTime::unit); NaN = not measured
  bool is_default = false;                // the value the project uses unless told otherwise
  bool reference = false;                 // not a knob value: the cost the others are compared to (e.g.
                                          // one engine step); drawn as a line, no error
  std::map<std::string, double> metrics;  // metric key -> value (absent/NaN = not measured)
  std::map<std::string, double> ci;       // metric key -> 95 % half width (optional)
  std::map<std::string, double> extra;    // further numbers for the table (name -> value)
  std::string note;                       // one short remark (optional)

  KnobRow& Set(const std::string& key, double v, double ci95 = NAN) {
    metrics[key] = v;
    if (std::isfinite(ci95)) ci[key] = ci95;
    return *this;
  }
  KnobRow& Extra(const std::string& name, double v) {
    extra[name] = v;
    return *this;
  }
  KnobRow& Default() {
    is_default = true;
    return *this;
  }
  KnobRow& Reference() {
    reference = true;
    return *this;
  }
  KnobRow& Note(const std::string& n) {
    note = n;
    return *this;
  }
};

struct KnobTime {
  std::string label;  // e.g. "CPU time per image"
  std::string unit;   // e.g. "s"
};

struct Knob {
  std::string key, name, unit;  // e.g. "dt", "time step", "s" (unit "" for a choice of method)
  KnobTime time;
  std::string context;  // this knob's conditions (size, data), beside the file's
  struct MetricSpec {
    std::string key, label, unit;
    std::string kind = "error";  // "error": >= 0, smaller is better; "value": a measured
                                 // quantity whose truth is not known (drawn with its CI)
  };
  std::vector<MetricSpec> metrics;
  std::deque<KnobRow> rows;  // a deque: a row stays where it is while more are added

  Knob& AddMetric(const std::string& k, const std::string& label, const std::string& u,
                  const std::string& kind = "error") {
    metrics.push_back({k, label, u, kind});
    return *this;
  }
  KnobRow& Row(const std::string& value, double t) {
    rows.push_back({});
    rows.back().value = value;
    rows.back().time = t;
    return rows.back();
  }
};

class KnobFile {
 public:
  // `benchmark`: the program's name; `size`: what it measured on, in words.
  KnobFile(std::string benchmark, std::string size)
      : benchmark_(std::move(benchmark)), size_(std::move(size)), load_start_(LoadAverage()) {}

  Knob& Add(const std::string& key, const std::string& name, const std::string& unit, KnobTime time) {
    knobs_.push_back({});
    Knob& k = knobs_.back();
    k.key = key;
    k.name = name;
    k.unit = unit;
    k.time = std::move(time);
    return k;
  }
  std::deque<Knob>& knobs() { return knobs_; }
  void AddContext(const std::string& more) { more_ += (more_.empty() ? "" : "; ") + more; }

  // "machine: ...; load average 1.2 at start, 3.4 at end (2 CPUs: > 2 means shared); size: ..."
  std::string Context() const {
    char load[160];
    std::snprintf(load, sizeof load, "load average %.2f at start, %.2f at end", load_start_, LoadAverage());
    std::string c = "machine: " + MachineName() + "; " + load + "; size: " + size_;
    if (!more_.empty()) c += "; " + more_;
    return c;
  }

  nlohmann::json ToJson() const {
    using nlohmann::json;
    json knobs = json::array();
    for (const Knob& k : knobs_) {
      json metrics = json::array();
      for (const auto& m : k.metrics) {
        metrics.push_back({{"key", m.key}, {"label", m.label}, {"unit", m.unit}, {"kind", m.kind}});
      }
      json rows = json::array();
      for (const KnobRow& r : k.rows) {
        json jr = {{"value", r.value}, {"time", JsonNumber(r.time)}};
        if (r.is_default) jr["default"] = true;
        if (r.reference) jr["reference"] = true;
        json m = json::object(), ci = json::object(), extra = json::object();
        for (const auto& [key, v] : r.metrics) m[key] = JsonNumber(v);
        for (const auto& [key, v] : r.ci) ci[key] = JsonNumber(v);
        for (const auto& [key, v] : r.extra) extra[key] = JsonNumber(v);
        jr["metrics"] = m;
        if (!ci.empty()) jr["ci"] = ci;
        if (!extra.empty()) jr["extra"] = extra;
        if (!r.note.empty()) jr["note"] = r.note;
        rows.push_back(jr);
      }
      json jk = {{"key", k.key},       {"name", k.name},
                 {"unit", k.unit},     {"time", {{"label", k.time.label}, {"unit", k.time.unit}}},
                 {"metrics", metrics}, {"rows", rows}};
      if (!k.context.empty()) jk["context"] = k.context;
      knobs.push_back(jk);
    }
    return {{"format", "tumbler-knobs"},
            {"version", 1},
            {"benchmark", benchmark_},
            {"context", Context()},
            {"knobs", knobs}};
  }

  // Writes the file (under a temporary name, renamed when complete). false, with one line on
  // stderr naming the file, when it cannot be written.
  bool Write(const std::string& path) const {
    const std::string tmp = path + ".tmp";
    {
      std::ofstream out(tmp);
      out << ToJson().dump(1) << "\n";
      if (!out) {
        std::fprintf(stderr, "%s: cannot write %s\n", benchmark_.c_str(), path.c_str());
        return false;
      }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      std::fprintf(stderr, "%s: cannot write %s\n", benchmark_.c_str(), path.c_str());
      return false;
    }
    return true;
  }

 private:
  std::string benchmark_, size_, more_;
  double load_start_;
  std::deque<Knob> knobs_;  // references from Add stay valid
};

}  // namespace tumbler::bench
