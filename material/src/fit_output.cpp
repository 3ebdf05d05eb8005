#include "tumbler/material/fit_output.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "tumbler/core/markup.h"

namespace tumbler::material {
namespace {

nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// Viridis-like ramp from dark blue (low chi2) to yellow (high), on log(1 + chi2 - min).
std::string Colour(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const double r = 68 + t * (253 - 68), g = 1 + t * (231 - 1),
               b = 84 + (t < 0.5 ? t * 2 * (140 - 84) : (1 - t) * 2 * (140 - 84) - (t - 0.5) * 2 * 50);
  return fmt::format("rgb({},{},{})", static_cast<int>(r), static_cast<int>(g), static_cast<int>(std::max(b, 30.0)));
}

constexpr double kW = 520, kH = 400, kL = 70, kB = 50, kT = 20, kR = 20;

double Px(double v, double lo, double hi) { return kL + (v - lo) / (hi - lo) * (kW - kL - kR); }
double Py(double v, double lo, double hi) { return kH - kB - (v - lo) / (hi - lo) * (kH - kB - kT); }

std::string Axes(const std::string& xlabel, const std::string& ylabel, double x0, double x1, double y0, double y1) {
  std::string s = fmt::format(R"(<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="black"/>)", kL, kT,
                              kW - kL - kR, kH - kB - kT);
  for (int i = 0; i <= 4; ++i) {
    const double xv = x0 + (x1 - x0) * i / 4, yv = y0 + (y1 - y0) * i / 4;
    s += fmt::format(R"(<text x="{:.1f}" y="{}" font-size="11" text-anchor="middle">{:.3g}</text>)", Px(xv, x0, x1),
                     kH - kB + 15, xv);
    s += fmt::format(R"(<text x="{}" y="{:.1f}" font-size="11" text-anchor="end">{:.3g}</text>)", kL - 5,
                     Py(yv, y0, y1) + 4, yv);
  }
  s += fmt::format(R"(<text x="{}" y="{}" font-size="13" text-anchor="middle">{}</text>)", (kL + kW - kR) / 2, kH - 10,
                   EscapeMarkup(xlabel));
  s += fmt::format(
      R"svg(<text x="15" y="{}" font-size="13" text-anchor="middle" transform="rotate(-90 15 {})">{}</text>)svg",
      (kT + kH - kB) / 2, (kT + kH - kB) / 2, EscapeMarkup(ylabel));
  return s;
}

std::string LandscapeSvg(const FitMaterialResult& r) {
  const Landscape& l = r.estimate.landscape;
  if (l.chi2.empty()) return "";
  const ParameterEstimate& p0 = r.estimate.parameters[0];
  std::string s = fmt::format(R"(<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}">)", kW, kH);
  const double cmin = r.estimate.chi2_min;
  if (l.y.empty()) {  // one parameter: chi2 curve
    double cmax = cmin + 4 * r.estimate.threshold;
    for (double c : l.chi2) cmax = std::max(cmax, std::min(c, cmin + 50 * r.estimate.threshold));
    std::string path;
    for (std::size_t i = 0; i < l.x.size(); ++i)
      path += fmt::format("{}{:.1f},{:.1f}", i ? " L" : "M", Px(l.x[i], p0.lo, p0.hi),
                          Py(std::min(l.chi2[i], cmax), cmin, cmax));
    s += fmt::format(R"(<path d="{}" fill="none" stroke="navy" stroke-width="2"/>)", path);
    const double yl = Py(cmin + r.estimate.threshold, cmin, cmax);
    s += fmt::format(R"(<line x1="{}" x2="{}" y1="{:.1f}" y2="{:.1f}" stroke="gray" stroke-dasharray="4"/>)", kL,
                     kW - kR, yl, yl);
    s += fmt::format(R"(<rect x="{:.1f}" y="{}" width="{:.1f}" height="{}" fill="orange" opacity="0.25"/>)",
                     Px(p0.interval_lo, p0.lo, p0.hi), kT,
                     Px(p0.interval_hi, p0.lo, p0.hi) - Px(p0.interval_lo, p0.lo, p0.hi), kH - kB - kT);
    for (const Evaluation& ev : r.evaluations)
      s += fmt::format(R"(<line x1="{0:.1f}" x2="{0:.1f}" y1="{1}" y2="{2}" stroke="black"/>)",
                       Px(ev.values[0], p0.lo, p0.hi), kH - kB, kH - kB - 8);
    s += Axes(p0.key, "chi2 (surrogate)", p0.lo, p0.hi, cmin, cmax);
  } else {
    const ParameterEstimate& p1 = r.estimate.parameters[1];
    const std::size_t nx = l.x.size(), ny = l.y.size();
    const double scale = std::log1p(20 * r.estimate.threshold);
    const double cw = (kW - kL - kR) / nx + 0.5, ch = (kH - kB - kT) / ny + 0.5;
    for (std::size_t iy = 0; iy < ny; iy += 2)
      for (std::size_t ix = 0; ix < nx; ix += 2)
        s += fmt::format(R"(<rect x="{:.1f}" y="{:.1f}" width="{:.1f}" height="{:.1f}" fill="{}"/>)",
                         Px(l.x[ix], p0.lo, p0.hi) - cw, Py(l.y[iy], p1.lo, p1.hi) - ch, 2 * cw + 0.5, 2 * ch + 0.5,
                         Colour(std::log1p(l.chi2[iy * nx + ix] - cmin) / scale));
    // the confidence region's edge: cells just inside the threshold next to one outside
    const double level = cmin + r.estimate.threshold;
    for (std::size_t iy = 1; iy + 1 < ny; ++iy)
      for (std::size_t ix = 1; ix + 1 < nx; ++ix) {
        const bool in = l.chi2[iy * nx + ix] <= level;
        const bool edge = in && (l.chi2[iy * nx + ix - 1] > level || l.chi2[iy * nx + ix + 1] > level ||
                                 l.chi2[(iy - 1) * nx + ix] > level || l.chi2[(iy + 1) * nx + ix] > level);
        if (edge)
          s += fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="1" fill="white"/>)", Px(l.x[ix], p0.lo, p0.hi),
                           Py(l.y[iy], p1.lo, p1.hi));
      }
    for (const Evaluation& ev : r.evaluations)
      s += fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="4" fill="none" stroke="black"/>)",
                       Px(ev.values[0], p0.lo, p0.hi), Py(ev.values[1], p1.lo, p1.hi));
    if (p0.identifiable && p1.identifiable)
      s += fmt::format(
          R"(<path d="M{0:.1f},{1:.1f} L{2:.1f},{1:.1f} M{3:.1f},{4:.1f} L{3:.1f},{5:.1f}" stroke="red" stroke-width="2"/>)",
          Px(p0.interval_lo, p0.lo, p0.hi), Py(p1.value, p1.lo, p1.hi), Px(p0.interval_hi, p0.lo, p0.hi),
          Px(p0.value, p0.lo, p0.hi), Py(p1.interval_lo, p1.lo, p1.hi), Py(p1.interval_hi, p1.lo, p1.hi));
    s += Axes(p0.key, p1.key, p0.lo, p0.hi, p1.lo, p1.hi);
  }
  return s + "</svg>";
}

}  // namespace

