// The JSON that report/figures.py draws from (every number computed here, on the C++ side).
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "tumbler/report/report.h"

namespace tumbler::report {
namespace {

using nlohmann::json;

constexpr double kCm = 100.0;  // m -> cm

// "Experiment (tracks.h5)", or "Experiment (tracks.h5 + 2 more)" for a side of several files.
std::string SideLabel(const SideAnalysis& s) {
  std::string files = s.path.filename().string();
  if (s.paths.size() > 1) files += " + " + std::to_string(s.paths.size() - 1) + " more";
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
  return {{"label", SideLabel(s)}, {"x", m.x},         {"y", m.y},
          {"ci_half", m.ci_half},  {"fit_x", m.fit_x}, {"fit_y", m.fit_y},
          {"z_max_over_w", m.z_max_over_w}, {"dz_max_over_d", m.dz_max_over_d}};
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
  j["image"] = s.section_images.empty() ? json(nullptr)
                                        : json(std::filesystem::absolute(s.section_images.front()).string());
  return j;
}

}  // namespace

std::string FigureDataJson(const Comparison& c, const BenchResults* bench) {
  json j;
  j["version"] = 1;
  const SideAnalysis* sides[] = {&c.experiment, &c.simulation};

  json drift;
  for (const SideAnalysis* s : sides) {
    if (!s->z_over_w.empty()) drift[s->role] = Drift(*s, c.options.max_points);
  }
  if (!drift.empty()) {
    // Axial distance to the edges of the free surface bounds a displacement: -1 <= z/w + dz/w <= 1.
    const TumblerInfo& g = c.simulation.tumbler.known ? c.simulation.tumbler : c.experiment.tumbler;
    if (g.known && g.particle_diameter > 0.0) {
      const double k = g.half_width / g.particle_diameter;
      drift["bounds"] = {{"x", {-1.0, 1.0}}, {"upper", {2.0 * k, 0.0}}, {"lower", {0.0, -2.0 * k}}};
    }
    j["drift"] = drift;
  }

  json master;
  for (const SideAnalysis* s : sides) {
    if (s->master.ok) master[s->role] = Master(*s);
  }
  if (!master.empty()) j["master"] = master;

  json band;
  for (const SideAnalysis* s : sides) {
    if (!s->band.empty()) band[s->role] = Band(*s);
  }
  if (!band.empty()) {
    for (const SideAnalysis* s : {&c.simulation, &c.experiment}) {
      if (s->tumbler.band_z1 != s->tumbler.band_z2) {
        band["initial_cm"] = {s->tumbler.band_z1 * kCm, s->tumbler.band_z2 * kCm};
        break;
      }
    }
    j["band"] = band;
  }

  json sections;
  for (const SideAnalysis* s : sides) {
    if (!s->sections.empty() || !s->section_images.empty()) sections[s->role] = Sections(*s);
  }
  if (!sections.empty()) j["sections"] = sections;

  if (bench != nullptr && !bench->rows.empty()) {
    json rows = json::array();
    for (const BenchRow& r : bench->rows) {
      rows.push_back({{"name", r.name},
                      {"time_s", std::isfinite(r.time_s) ? json(r.time_s) : json(nullptr)},
                      {"error", std::isfinite(r.error) ? json(r.error) : json(nullptr)},
                      {"error_label", r.error_label}});
    }
    j["bench"] = {{"rows", rows}};
  }
  return j.dump(1);
}

}  // namespace tumbler::report
