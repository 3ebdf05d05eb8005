// The JSON that report/figures.py draws from (every number computed here, on the C++ side).
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "tumbler/report/paper.h"
#include "tumbler/report/report.h"

namespace tumbler::report {
namespace {

using nlohmann::json;

constexpr double kCm = 100.0;  // m -> cm

// "Experiment (tracks.h5)", or "Experiment (tracks.h5 + 2 more)" for a side of several files.
std::string SideLabel(const SideAnalysis& s) {
  std::string files = s.path.filename().string();
  if (s.paths.size() > 1) files += " + " + std::to_string(s.paths.size() - 1) + " more";
  if (s.role == "replica") {
    return "Replica" + (s.seed.empty() ? std::string() : ", seed " + s.seed) + " (" + files + ")";
  }
  return (s.role == "experiment" ? "Experiment" : "Simulation") + std::string(" (") + files + ")";
}

json Drift(const SideAnalysis& s, std::size_t max_points) {
  json j;
  j["label"] = SideLabel(s);
  j["short"] = s.role == "experiment" ? "Experiment" : "Simulation";
  j["n_passes"] = s.z_over_w.size();
  j["d_mm"] = s.tumbler.particle_diameter * 1e3;
  j["w_cm"] = s.tumbler.half_width * kCm;
  // Individual passes: all of them up to max_points, else an even stride through the table.
  const std::size_t n = s.z_over_w.size();
  const std::size_t stride = (max_points > 0 && n > max_points) ? (n + max_points - 1) / max_points : 1;
  json px = json::array(), py = json::array();
  for (std::size_t i = 0; i < n; i += stride) {
    px.push_back(s.z_over_w[i]);
    py.push_back(s.dz_over_d[i]);
  }
  j["points"] = {{"x", px}, {"y", py}, {"stride", stride}};
  json bx = json::array(), bm = json::array(), bc = json::array(), bn = json::array();
  for (const DriftBin& b : s.bins) {
    bx.push_back(b.center);
    bm.push_back(b.mean);
    bc.push_back(std::isfinite(b.ci_half) ? json(b.ci_half) : json(nullptr));
    bn.push_back(b.n);
  }
  j["bins"] = {{"x", bx}, {"mean", bm}, {"ci_half", bc}, {"n", bn}};
  if (s.fit.ok && n > 0) {
    const auto [lo, hi] = std::minmax_element(s.z_over_w.begin(), s.z_over_w.end());
    json fx = json::array(), fy = json::array();
    const int m = 200;
    for (int i = 0; i <= m; ++i) {
      const double x = *lo + (*hi - *lo) * i / m;
      fx.push_back(x);
      fy.push_back(s.fit.Evaluate(x));
    }
    j["fit"] = {{"x", fx},
                {"y", fy},
                {"degree", s.fit.degree},
                {"accepted", s.fit.accepted},
                {"p_value", s.fit.p_value},
                {"f_stat", s.fit.f_statistic}};
  }
  return j;
}

json Master(const SideAnalysis& s) {
  const MasterCurve& m = s.master;
  return {{"label", SideLabel(s)},
          {"x", m.x},
          {"y", m.y},
          {"ci_half", m.ci_half},
          {"fit_x", m.fit_x},
          {"fit_y", m.fit_y},
          {"z_max_over_w", m.z_max_over_w},
          {"dz_max_over_d", m.dz_max_over_d}};
}

json Band(const SideAnalysis& s) {
  json r = json::array(), c = json::array(), e = json::array();
  for (const BandPoint& p : s.band) {
    r.push_back(p.rotations);
    c.push_back(p.center * kCm);
    e.push_back(std::isfinite(p.center_err) ? json(p.center_err * kCm) : json(nullptr));
  }
  return {{"label", SideLabel(s)}, {"rotations", r}, {"center_cm", c}, {"err_cm", e}};
}

json Sections(const SideAnalysis& s) {
  json planes = json::array();
  auto cm = [](const std::vector<double>& v) {
    json a = json::array();
    for (double x : v) a.push_back(x * kCm);
    return a;
  };
  for (const SectionPlane& p : s.sections) {
    planes.push_back({{"plane_x_cm", p.plane_x * kCm},
                      {"depth_cm", cm(p.depth)},
                      {"left_cm", cm(p.left)},
                      {"right_cm", cm(p.right)}});
  }
  json j = {{"label", SideLabel(s)}, {"planes", planes}};
  j["image"] =
      s.section_images.empty() ? json(nullptr) : json(std::filesystem::absolute(s.section_images.front()).string());
  return j;
}

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json KnobJson(const Knob& k, const BenchResults& b, const std::string& figure) {
  json metrics = json::array();
  for (const KnobMetric& m : k.metrics) {
    metrics.push_back({{"key", m.key}, {"label", m.label}, {"unit", m.unit}, {"kind", m.kind}});
  }
  json rows = json::array();
  for (const KnobRow& r : k.rows) {
    json m = json::object(), ci = json::object();
    for (const auto& [key, v] : r.metrics) m[key] = Num(v);
    for (const auto& [key, v] : r.ci) ci[key] = Num(v);
    rows.push_back({{"value", r.value},
                    {"time", Num(r.time)},
                    {"default", r.is_default},
                    {"reference", r.reference},
                    {"metrics", m},
                    {"ci", ci}});
  }
  return {{"figure", figure},         {"benchmark", b.benchmark}, {"key", k.key},
          {"name", k.name},           {"unit", k.unit},           {"time_label", k.time_label},
          {"time_unit", k.time_unit}, {"metrics", metrics},       {"rows", rows}};
}

// The paper's conditions and how the run differs, for a legend: "paper (D = 14 cm, ...)".
json PaperSeries(const PaperConditions& pc, const std::string& source, const TumblerInfo& run,
                 bool ignore_rpm = false) {
  const std::vector<std::string> diff = ConditionDifferences(pc, run, ignore_rpm);
  return {{"label", "paper, " + source + ": " + pc.Describe()}, {"conditions", pc.Describe()}, {"differs", diff}};
}

}  // namespace

// "knob_2_band_accuracy_bins": the figure of the k-th knob (1-based) over all files.
std::string KnobFigureName(std::size_t k, const std::string& benchmark, const std::string& key) {
  std::string s = "knob_" + std::to_string(k) + "_" + benchmark + "_" + key;
  for (char& ch : s) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9');
    ch = ok ? ch : '_';
  }
  return s;
}