nlohmann::json FitJson(const FitMaterialResult& r) {
  const Estimate& e = r.estimate;
  nlohmann::json j;
  j["experiment"] = r.experiment;
  j["scene"] = r.scene;
  j["tumbler"] = r.tumbler;
  j["ok"] = e.ok;
  if (!e.ok) j["failure"] = e.failure;
  j["confidence"] = r.confidence;
  nlohmann::json params = nlohmann::json::object();
  for (const ParameterEstimate& p : e.parameters)
    params[p.key] = {{"value", Number(p.value)},
                     {"interval", {Number(p.interval_lo), Number(p.interval_hi)}},
                     {"profile_interval", {Number(p.profile_lo), Number(p.profile_hi)}},
                     {"bootstrap_interval", {Number(p.bootstrap_lo), Number(p.bootstrap_hi)}},
                     {"standard_error", Number(p.standard_error)},
                     {"identifiable", p.identifiable},
                     {"range", {p.lo, p.hi}},
                     {"clipped", {p.clipped_lo, p.clipped_hi}},
                     {"note", p.note}};
  j["parameters"] = params;
  nlohmann::json keys = nlohmann::json::array(), matrix = nlohmann::json::array();
  for (const ParameterEstimate& p : e.parameters) keys.push_back(p.key);
  for (const auto& row : e.correlation) {
    nlohmann::json jr = nlohmann::json::array();
    for (double v : row) jr.push_back(Number(v));
    matrix.push_back(jr);
  }
  j["correlation"] = {{"keys", keys}, {"matrix", matrix}};
  j["flat_directions"] = e.flat_directions;
  j["chi2_min"] = e.chi2_min;
  j["dof"] = e.dof;
  j["scale2"] = e.scale2;
  j["threshold"] = e.threshold;
  nlohmann::json obs = nlohmann::json::array();
  for (const ObservableEstimate& o : e.observables)
    obs.push_back({{"key", o.key},
                   {"family", o.family},
                   {"unit", o.unit},
                   {"experiment", Number(o.experiment)},
                   {"experiment_se", Number(o.experiment_se)},
                   {"noise_sd", Number(o.noise_sd)},
                   {"uncertainty", Number(o.uncertainty)},
                   {"fitted", Number(o.fitted)},
                   {"pull", Number(o.pull)},
                   {"sensitivity", Number(o.sensitivity)}});
  j["observables"] = obs;
  nlohmann::json evs = nlohmann::json::array();
  for (const Evaluation& ev : r.evaluations) {
    nlohmann::json je;
    for (std::size_t i = 0; i < r.vary.size(); ++i) je[r.vary[i].key] = ev.values[i];
    je["misfit"] = Number(ev.misfit);
    je["cpu_seconds"] = ev.cpu_seconds;
    je["wall_seconds"] = ev.wall_seconds;
    je["cached"] = ev.cached;
    je["run"] = ev.run.string();
    nlohmann::json sim = nlohmann::json::object();
    for (std::size_t i = 0; i < r.observable_keys.size() && i < ev.simulated.size(); ++i)
      sim[r.observable_keys[i]] = Number(ev.simulated[i]);
    je["simulated"] = sim;
    evs.push_back(je);
  }
  j["evaluations"] = evs;
  j["levels"] = r.levels;
  j["rotations_per_run"] = r.rotations;
  j["cpu_seconds"] = r.cpu_seconds;
  j["method"] = r.description;
  j["design"] = MethodName(r.method);
  if (r.search) {
    nlohmann::json best;
    for (std::size_t i = 0; i < r.vary.size(); ++i) best[r.vary[i].key] = Number(r.search->best[i]);
    j["search"] = {{"best", best}, {"best_misfit", Number(r.search->best_misfit)}, {"stop", r.search->stop}};
  }
  j["warnings"] = r.warnings;
  return j;
}

std::string FitReportHtml(const FitMaterialResult& r) {
  const Estimate& e = r.estimate;
  std::string h =
      "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>tumbler fit-material</title>"
      "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto}table{border-collapse:collapse}"
      "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}</style></head><body>";
  h += fmt::format("<h1>Material fit</h1><p>Experiment: {}<br>Scene: {} ({})<br>{}</p>",
                   EscapeMarkup(fmt::format("{}", fmt::join(r.experiment, ", "))), EscapeMarkup(r.scene),
                   EscapeMarkup(r.tumbler), EscapeMarkup(r.description));
  if (!e.ok) h += fmt::format("<p><b>No fit:</b> {}</p>", EscapeMarkup(e.failure));
  h += "<h2>Fitted values</h2><table><tr><th>parameter</th><th>value</th><th>interval</th><th>range</th>"
       "<th>note</th></tr>";
  for (const ParameterEstimate& p : e.parameters)
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>[{:.3g}, {:.3g}]</td><td>[{:g}, {:g}]</td><td>{}</td></tr>",
                     EscapeMarkup(p.key), p.identifiable ? fmt::format("{:.3g}", p.value) : "not identifiable",
                     p.interval_lo, p.interval_hi, p.lo, p.hi, EscapeMarkup(p.note));
  h += "</table>";
  if (r.search) {
    std::string best;
    for (std::size_t i = 0; i < r.vary.size(); ++i)
      best += fmt::format("{}{} = {:.3g}", i ? ", " : "", r.vary[i].key, r.search->best[i]);
    h += fmt::format(
        "<p>The optimiser's own answer, the run with the lowest misfit: {} (misfit {:.3g}; it stopped "
        "because {}). It has no interval: the table above is the surrogate's estimate from all its runs.</p>",
        EscapeMarkup(best), r.search->best_misfit, EscapeMarkup(r.search->stop));
  }
  h += fmt::format("<p>chi2_min = {:.3g} with {} degrees of freedom; S^2 = {:.3g}; interval threshold {:.3g}.</p>",
                   e.chi2_min, e.dof, e.scale2, e.threshold);
  for (const std::string& f : e.flat_directions) h += fmt::format("<p>Flat direction: {}</p>", EscapeMarkup(f));
  h += "<h2>Misfit landscape</h2>" + LandscapeSvg(r) +
       "<p>Colour: chi2 of the surrogate (dark: low). Circles: the design's runs; white dots: the edge of the "
       "confidence region; red: the fit and its intervals.</p>";
  h += "<h2>Observables</h2><table><tr><th>observable</th><th>experiment</th><th>uncertainty</th><th>run scatter</th>"
       "<th>fitted</th><th>pull</th></tr>";
  for (const ObservableEstimate& o : e.observables)
    h += fmt::format(
        "<tr><td>{}</td><td>{:.4g} {}</td><td>{:.3g}</td><td>{:.3g}</td><td>{:.4g}</td><td>{:.2f}</td></tr>",
        EscapeMarkup(o.key), o.experiment, EscapeMarkup(o.unit), o.uncertainty, o.noise_sd, o.fitted, o.pull);
  h += "</table><h2>Runs</h2><table><tr>";
  for (const VaryRange& v : r.vary) h += "<th>" + EscapeMarkup(v.key) + "</th>";
  h += "<th>misfit</th><th>CPU s</th><th>cached</th></tr>";
  for (const Evaluation& ev : r.evaluations) {
    h += "<tr>";
    for (double v : ev.values) h += fmt::format("<td>{:.4g}</td>", v);
    h += fmt::format("<td>{:.3g}</td><td>{:.0f}</td><td>{}</td></tr>", ev.misfit, ev.cpu_seconds,
                     ev.cached ? "yes" : "no");
  }
  h += "</table>";
  for (const std::string& w : r.warnings) h += "<p>Note: " + EscapeMarkup(w) + "</p>";
  return h + "</body></html>\n";
}

}  // namespace tumbler::material