namespace {

// The drift figure: each side's points and bins, the bounds of a displacement, the paper's curve.
json DriftFigure(const Comparison& c, bool paper, const TumblerInfo& run, const PaperValues& pv) {
  const SideAnalysis* sides[] = {&c.experiment, &c.simulation};
  json drift;
  for (const SideAnalysis* s : sides) {
    if (!s->z_over_w.empty()) drift[s->role] = Drift(*s, c.options.max_points);
  }
  if (drift.empty()) return drift;
  // Axial distance to the edges of the free surface bounds a displacement: -1 <= z/w + dz/w <= 1.
  const TumblerInfo& g = c.simulation.tumbler.known ? c.simulation.tumbler : c.experiment.tumbler;
  if (g.known && g.particle_diameter > 0.0) {
    const double k = g.half_width / g.particle_diameter;
    drift["bounds"] = {{"x", {-1.0, 1.0}}, {"upper", {2.0 * k, 0.0}}, {"lower", {0.0, -2.0 * k}}};
  }
  if (paper && run.known && run.tumbler.shape == TumblerShape::kDoubleCone) {
    // The cones' statements as points: 0 at the equator, the maximum at z/w ~ 0.25 (odd in z).
    const PaperConeDrift& cd = pv.cone_drift;
    const double de = run.tumbler.equator_diameter;
    const PaperConditions pc = cd.ConditionsAt(de);  // the run's D_e within the paper's range
    const double top = cd.MaximumAt(pc.diameter);
    json series = PaperSeries(pc, cd.source, run);
    series["x"] = {-cd.z_over_w_max, 0.0, cd.z_over_w_max};
    series["y"] = {-top, 0.0, top};
    series["points"] = true;
    drift["paper"] = series;
  } else if (paper) {
    json series = PaperSeries(pv.drift.conditions, pv.drift.source, run);
    json x = json::array(), y = json::array();
    for (int i = 0; i <= 100; ++i) {
      const double v = -1.0 + 2.0 * i / 100;
      x.push_back(v);
      y.push_back(pv.drift.Evaluate(v));
    }
    series["x"] = x;
    series["y"] = y;
    drift["paper"] = series;
  }
  return drift;
}

// The master curves (drift normalised by its fitted maximum).
json MasterFigure(const Comparison& c) {
  const SideAnalysis* sides[] = {&c.experiment, &c.simulation};
  json master;
  for (const SideAnalysis* s : sides) {
    if (s->master.ok) master[s->role] = Master(*s);
  }

  return master;
}

// The band centre against rotations: each side, the replicas, the initial band, the paper's
// centres (drawn only for its 14 cm tumbler).
json BandFigure(const Comparison& c, bool paper, const TumblerInfo& run, const PaperValues& pv) {
  const SideAnalysis* sides[] = {&c.experiment, &c.simulation};
  json band;
  for (const SideAnalysis* s : sides) {
    if (!s->band.empty()) band[s->role] = Band(*s);
  }
  if (!band.empty()) {
    json replicas = json::array();
    for (const SideAnalysis& r : c.replicas) {
      if (!r.band.empty()) replicas.push_back(Band(r));
    }
    if (!replicas.empty()) band["replicas"] = replicas;
    for (const SideAnalysis* s : {&c.simulation, &c.experiment}) {
      if (s->tumbler.band_z1 != s->tumbler.band_z2) {
        band["initial_cm"] = {s->tumbler.band_z1 * kCm, s->tumbler.band_z2 * kCm};
        break;
      }
    }
    // The paper's band centres are lengths in its 14 cm tumbler: drawn only for that diameter.
    const std::vector<std::string> diff = ConditionDifferences(pv.band.conditions, run);
    bool same_size = run.known;
    for (const std::string& d : diff) same_size = same_size && d.rfind("D ", 0) != 0 && d.rfind("shape", 0) != 0;
    if (paper && same_size) {
      json series = PaperSeries(pv.band.conditions, pv.band.source, run);
      json cm = json::array();
      for (double v : pv.band.center) cm.push_back(v * kCm);
      series["rotations"] = pv.band.rotations;
      series["center_cm"] = cm;
      band["paper"] = series;
    }
  }
  return band;
}

// The section band edges of each side.
json SectionsFigure(const Comparison& c) {
  const SideAnalysis* sides[] = {&c.experiment, &c.simulation};
  json sections;
  for (const SideAnalysis* s : sides) {
    if (!s->sections.empty() || !s->section_images.empty()) sections[s->role] = Sections(*s);
  }

  return sections;
}

// Dynamic angle of repose: each run's mean with its 95 % interval (1.96 SE), the paper's 23 deg.
json ReposeFigure(const Comparison& c, bool paper, const TumblerInfo& run, const PaperValues& pv) {
  json repose = json::array();
  auto add_repose = [&repose](const SideAnalysis& s) {
    if (!s.repose) return;
    repose.push_back({{"label", SideLabel(s)},
                      {"role", s.role},
                      {"mean_deg", s.repose->mean_deg},
                      {"ci_deg", Num(1.96 * s.repose->se_deg)},
                      {"frames", s.repose->frames}});
  };
  add_repose(c.experiment);
  add_repose(c.simulation);
  for (const SideAnalysis& r : c.replicas) add_repose(r);
  if (repose.empty()) return json();
  json r = {{"runs", repose}};
  if (paper) {
    json series = PaperSeries(pv.repose.conditions, pv.repose.source, run);
    series["value_deg"] = pv.repose.value;
    r["paper"] = series;
  }
  return r;
}

// Residence times vs rotation speed with Table II.
json ResidenceFigure(const Comparison& c, bool paper, const TumblerInfo& run, const PaperValues& pv) {
  const SideAnalysis* sides[] = {&c.experiment, &c.simulation};
  json residence;
  for (const SideAnalysis* s : sides) {
    if (!s->residence || !(s->tumbler.rpm > 0)) continue;
    const ResidenceStats& r = *s->residence;
    residence[s->role] = {{"label", SideLabel(*s)},  {"rpm", s->tumbler.rpm},        {"tau", r.tau_mean},
                          {"tau_sd", Num(r.tau_sd)}, {"tau_fl", Num(r.tau_fl_mean)}, {"tau_fl_sd", Num(r.tau_fl_sd)},
                          {"passes", r.passes}};
  }
  if (!residence.empty()) {
    if (paper) {
      json series = PaperSeries(pv.residence_conditions, pv.residence_source, run, true);
      json rows = json::array();
      for (const PaperResidenceRow& p : pv.residence) {
        rows.push_back({{"method", p.method},
                        {"rpm", p.rpm},
                        {"rough_wall", p.rough_wall},
                        {"tau", p.tau},
                        {"tau_sd", p.tau_sd},
                        {"tau_fl", p.tau_fl},
                        {"tau_fl_sd", p.tau_fl_sd}});
      }
      series["rows"] = rows;
      residence["paper"] = series;
    }
  }

  return residence;
}

// The seed spread: replica - simulation next to simulation - experiment.
json SpreadFigure(const Comparison& c) {
  json spread;
  if (c.spread) {
    for (const SpreadFamily& f : c.spread->families) {
      if (f.family == "repose") continue;  // drawn in the repose figure
      const double scale = f.family == "band" ? kCm : 1.0;
      json x = json::array(), es = json::array(), eu = json::array();
      json ss = json::array(), su = json::array();
      for (std::size_t k = 0; k < c.replicas.size(); ++k) {
        ss.push_back(json::array());
        su.push_back(json::array());
      }
      for (const SpreadRow& row : c.spread->rows) {
        if (row.family != f.family) continue;
        x.push_back(row.x);
        es.push_back(Num(row.exp_sim * scale));
        eu.push_back(Num(row.exp_sim_u * scale));
        for (std::size_t k = 0; k < c.replicas.size(); ++k) {
          ss[k].push_back(Num(row.sim_sim[k] * scale));
          su[k].push_back(Num(row.sim_sim_u[k] * scale));
        }
      }
      json labels = json::array();
      for (const SideAnalysis& r : c.replicas) labels.push_back(SideLabel(r));
      spread[f.family] = {{"x", x},
                          {"exp_sim", es},
                          {"exp_sim_u", eu},
                          {"sim_sim", ss},
                          {"sim_sim_u", su},
                          {"replica_labels", labels},
                          {"chance_ratio", Num(f.chance_ratio)},
                          {"inflation", f.inflation},
                          {"z", c.agreement_quantile}};
    }
  }
  return spread;
}

// One figure per accuracy knob of the benchmark files.
json KnobFigures(const std::vector<BenchResults>& bench) {
  json knobs = json::array();
  std::size_t k = 0;
  for (const BenchResults& b : bench) {
    for (const Knob& knob : b.knobs) {
      ++k;
      if (knob.rows.empty()) continue;
      knobs.push_back(KnobJson(knob, b, KnobFigureName(k, b.benchmark, knob.key)));
    }
  }
  return knobs;
}

}  // namespace

namespace {

// The mean trajectory of each side that has one: positions in cm, time in rotations, the passes.
json TrajectoryFigure(const Comparison& c) {
  json out;
  for (const SideAnalysis* s : {&c.experiment, &c.simulation}) {
    if (!s->trajectory) continue;
    const TrajectoryPath& p = *s->trajectory;
    const double period = s->tumbler.rpm > 0.0 ? 60.0 / s->tumbler.rpm : 0.0;
    auto cm = [](const std::vector<double>& v) {
      json a = json::array();
      for (double x : v) a.push_back(Num(100.0 * x));
      return a;
    };
    auto rotations = [period](const std::vector<double>& v) {
      json a = json::array();
      for (double t : v) a.push_back(period > 0.0 ? Num(t / period) : json(nullptr));
      return a;
    };
    out[s->role] = {{"label", SideLabel(*s)},
                    {"x_cm", cm(p.x)},
                    {"y_cm", cm(p.y)},
                    {"z_cm", cm(p.z)},
                    {"rotations", rotations(p.t)},
                    {"pass_rotations", rotations(p.pass_t)},
                    {"passes", p.pass_t.size()},
                    {"start", p.start}};
  }
  return out;
}

}  // namespace

std::string FigureDataJson(const Comparison& c, const std::vector<BenchResults>& bench, bool paper) {
  json j;
  j["version"] = 1;
  const TumblerInfo& run = c.simulation.tumbler.known ? c.simulation.tumbler : c.experiment.tumbler;
  const PaperValues& pv = Paper();
  auto add = [&j](const char* key, json v) {
    if (!v.is_null() && !v.empty()) j[key] = std::move(v);
  };
  add("drift", DriftFigure(c, paper, run, pv));
  add("master", MasterFigure(c));
  add("band", BandFigure(c, paper, run, pv));
  add("sections", SectionsFigure(c));
  add("repose", ReposeFigure(c, paper, run, pv));
  add("residence", ResidenceFigure(c, paper, run, pv));
  add("spread", SpreadFigure(c));
  add("trajectory", TrajectoryFigure(c));
  add("knobs", KnobFigures(bench));
  return j.dump(1);
}

}  // namespace tumbler::report
