// The HTML report: figures (matplotlib via /usr/bin/python3), tables with the numbers, /meta of
// both sides; one self-contained file written atomically, figures beside it.
#include "tumbler/report/report.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include <fcntl.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"
#include "tumbler/core/markup.h"
#include "tumbler/core/version.h"
#include "tumbler/report/paper.h"

extern char** environ;

namespace tumbler::report {
namespace {

// The side's files, "a.h5, b.h5", named relative to the report.
std::string Files(const SideAnalysis& side, const PathNamer& namer) {
  if (side.paths.empty()) return namer.Name(side.path);
  std::string out;
  for (const auto& p : side.paths) out += (out.empty() ? "" : ", ") + namer.Name(p);
  return out;
}

namespace fs = std::filesystem;
using nlohmann::json;

std::string Slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Removes a folder tree when it goes out of scope (and when a signal stops the command).
struct ScopedDir {
  explicit ScopedDir(fs::path p) : path(std::move(p)), registered(path) {}
  fs::path path;
  ScopedTemporary registered;
  ~ScopedDir() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
};

// Runs argv with stdout+stderr to `log`; returns the exit status (-1 when it could not start).
int Run(const std::vector<std::string>& args, const fs::path& log, const std::vector<std::string>& extra_env) {
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv(*e);
    // The interpreter must see Debian's own modules, not a PATH python's.
    if (kv.rfind("PYTHONPATH=", 0) == 0 || kv.rfind("PYTHONHOME=", 0) == 0 || kv.rfind("MPLBACKEND=", 0) == 0 ||
        kv.rfind("MPLCONFIGDIR=", 0) == 0) {
      continue;
    }
    env.push_back(kv);
  }
  env.insert(env.end(), extra_env.begin(), extra_env.end());
  std::vector<char*> argv, envp;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addclose(&actions, 0);
  // The child starts with the stop signals unblocked (this process blocks them for its clean-up
  // thread, cleanup.h), and is stopped with us if a signal stops us.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  const sigset_t mask = ChildSignalMask();
  posix_spawnattr_setsigmask(&attr, &mask);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  // Started under the clean-up registry's lock (cleanup.h): a stop signal that arrives meanwhile
  // stops the child too.
  const ScopedChild child([&] {
    pid_t started = 0;
    return posix_spawn(&started, argv[0], &actions, &attr, argv.data(), envp.data()) == 0 ? started : pid_t{0};
  });
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (child.pid() <= 0) return -1;
  const pid_t pid = child.pid();
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// ---- formatting ---------------------------------------------------------------------------

std::string Num(double v, const char* spec = "{:.3g}") {
  if (!std::isfinite(v)) return "&ndash;";
  return fmt::format(fmt::runtime(spec), v);
}
std::string PlusMinus(double v, double e, const char* spec = "{:.3f}") {
  if (!std::isfinite(e)) return Num(v, spec);
  return Num(v, spec) + " &plusmn; " + Num(e, spec);
}
std::string Cm(double m) { return Num(m * 100.0, "{:.3f}"); }

std::string Verdict(bool agree) { return agree ? "<td class=\"ok\">agree</td>" : "<td class=\"bad\">differ</td>"; }

struct Figure {
  std::string name, caption, png_base64, png_file, pdf_file;
};

class Page {
 public:
  Page(const Comparison& c, const ReportOptions& o, const std::vector<BenchResults>& bench,
       std::map<std::string, Figure> figures, std::vector<std::string> figure_problems, std::string figures_rel,
       PathNamer namer)
      : c_(c),
        o_(o),
        bench_(bench),
        figures_(std::move(figures)),
        figure_problems_(std::move(figure_problems)),
        rel_(std::move(figures_rel)),
        namer_(std::move(namer)) {}

  std::string Html() {
    Head();
    SummarySection();
    DriftSection();
    MasterSection();
    BandSection();
    SectionsSection();
    ResidenceSection();
    ReposeSection();
    TrajectorySection();
    SpreadSection();
    PaperSection();
    BenchSection();
    InputsSection();
    Tail();
    return h_.str();
  }

 private:
  void Head() {
    h_ << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       << "<title>" << EscapeMarkup(o_.title) << "</title>\n<style>\n"
       << kCss << "</style>\n"
       << "</head>\n<body data-images=\"pending\">\n<main>\n"
       << "<h1>" << EscapeMarkup(o_.title) << "</h1>\n"
       << "<p class=\"files\">Experiment: <code>" << EscapeMarkup(Files(c_.experiment, namer_))
       << "</code><br>Simulation: <code>" << EscapeMarkup(Files(c_.simulation, namer_)) << "</code>";
    if (!c_.replicas.empty()) {
      std::string r;
      for (const SideAnalysis& x : c_.replicas) {
        r += (r.empty() ? "" : ", ") + Files(x, namer_) + (x.seed.empty() ? "" : " (seed " + x.seed + ")");
      }
      h_ << "<br>Seed replicas of the simulation: <code>" << EscapeMarkup(r) << "</code>";
    }
    h_ << "<br>Written by tumbler " << EscapeMarkup(kVersion)
       << ". Lengths in the paper's units (cm, particle diameters <i>d</i>, free-surface half "
          "width <i>w</i>); every file holds SI.</p>\n"
       << "<nav><a href=\"#summary\">Summary</a> &middot; <a href=\"#drift\">Axial drift</a> "
          "&middot; <a href=\"#master\">Master curves</a> &middot; <a href=\"#band\">Band "
          "centre</a> &middot; <a href=\"#sections\">Cross sections</a> &middot; <a "
          "href=\"#residence\">Residence times</a> &middot; <a href=\"#repose\">Angle of "
          "repose</a> &middot; <a href=\"#trajectory\">Mean trajectory</a> &middot; <a "
          "href=\"#spread\">Seed spread</a> &middot; <a "
          "href=\"#paper\">Paper values</a> &middot; <a href=\"#bench\">Benchmarks</a> "
          "&middot; <a href=\"#inputs\">Inputs</a></nav>\n";
  }

  void SummarySection() {
    h_ << "<section id=\"summary\"><h2>Summary</h2>\n<p class=\"summary\">" << EscapeMarkup(namer_.Scrub(c_.summary))
       << "</p>\n";
    if (!c_.same_tumbler) {
      h_ << "<p class=\"alert\">The two files describe <b>different tumblers</b>: "
         << EscapeMarkup(c_.experiment.tumbler.Describe()) << " vs " << EscapeMarkup(c_.simulation.tumbler.Describe())
         << ". The drift is compared in normalised units only.</p>\n";
    }
    h_ << fmt::format(
        "<p>Agreement criterion: a bin (or value) agrees when |simulation &minus; experiment| "
        "&le; {:.2f} &times; the combined standard uncertainty &radic;(SE<sub>exp</sub><sup>2</sup> "
        "+ SE<sub>sim</sub><sup>2</sup>), the two-sided {} % normal quantile.</p>\n",
        c_.agreement_quantile, static_cast<int>(std::lround(c_.options.confidence * 100)));
    if (c_.spread) {
      h_ << "<p>With seed replicas, each family of values also gets a verdict <b>with the "
            "null</b>: two runs of the same scene with different seeds differ by R times their "
            "combined uncertainty on average (R, the chance ratio, = &radic;mean((replica "
            "&minus; simulation)<sup>2</sup>/u<sup>2</sup>)), so an experiment&ndash;simulation "
            "difference agrees with the null when it is within "
         << Num(c_.agreement_quantile, "{:.2f}")
         << " &times; max(1, R) &times; its combined uncertainty (<a href=\"#spread\">Seed "
            "spread</a>).</p>\n";
    }
    List("Warnings", c_.warnings, "warn");
    std::vector<std::string> missing = c_.missing;
    missing.insert(missing.end(), figure_problems_.begin(), figure_problems_.end());
    if (missing.empty()) {
      h_ << "<p>Nothing is missing: every section below has data from both sides.</p>\n";
    } else {
      List("What is missing", missing, "missing");
    }
    h_ << "</section>\n";
  }

  void List(const char* title, const std::vector<std::string>& items, const char* cls) {
    if (items.empty()) return;
    h_ << "<h3>" << title << "</h3>\n<ul class=\"" << cls << "\">\n";
    for (const auto& i : items) h_ << "<li>" << EscapeMarkup(namer_.Scrub(i)) << "</li>\n";
    h_ << "</ul>\n";
  }

  void Fig(const std::string& name, const std::string& what) {
    auto it = figures_.find(name);
    if (it == figures_.end()) {
      h_ << "<p class=\"nofig\">Figure &ldquo;" << EscapeMarkup(what)
         << "&rdquo; not available (no data on either side, or not drawn: see Summary).</p>\n";
      return;
    }
    const Figure& f = it->second;
    h_ << "<figure><img id=\"fig-" << f.name << "\" class=\"figure\" alt=\"" << EscapeMarkup(f.caption)
       << "\" src=\"data:image/png;base64," << f.png_base64 << "\">\n<figcaption>" << EscapeMarkup(f.caption)
       << " <span class=\"dl\">Files: <a href=\"" << EscapeMarkup(rel_ + "/" + f.pdf_file) << "\">PDF</a>, <a href=\""
       << EscapeMarkup(rel_ + "/" + f.png_file) << "\">PNG</a></span></figcaption></figure>\n";
  }

  void DriftSection() {
    h_ << "<section id=\"drift\"><h2>Axial drift per pass (paper Fig. 8a)</h2>\n";
    h_ << fmt::format(
        "<p>&Delta;z/d vs z/w; bins of {} d (width {} in z/w), means with {} % "
        "confidence intervals (Student t); a weighted polynomial of degree {} with "
        "sampling weights N/n; lack-of-fit F-test at the {} % level.</p>\n",
        Num(c_.options.bin_width_d), Num(c_.bin_width_over_w, "{:.4f}"), Num(c_.options.confidence * 100, "{:.0f}"),
        c_.options.fit_degree, Num(c_.options.lack_of_fit_alpha * 100, "{:.3g}"));
    Fig("drift", "axial drift per pass");
    h_ << "<h3>Weighted fit and lack-of-fit F-test</h3>\n<table>\n<tr><th>side</th><th>passes</th>"
          "<th>bins</th><th>coefficients c<sub>0</sub>, c<sub>1</sub>, &hellip; (&Delta;z/d = "
          "&Sigma; c<sub>k</sub> (z/w)<sup>k</sup>)</th><th>F (df<sub>LOF</sub>, "
          "df<sub>PE</sub>)</th><th>p</th><th>decision</th></tr>\n";
    for (const SideAnalysis* s : {&c_.experiment, &c_.simulation}) {
      h_ << "<tr><td>" << s->role << "</td><td class=\"n\">" << s->z_over_w.size() << "</td><td class=\"n\">"
         << s->bins.size() << "</td>";
      if (!s->fit.ok) {
        h_ << "<td colspan=\"4\" class=\"missing\">" << EscapeMarkup(s->fit.note.empty() ? "no data" : s->fit.note)
           << "</td></tr>\n";
        continue;
      }
      std::string coef;
      for (std::size_t k = 0; k < s->fit.coefficients.size(); ++k) {
        coef += (k ? ", " : "") + Num(s->fit.coefficients[k], "{:.4g}");
      }
      h_ << "<td>" << coef << "</td><td class=\"n\">" << Num(s->fit.f_statistic) << " (" << s->fit.df_lack_of_fit
         << ", " << s->fit.df_pure_error << ")</td><td class=\"n\">" << Num(s->fit.p_value) << "</td>"
         << (s->fit.accepted ? "<td class=\"ok\">accepted</td>" : "<td class=\"bad\">rejected</td>") << "</tr>\n";
    }
    h_ << "</table>\n";

    h_ << "<h3>Bin by bin</h3>\n";
    if (c_.bins.empty()) {
      h_ << "<p class=\"missing\">No bin has at least " << c_.options.min_bin_count
         << " passes on both sides: nothing to compare bin by bin.</p>\n";
    } else {
      const SpreadFamily* null = c_.spread ? c_.spread->Find("drift") : nullptr;
      const bool with_null = null != nullptr && null->pairs > 0;
      h_ << fmt::format("<p><b>{} of {} bins agree.</b>", c_.bins_agree, c_.bins.size());
      if (with_null) {
        h_ << fmt::format(" With the seed null (chance ratio R = {}): <b>{} of {}</b>.",
                          Num(null->chance_ratio, "{:.2f}"), null->agree_null, null->compared);
      }
      h_ << "</p>\n";
      h_ << "<table>\n<tr><th>z/w</th><th>n<sub>exp</sub></th><th>&Delta;z/d exp &plusmn; "
            "SE</th><th>n<sub>sim</sub></th><th>&Delta;z/d sim &plusmn; SE</th><th>difference "
            "sim&minus;exp</th><th>combined SE</th><th>|diff|/SE</th><th>verdict</th>"
         << (with_null ? "<th>with the null</th>" : "") << "</tr>\n";
      for (const BinComparison& b : c_.bins) {
        h_ << "<tr><td>" << Num(b.lo, "{:.3f}") << " &hellip; " << Num(b.hi, "{:.3f}") << "</td><td class=\"n\">"
           << b.n_experiment << "</td><td class=\"n\">" << PlusMinus(b.mean_experiment, b.se_experiment)
           << "</td><td class=\"n\">" << b.n_simulation << "</td><td class=\"n\">"
           << PlusMinus(b.mean_simulation, b.se_simulation) << "</td><td class=\"n\">" << Num(b.difference, "{:+.3f}")
           << "</td><td class=\"n\">" << Num(b.combined_se, "{:.3f}") << "</td><td class=\"n\">"
           << Num(b.score, "{:.2f}") << "</td>" << Verdict(b.agree) << (with_null ? Verdict(b.agree_null) : "")
           << "</tr>\n";
      }
      h_ << "</table>\n";
    }
    h_ << "</section>\n";
  }

  void MasterSection() {
    h_ << "<section id=\"master\"><h2>Normalised master curves (paper Fig. 12)</h2>\n"
          "<p>&Delta;z/&Delta;z<sub>max</sub> vs z/z<sub>max</sub>, with z<sub>max</sub> and "
          "&Delta;z<sub>max</sub> the position and value of the fitted curve's maximum on "
          "z &gt; 0.</p>\n";
    Fig("master", "normalised master curves");
    h_ << "<table>\n<tr><th>side</th><th>z<sub>max</sub>/w</th><th>&Delta;z<sub>max</sub>/d</th>"
          "<th>note</th></tr>\n";
    for (const SideAnalysis* s : {&c_.experiment, &c_.simulation}) {
      h_ << "<tr><td>" << s->role << "</td>";
      if (s->master.ok) {
        h_ << "<td class=\"n\">" << Num(s->master.z_max_over_w, "{:.3f}") << "</td><td class=\"n\">"
           << Num(s->master.dz_max_over_d, "{:.3f}") << "</td><td></td>";
      } else {
        h_ << "<td>&ndash;</td><td>&ndash;</td><td class=\"missing\">"
           << EscapeMarkup(s->master.note.empty() ? "no data" : s->master.note) << "</td>";
      }
      h_ << "</tr>\n";
    }
    h_ << "</table>\n</section>\n";
  }

  void BandSection() {
    h_ << "<section id=\"band\"><h2>Band centre vs rotations (paper Fig. 5)</h2>\n";
    Fig("band", "band centre vs rotations");
    if (c_.band.empty()) {
      h_ << "<p class=\"missing\">No rotation number measured on both sides: nothing to compare "
            "point by point.</p>\n";
    } else {
      const SpreadFamily* null = c_.spread ? c_.spread->Find("band") : nullptr;
      const bool with_null = null != nullptr && null->pairs > 0;
      if (with_null) {
        h_ << fmt::format(
            "<p>{} of {} rotations agree by the fit errors; with the seed null "
            "(chance ratio R = {}): <b>{} of {}</b>.</p>\n",
            null->agree, null->compared, Num(null->chance_ratio, "{:.2f}"), null->agree_null, null->compared);
      }
      h_ << "<table>\n<tr><th>rotations</th><th>centre exp (cm)</th><th>centre sim (cm)</th>"
            "<th>difference (cm)</th><th>combined error (cm)</th><th>verdict</th>"
         << (with_null ? "<th>with the null</th>" : "") << "</tr>\n";
      for (const BandComparison& b : c_.band) {
        h_ << "<tr><td class=\"n\">" << Num(b.rotations) << "</td><td class=\"n\">" << Cm(b.center_experiment)
           << "</td><td class=\"n\">" << Cm(b.center_simulation) << "</td><td class=\"n\">"
           << Num(b.difference * 100, "{:+.3f}") << "</td><td class=\"n\">" << Cm(b.combined_err) << "</td>"
           << Verdict(b.agree) << (with_null ? Verdict(b.agree_null) : "") << "</tr>\n";
      }
      h_ << "</table>\n";
    }
    h_ << "</section>\n";
  }

  void SectionsSection() {
    h_ << "<section id=\"sections\"><h2>Cross sections (paper Fig. 2)</h2>\n";
    Fig("section_images", "cross-section photo and render");
    Fig("section_band", "band edges vs depth");
    h_ << "<table>\n<tr><th>side</th><th>cut planes x (cm)</th><th>rows</th><th>images</th></tr>\n";
    for (const SideAnalysis* s : {&c_.experiment, &c_.simulation}) {
      std::string planes, images;
      std::size_t rows = 0;
      for (const SectionPlane& p : s->sections) {
        planes += (planes.empty() ? "" : ", ") + Cm(p.plane_x);
        rows += p.depth.size();
      }
      for (const auto& i : s->section_images) images += EscapeMarkup(namer_.Name(i)) + " ";
      h_ << "<tr><td>" << s->role << "</td><td>" << (planes.empty() ? "&ndash;" : planes) << "</td><td class=\"n\">"
         << rows << "</td><td>" << (images.empty() ? "&ndash;" : images) << "</td></tr>\n";
    }
    h_ << "</table>\n</section>\n";
  }

  // The cycle at the equator from each side's passes (single-cycle intervals, core/cycle.h).
  void WallCycleTable() {
    if (!c_.experiment.wall_cycle && !c_.simulation.wall_cycle) return;
    h_ << "<p>The wall cycle from the passes (each side's single-cycle intervals from "
       << Num(c_.options.cycle_skip_rotations)
       << " rotations on, measured alike; standard errors clustered by bead), at the equator:</p>\n"
          "<table>\n<tr><th>side</th><th>cycle/T &plusmn; SE</th><th>intervals</th><th>beads</th></tr>\n";
    for (const SideAnalysis* s : {&c_.experiment, &c_.simulation}) {
      h_ << "<tr><td>" << (s->role == "experiment" ? "Experiment" : "Simulation") << "</td>";
      if (s->wall_cycle)
        h_ << "<td class=\"n\">" << PlusMinus(s->wall_cycle->cycle_equator_over_T, s->wall_cycle->se_over_T)
           << "</td><td class=\"n\">" << s->wall_cycle->intervals << "</td><td class=\"n\">" << s->wall_cycle->beads
           << "</td>";
      else
        h_ << "<td colspan=\"3\" class=\"missing\">not measured</td>";
      h_ << "</tr>\n";
    }
    h_ << "</table>\n";
    if (c_.wall_cycle)
      h_ << "<p>Difference sim&minus;exp " << Num(c_.wall_cycle->difference, "{:+.4f}") << " &plusmn; "
         << Num(c_.wall_cycle->combined_se, "{:.4f}") << " T: " << (c_.wall_cycle->agree ? "agree" : "differ")
         << ".</p>\n";
  }

  void ResidenceSection() {
    h_ << "<section id=\"residence\"><h2>Residence times (paper Table II)</h2>\n"
          "<table>\n<tr><th>method</th><th>&omega; (rpm)</th><th>&tau;/T &plusmn; &sigma;</th>"
          "<th>&tau;<sub>fl</sub>/T &plusmn; &sigma;</th><th>cycle (&tau;+&tau;<sub>fl</sub>)/T &plusmn; &sigma;</th>"
          "<th>passes</th><th>stays cut by</th></tr>\n";
    bool any = false;
    for (const SideAnalysis* s : {&c_.experiment, &c_.simulation}) {
      h_ << "<tr><td>" << (s->role == "experiment" ? "Experiment" : "Simulation") << "</td><td class=\"n\">"
         << (s->tumbler.rpm > 0 ? Num(s->tumbler.rpm) : "&ndash;") << "</td>";
      if (s->residence) {
        any = true;
        const ResidenceStats& r = *s->residence;
        h_ << "<td class=\"n\">" << PlusMinus(r.tau_mean, r.tau_sd) << "</td><td class=\"n\">"
           << PlusMinus(r.tau_fl_mean, r.tau_fl_sd) << "</td><td class=\"n\">" << PlusMinus(r.cycle_mean, r.cycle_sd)
           << "</td><td class=\"n\">" << r.passes << "</td><td>"
           << (r.method == "wall" ? "tracer seen at the wall"
               : r.method.empty() ? "&ndash;"
                                  : EscapeMarkup(r.method))
           << "</td>";
      } else {
        h_ << "<td colspan=\"5\" class=\"missing\">no residence table</td>";
      }
      h_ << "</tr>\n";
    }
    const TumblerInfo& g = c_.simulation.tumbler.known ? c_.simulation.tumbler : c_.experiment.tumbler;
    if (g.known) {
      // Solid-body prediction at the equator wall (core geometry): 1/2 + asin(h/r(0))/pi.
      const double r0 = Tumbler(g.tumbler).Radius(0.0);
      h_ << "<tr><td>Solid-body prediction (geometry, at z = 0)</td><td>&ndash;</td><td class=\"n\">"
         << Num(TauOverT(r0, g.level), "{:.3f}") << "</td><td>0 (neglected)</td><td class=\"n\">"
         << Num(TauOverT(r0, g.level), "{:.3f}") << "</td><td>&ndash;</td><td>geometry</td></tr>\n";
    }
    h_ << "</table>\n";
    if (c_.residence) {
      const ResidenceComparison& r = *c_.residence;
      h_ << "<table>\n<tr><th>quantity</th><th>difference sim&minus;exp</th><th>combined SE</th>"
            "<th>verdict</th></tr>\n<tr><td>&tau;/T</td><td class=\"n\">"
         << Num(r.tau_difference, "{:+.4f}") << "</td><td class=\"n\">" << Num(r.tau_combined_se, "{:.4f}") << "</td>"
         << Verdict(r.tau_agree) << "</tr>\n"
         << "<tr><td>&tau;<sub>fl</sub>/T</td><td class=\"n\">" << Num(r.tau_fl_difference, "{:+.4f}")
         << "</td><td class=\"n\">" << Num(r.tau_fl_combined_se, "{:.4f}") << "</td>" << Verdict(r.tau_fl_agree)
         << "</tr>\n"
         << "<tr><td>cycle (&tau;+&tau;<sub>fl</sub>)/T</td><td class=\"n\">" << Num(r.cycle_difference, "{:+.4f}")
         << "</td><td class=\"n\">" << Num(r.cycle_combined_se, "{:.4f}") << "</td>" << Verdict(r.cycle_agree)
         << "</tr>\n</table>\n";
    } else if (!any) {
      h_ << "<p class=\"missing\">Neither side has residence times.</p>\n";
    }
    WallCycleTable();
    if (any) {
      Fig("residence", "residence times vs rotation speed");
      if (o_.paper) PaperResidenceTable();
    }
    h_ << "</section>\n";
  }

  const TumblerInfo& RunTumbler() const {
    return c_.simulation.tumbler.known ? c_.simulation.tumbler : c_.experiment.tumbler;
  }

  // "The run's conditions match the paper's." or the list of differences.
  void Differences(const std::vector<std::string>& diff) {
    if (diff.empty()) {
      h_ << "<p class=\"ok-note\">The run's conditions match the paper's.</p>\n";
      return;
    }
    h_ << "<p class=\"warn-note\">The run's conditions differ from the paper's: ";
    for (std::size_t i = 0; i < diff.size(); ++i) h_ << (i ? "; " : "") << EscapeMarkup(diff[i]);
    h_ << ".</p>\n";
  }

  void PaperResidenceTable() {
    const PaperValues& pv = Paper();
    h_ << "<h3>Paper, " << EscapeMarkup(pv.residence_source) << ": " << EscapeMarkup(pv.residence_conditions.Describe())
       << "</h3>\n";
    Differences(ConditionDifferences(pv.residence_conditions, RunTumbler(), true));
    h_ << "<table>\n<tr><th>method</th><th>&omega; (rpm)</th><th>&tau;/T &plusmn; &sigma;</th>"
          "<th>&tau;<sub>fl</sub>/T &plusmn; &sigma;</th></tr>\n";
    for (const PaperResidenceRow& r : pv.residence) {
      h_ << "<tr><td>paper " << r.method << (r.rough_wall ? " (rough wall)" : "") << "</td><td class=\"n\">"
         << Num(r.rpm) << "</td><td class=\"n\">" << PlusMinus(r.tau, r.tau_sd) << "</td><td class=\"n\">"
         << PlusMinus(r.tau_fl, r.tau_fl_sd) << "</td></tr>\n";
    }
    h_ << "</table>\n";
  }

  void TrajectorySection() {
    h_ << "<section id=\"trajectory\"><h2>Mean trajectory (paper Figs. 6 and 9)</h2>\n";
    bool any = false;
    for (const SideAnalysis* s : {&c_.experiment, &c_.simulation}) any = any || s->trajectory.has_value();
    if (!any) {
      h_ << "<p class=\"missing\">No side has a trajectory table (<code>tumbler trajectory RUN.h5</code> "
            "integrates one through a run's mean velocity field; give it with <code>--sim-file</code>).</p>\n"
            "</section>\n";
      return;
    }
    h_ << "<p>The path of a point carried by the run's mean velocity field: the side view (x, y) and "
          "the top view (z, x), coloured by rotations; a pass is a crossing of x = 0 against the solid "
          "body's motion (through the flowing layer).</p>\n";
    for (const SideAnalysis* s : {&c_.experiment, &c_.simulation}) {
      if (!s->trajectory) continue;
      const TrajectoryPath& p = *s->trajectory;
      const double period = s->tumbler.rpm > 0.0 ? 60.0 / s->tumbler.rpm : 0.0;
      h_ << "<p>" << (s->role == "experiment" ? "Experiment" : "Simulation") << ": " << p.pass_t.size() << " passes in "
         << (period > 0.0 && !p.t.empty() ? Num(p.t.back() / period, "{:.3g}") + " rotations" : "an unknown time")
         << (p.start.empty() ? std::string() : ", from " + EscapeMarkup(p.start)) << ".</p>\n";
    }
    Fig("trajectory", "mean trajectory");
    h_ << "</section>\n";
  }

  void ReposeSection() {
    h_ << "<section id=\"repose\"><h2>Dynamic angle of repose</h2>\n";
    std::vector<const SideAnalysis*> runs;
    for (const SideAnalysis* s : {&c_.experiment, &c_.simulation}) runs.push_back(s);
    for (const SideAnalysis& r : c_.replicas) runs.push_back(&r);
    bool any = false;
    for (const SideAnalysis* s : runs) any = any || s->repose.has_value();
    if (!any) {
      h_ << "<p class=\"missing\">No side has a free-surface table (the simulation's "
            "<code>free_surface</code> observer measures it).</p>\n</section>\n";
      return;
    }
    h_ << fmt::format(
        "<p>Mean angle of the fitted free-surface plane over the frames from {} "
        "rotations on (the spin-up from rest left out), with a 95 % interval from "
        "the frame-to-frame scatter (frames are correlated: the seed replicas show "
        "what the interval misses).</p>\n",
        Num(c_.options.repose_skip_rotations));
    Fig("repose", "dynamic angle of repose");
    h_ << "<table>\n<tr><th>run</th><th>frames</th><th>&beta; (deg)</th><th>&sigma; over frames "
          "(deg)</th><th>95 % interval (deg)</th></tr>\n";
    for (const SideAnalysis* s : runs) {
      const std::string name = s->role == "replica" ? "replica" + (s->seed.empty() ? "" : ", seed " + s->seed)
                                                    : s->role + (s->seed.empty() ? "" : ", seed " + s->seed);
      h_ << "<tr><td>" << EscapeMarkup(name) << "</td>";
      if (!s->repose) {
        h_ << "<td colspan=\"4\" class=\"missing\">not measured (no free_surface table)</td></tr>\n";
        continue;
      }
      const ReposeStats& r = *s->repose;
      h_ << "<td class=\"n\">" << r.frames << "</td><td class=\"n\">" << Num(r.mean_deg, "{:.2f}")
         << "</td><td class=\"n\">" << Num(r.sd_deg, "{:.2f}") << "</td><td class=\"n\">&plusmn; "
         << Num(1.96 * r.se_deg, "{:.2f}") << "</td></tr>\n";
    }
    if (o_.paper) {
      const PaperValue& p = Paper().repose;
      h_ << "<tr><td>paper, " << EscapeMarkup(p.source) << " (" << EscapeMarkup(p.conditions.Describe())
         << ")</td><td>&ndash;</td><td class=\"n\">" << Num(p.value, "{:.0f}")
         << "</td><td>&ndash;</td><td>&ndash;</td></tr>\n";
    }
    h_ << "</table>\n";
    if (o_.paper) Differences(ConditionDifferences(Paper().repose.conditions, RunTumbler()));
    h_ << "</section>\n";
  }

  void SpreadSection() {
    h_ << "<section id=\"spread\"><h2>Seed spread: what chance alone gives</h2>\n";
    if (!c_.spread) {
      h_ << "<p>No seed replica given (<code>--sim-replica RUN2.h5</code>: the simulation's "
            "scene run again with another <code>--seed</code>). Without it the verdicts rest on "
            "the standard errors alone, and a &ldquo;differ&rdquo; cannot be told from "
            "chance.</p>\n</section>\n";
      return;
    }
    h_ << "<p>The same scene run with other seeds (other initial packings) differs from the "
          "simulation by chance alone. Each row shows replica &minus; simulation next to "
          "simulation &minus; experiment, both with their combined uncertainty u. The chance "
          "ratio R = &radic;mean((replica &minus; simulation)<sup>2</sup>/u<sup>2</sup>) of a "
          "family is about 1 when its standard errors describe run-to-run scatter, and larger "
          "when they miss some of it; the verdicts with the null widen the criterion by "
          "max(1, R).</p>\n";
    Fig("spread", "seed spread");
    h_ << "<table>\n<tr><th>quantity</th><th>pairs</th><th>chance ratio R</th><th>RMS "
          "replica&minus;sim</th><th>RMS sim&minus;exp</th><th>exp&ndash;sim agree (by u)</th>"
          "<th>agree with the null</th></tr>\n";
    for (const SpreadFamily& f : c_.spread->families) {
      const double scale = f.family == "band" ? 100.0 : 1.0;
      const std::string unit = f.family == "band" ? "cm" : f.unit;
      const std::string what = f.family == "drift"  ? "drift per pass, bins (&Delta;z/d)"
                               : f.family == "band" ? "band centre (cm)"
                                                    : "angle of repose (deg)";
      h_ << "<tr><td>" << what << "</td><td class=\"n\">" << f.pairs << "</td><td class=\"n\">"
         << Num(f.chance_ratio, "{:.2f}") << "</td><td class=\"n\">" << Num(f.rms_sim_sim * scale, "{:.3g}") << " "
         << unit << "</td><td class=\"n\">" << Num(f.rms_exp_sim * scale, "{:.3g}")
         << (std::isfinite(f.rms_exp_sim) ? " " + unit : "") << "</td>";
      if (f.compared == 0) {
        h_ << "<td colspan=\"2\" class=\"missing\">the experiment does not measure it</td>";
      } else {
        h_ << "<td class=\"n\">" << f.agree << " of " << f.compared << "</td><td class=\"n\">" << f.agree_null << " of "
           << f.compared << "</td>";
      }
      h_ << "</tr>\n";
    }
    h_ << "</table>\n<details><summary>Every value: simulation &minus; experiment and replica "
          "&minus; simulation (&plusmn; u)</summary>\n<table>\n<tr><th>quantity</th><th>where</th>"
          "<th>sim&minus;exp &plusmn; u</th>";
    for (const SideAnalysis& r : c_.replicas) {
      h_ << "<th>replica" << (r.seed.empty() ? "" : " seed " + EscapeMarkup(r.seed)) << "&minus;sim &plusmn; u</th>";
    }
    h_ << "</tr>\n";
    for (const SpreadRow& row : c_.spread->rows) {
      const double scale = row.family == "band" ? 100.0 : 1.0;
      const char* spec = row.family == "band" ? "{:+.3f}" : "{:+.3f}";
      auto pm = [&](double d, double u) {
        if (!std::isfinite(d)) return std::string("&ndash;");
        return Num(d * scale, spec) + " &plusmn; " + Num(u * scale, "{:.3f}");
      };
      h_ << "<tr><td>"
         << (row.family == "drift"  ? "&Delta;z/d"
             : row.family == "band" ? "band centre (cm)"
                                    : "&beta; (deg)")
         << "</td><td>" << EscapeMarkup(row.where) << "</td><td class=\"n\">" << pm(row.exp_sim, row.exp_sim_u)
         << "</td>";
      for (std::size_t k = 0; k < row.sim_sim.size(); ++k) {
        h_ << "<td class=\"n\">" << pm(row.sim_sim[k], row.sim_sim_u[k]) << "</td>";
      }
      h_ << "</tr>\n";
    }
    h_ << "</table>\n</details>\n</section>\n";
  }

  void PaperSection() {
    h_ << "<section id=\"paper\"><h2>Paper values</h2>\n";
    const PaperValues& pv = Paper();
    if (!o_.paper) {
      h_ << "<p>Not drawn (<code>--no-paper</code>).</p>\n</section>\n";
      return;
    }
    const TumblerInfo& run = RunTumbler();
    h_ << "<p>" << EscapeMarkup(pv.citation)
       << ". Where the paper gives a value for what a figure "
          "shows, the figure draws it as a third series labelled &ldquo;paper&rdquo; with the "
          "paper's conditions. The run: "
       << EscapeMarkup(run.Describe()) << " (/meta tumbler keys of "
       << (c_.simulation.tumbler.known ? "the simulation" : "the experiment") << ").</p>\n";
    h_ << "<table>\n<tr><th>paper value</th><th>where</th><th>conditions</th><th>drawn in</th>"
          "<th>the run differs in</th></tr>\n";
    auto row = [&](const std::string& what, const std::string& where, const PaperConditions& pc,
                   const std::string& drawn, bool ignore_rpm) {
      const std::vector<std::string> diff = ConditionDifferences(pc, run, ignore_rpm);
      std::string d;
      for (const auto& x : diff) d += (d.empty() ? "" : "; ") + EscapeMarkup(x);
      h_ << "<tr><td>" << what << "</td><td>" << EscapeMarkup(where) << "</td><td>" << EscapeMarkup(pc.Describe())
         << "</td><td>" << drawn << "</td>"
         << (diff.empty() ? "<td class=\"ok\">nothing: same conditions</td>" : "<td class=\"bad\">" + d + "</td>")
         << "</tr>\n";
    };
    auto has = [this](const char* name) { return figures_.count(name) > 0; };
    const bool cone = run.known && run.tumbler.shape == TumblerShape::kDoubleCone;
    row("spheres: &Delta;z/d vs z/w: 0 at the equator, max &asymp; 1.2 at z/w &asymp; 0.6, &asymp; &minus;0.2 "
        "at the pole (a cubic through these; a digitised sketch, not data)",
        pv.drift.source, pv.drift.conditions,
        cone           ? "&ndash; (a double-cone run: the cones' values are drawn)"
        : has("drift") ? "axial drift figure"
                       : "&ndash; (no drift data)",
        false);
    const PaperConeDrift& cd = pv.cone_drift;
    const PaperConditions cone_at = cone ? cd.ConditionsAt(run.tumbler.equator_diameter) : cd.conditions;
    row(fmt::format("double cones: &Delta;z/d 0 at the equator, max at z/w &asymp; {:.2g}, linear in D<sub>e</sub> "
                    "and &asymp; the sphere's of the same diameter ({:.2g} at {:.3g} cm, {:.2g} at {:.3g} cm)",
                    cd.z_over_w_max, cd.low_max, cd.low_diameter * 100, cd.high_max, cd.high_diameter * 100),
        cd.source, cone_at,
        cone && has("drift") ? fmt::format("axial drift figure (the maximum at this D<sub>e</sub>: {:.2g})",
                                           cd.MaximumAt(cone_at.diameter))
                             : std::string("&ndash; (drawn for a double-cone run)"),
        false);
    row("dynamic angle of repose 23&deg;", pv.repose.source, pv.repose.conditions,
        has("repose") ? "angle of repose figure" : "&ndash; (no free-surface data)", false);
    row("&tau;/T and &tau;<sub>fl</sub>/T by &omega; (8 rows)", pv.residence_source, pv.residence_conditions,
        has("residence") ? "residence figure and table" : "&ndash; (no residence data)", true);
    bool band_drawn = false;
    {
      const std::vector<std::string> diff = ConditionDifferences(pv.band.conditions, run);
      band_drawn = run.known && has("band");
      for (const auto& x : diff) band_drawn = band_drawn && x.rfind("D ", 0) != 0 && x.rfind("shape", 0) != 0;
    }
    row("band centre &minus;3.05, &minus;3.86, &minus;3.00, &minus;2.35 cm after 0, 4, 10, 25 rotations",
        pv.band.source, pv.band.conditions,
        band_drawn ? "band figure" : "not drawn: lengths of a 14 cm tumbler (drawn only for that diameter)", false);
    h_ << "</table>\n</section>\n";
  }

  void BenchSection() {
    h_ << "<section id=\"bench\"><h2>Benchmarks: what accuracy costs in time</h2>\n";
    if (bench_.empty()) {
      h_ << "<p>No benchmark results given (<code>--bench FILE.json</code>, repeatable).</p>\n</section>\n";
      return;
    }
    h_ << "<p>One figure per knob: each of its values as a point of error against time, joined "
          "in knob order and labelled with the value; the default is the larger ringed point. "
          "The table beside a figure gives every number (&ndash;: not measured).</p>\n";
    std::size_t k = 0;
    for (const BenchResults& b : bench_) {
      h_ << "<h3>" << EscapeMarkup(b.benchmark) << "</h3>\n<p class=\"files\">From <code>"
         << EscapeMarkup(namer_.Name(b.path)) << "</code>"
         << (b.context.empty() ? "" : ": " + EscapeMarkup(namer_.Scrub(b.context))) << ".</p>\n";
      if (b.knobs.empty()) {
        h_ << "<p class=\"missing\">The file holds no benchmark rows this report understands.</p>\n";
      }
      for (const Knob& knob : b.knobs) {
        ++k;
        KnobBlock(b, knob, KnobFigureName(k, b.benchmark, knob.key));
      }
    }
    h_ << "</section>\n";
  }

  void KnobBlock(const BenchResults& b, const Knob& knob, const std::string& figure) {
    h_ << "<div class=\"knob\" id=\"knob-" << EscapeMarkup(figure) << "\">\n<h4>" << EscapeMarkup(knob.name)
       << (knob.unit.empty() ? "" : " (" + EscapeMarkup(knob.unit) + ")") << "</h4>\n";
    if (!knob.context.empty()) h_ << "<p class=\"files\">" << EscapeMarkup(namer_.Scrub(knob.context)) << "</p>\n";
    h_ << "<div class=\"knob-body\"><div class=\"knob-fig\">";
    Fig(figure, b.benchmark + ": " + knob.name);
    h_ << "</div><div class=\"knob-table\"><table>\n<tr><th>" << EscapeMarkup(knob.name) << "</th><th>"
       << EscapeMarkup(knob.time_label) << " (" << EscapeMarkup(knob.time_unit) << ")</th>";
    for (const KnobMetric& m : knob.metrics) {
      h_ << "<th>" << EscapeMarkup(m.label) << (m.unit.empty() ? "" : " (" + EscapeMarkup(m.unit) + ")") << "</th>";
    }
    h_ << "</tr>\n";
    for (const KnobRow& r : knob.rows) {
      h_ << "<tr" << (r.is_default ? " class=\"default\"" : "") << "><td>" << EscapeMarkup(r.value)
         << (r.is_default ? " <b>(default)</b>" : "") << (r.reference ? " <i>(reference)</i>" : "");
      if (!r.note.empty()) h_ << "<br><small>" << EscapeMarkup(r.note) << "</small>";
      std::string extra;
      for (const auto& [name, v] : r.extra) extra += EscapeMarkup(name) + " = " + Num(v, "{:.4g}") + "; ";
      if (!extra.empty()) h_ << "<br><small>" << extra << "</small>";
      h_ << "</td><td class=\"n\">" << Num(r.time, "{:.4g}") << "</td>";
      for (const KnobMetric& m : knob.metrics) {
        auto it = r.metrics.find(m.key);
        auto ci = r.ci.find(m.key);
        const double v = it == r.metrics.end() ? std::nan("") : it->second;
        h_ << "<td class=\"n\">" << Num(v, "{:.4g}");
        if (ci != r.ci.end() && std::isfinite(v)) h_ << " &plusmn; " << Num(ci->second, "{:.2g}");
        h_ << "</td>";
      }
      h_ << "</tr>\n";
    }
    h_ << "</table></div></div>\n</div>\n";
  }

  void InputsSection() {
    h_ << "<section id=\"inputs\"><h2>Inputs: scene, calibration, tool versions, active "
          "effects</h2>\n<table>\n<tr><th></th><th>experiment</th><th>simulation</th></tr>\n";
    auto row = [this](const char* name, const std::string& e, const std::string& s) {
      h_ << "<tr><th>" << name << "</th><td>" << e << "</td><td>" << s << "</td></tr>\n";
    };
    const SideAnalysis& e = c_.experiment;
    const SideAnalysis& s = c_.simulation;
    auto esc = [](const std::string& t) { return t.empty() ? std::string("&ndash;") : EscapeMarkup(t); };
    auto join = [](const std::vector<std::string>& v) {
      std::string out;
      for (const auto& x : v) out += (out.empty() ? "" : ", ") + x;
      return out;
    };
    row("files", esc(Files(e, namer_)), esc(Files(s, namer_)));
    row("kind (/meta)", ToString(e.meta.kind), ToString(s.meta.kind));
    auto name = [this](const std::string& p) { return p.empty() ? p : namer_.Scrub(p); };
    row("source", esc(name(e.meta.source_name)), esc(name(s.meta.source_name)));
    row("tool version", esc(e.meta.tool_version), esc(s.meta.tool_version));
    row("active effects", esc(namer_.Scrub(join(e.meta.effects))), esc(namer_.Scrub(join(s.meta.effects))));
    row("tumbler",
        esc(namer_.Scrub(e.tumbler.Describe() + (e.tumbler.from.empty() ? "" : " [" + e.tumbler.from + "]"))),
        esc(namer_.Scrub(s.tumbler.Describe() + (s.tumbler.from.empty() ? "" : " [" + s.tumbler.from + "]"))));
    row("observation tables", esc(join(e.tables)), esc(join(s.tables)));
    auto extras = [this](const FileMeta& m) {
      std::string out;
      for (const auto& [k, v] : m.extra)
        out += EscapeMarkup(k) + " = " + EscapeMarkup(namer_.Scrub(v.Display())) + "<br>";
      return out.empty() ? std::string("&ndash;") : out;
    };
    row("other /meta", extras(e.meta), extras(s.meta));
    h_ << "</table>\n";
    for (const SideAnalysis* x : {&e, &s}) {
      h_ << "<details><summary>" << x->role << ": /meta source text ("
         << EscapeMarkup(x->meta.source_name.empty() ? "unnamed" : namer_.Scrub(x->meta.source_name)) << ", "
         << x->meta.source.size() << " bytes)</summary><pre>" << EscapeMarkup(namer_.Scrub(x->meta.source))
         << "</pre></details>\n";
    }
    h_ << "</section>\n";
  }

  void Tail() { h_ << "</main>\n<script>\n" << kScript << "</script>\n</body>\n</html>\n"; }

  static constexpr const char* kCss = R"css(
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; color: #1a1a1a; background: #fff;
       margin: 0; line-height: 1.45; }
main { max-width: 1320px; margin: 0 auto; padding: 1em 1.5em 3em; }
.knob { margin: 1.2em 0 2em; }
.knob h4 { margin: 0.2em 0; font-size: 1em; }
.knob-body { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
.knob-fig { flex: 1 1 640px; min-width: 480px; }
.knob-table { flex: 1 1 380px; overflow-x: auto; }
.knob-table table { font-size: 0.82em; }
tr.default td { background: #fff6e0; }
.ok-note { color: #1e5c1a; }
.warn-note { color: #7a5200; background: #fdf3dc; padding: 0.3em 0.6em; border-left: 3px solid #d9a00d; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.3em; border-bottom: 2px solid #d9730d; padding-bottom: 0.15em; margin-top: 1.8em; }
h3 { font-size: 1.05em; margin-bottom: 0.3em; }
nav { margin: 0.8em 0; font-size: 0.92em; }
nav a, a { color: #8a4a08; }
.files { color: #444; font-size: 0.92em; }
.summary { font-size: 1.08em; font-weight: bold; background: #fbf3ea; padding: 0.6em 0.8em;
           border-left: 4px solid #d9730d; }
.alert { background: #fde2e2; border-left: 4px solid #c0392b; padding: 0.5em 0.8em; }
ul.warn li { color: #7a5200; }
ul.missing li, .missing { color: #a12a1d; }
.nofig { color: #a12a1d; font-style: italic; border: 1px dashed #c9a; padding: 1em; }
figure { margin: 1em 0; }
img.figure { max-width: 100%; height: auto; display: block; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #333; margin-top: 0.3em; }
.dl { color: #666; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.55em; vertical-align: top; text-align: left; }
th { background: #f3f3f3; }
td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.ok { background: #e3f4e1; color: #1e5c1a; font-weight: bold; }
td.bad { background: #fbe1dd; color: #8b1e12; font-weight: bold; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
details { margin: 0.5em 0; }
)css";

  // Sets data attributes a headless browser reads back (--dump-dom): every image decoded?
  static constexpr const char* kScript = R"js(
window.addEventListener('load', function () {
  var imgs = document.images, ok = true, rects = [];
  for (var i = 0; i < imgs.length; i++) {
    var im = imgs[i];
    if (!im.complete || im.naturalWidth === 0) { ok = false; }
    var r = im.getBoundingClientRect();
    rects.push([Math.round(r.left + window.scrollX), Math.round(r.top + window.scrollY),
                Math.round(r.width), Math.round(r.height)]);
  }
  var b = document.body;
  b.setAttribute('data-images', ok ? 'loaded' : 'broken');
  b.setAttribute('data-image-count', String(imgs.length));
  b.setAttribute('data-doc-height', String(document.documentElement.scrollHeight));
  b.setAttribute('data-figure-rects', JSON.stringify(rects));
});
)js";

  const Comparison& c_;
  const ReportOptions& o_;
  const std::vector<BenchResults>& bench_;
  std::map<std::string, Figure> figures_;
  std::vector<std::string> figure_problems_;
  std::string rel_;
  PathNamer namer_;
  std::ostringstream h_;
};

}  // namespace

std::string Base64Encode(const std::string& bytes) {
  static const char* const kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

bool ReportOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (output.empty()) return fail("-o: expected the report's file name");
  if (output.filename().empty() || output.filename() == "." || output.filename() == "..") {
    return fail("-o " + output.string() + ": expected a file name, not a folder");
  }
  if (draw_figures && python.empty()) return fail("python: expected an interpreter path");
  return true;
}

namespace {

// Runs the figure script on the figure data in a staging folder beside the report and adds each
// figure it drew (PNG and PDF) to `out` under figures_dir; its failures and warnings go to
// `problems`.
void DrawFigures(const ReportOptions& options, const fs::path& dir, const std::string& data,
                 const fs::path& figures_dir, OutputBatch* batch, ReportSummary* summary,
                 std::map<std::string, Figure>* figures, std::vector<std::string>* problems) {
  const fs::path& output = options.output;
  OutputBatch& out = *batch;
  std::error_code ec;
  // Stage beside the output (same file system), then install each file atomically.
  ScopedDir staging(dir / fmt::format(".{}.figures-tmp-{}", output.stem().string(), ::getpid()));
  fs::remove_all(staging.path, ec);
  if (!fs::create_directories(staging.path, ec)) {
    throw InputError(output.string() + ": cannot create a temporary folder in " + dir.string());
  }
  const fs::path script = options.script.empty() ? staging.path / "figures.py" : options.script;
  if (options.script.empty()) WriteFileAtomically(script, EmbeddedFigureScript());
  const fs::path json_path = staging.path / "figures.json";
  WriteFileAtomically(json_path, data);
  const fs::path out_dir = staging.path / "out";
  const fs::path log = staging.path / "figures.log";
  const int rc = Run({options.python, script.string(), json_path.string(), out_dir.string()}, log,
                     {"MPLBACKEND=Agg", "MPLCONFIGDIR=" + (staging.path / "mpl").string()});
  json manifest;
  if (rc == 0) {
    try {
      manifest = json::parse(Slurp(out_dir / "manifest.json"));
    } catch (const json::exception&) {
      manifest = json();
    }
  }
  if (rc != 0 || !manifest.is_object()) {
    std::string tail = Slurp(log);
    if (tail.size() > 400) tail = "..." + tail.substr(tail.size() - 400);
    for (auto& ch : tail) ch = (ch == '\n') ? ' ' : ch;
    problems->push_back(
        fmt::format("figures: {} {} failed (exit {}): {}", options.python, script.filename().string(), rc, tail));
  } else {
    out.CreateFolder(figures_dir);
    for (const auto& w : manifest.value("warnings", json::array())) {
      problems->push_back("figures: " + w.get<std::string>());
    }
    for (const auto& f : manifest.value("figures", json::array())) {
      Figure fig;
      fig.name = f.value("name", "");
      fig.caption = f.value("caption", "");
      fig.png_file = f.value("png", "");
      fig.pdf_file = f.value("pdf", "");
      const std::string png = Slurp(out_dir / fig.png_file);
      if (fig.name.empty() || png.empty()) continue;
      fig.png_base64 = Base64Encode(png);
      for (const std::string& file : {fig.png_file, fig.pdf_file}) {
        out.Add(figures_dir / file, Slurp(out_dir / file));
        summary->figures.push_back(figures_dir / file);
      }
      summary->figure_names.push_back(fig.name);
      (*figures)[fig.name] = std::move(fig);
    }
  }
}

}  // namespace

ReportSummary WriteReport(const Comparison& c, const ReportOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  const fs::path output = options.output;
  const fs::path dir = output.parent_path().empty() ? fs::path(".") : output.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw InputError(output.string() + ": folder " + dir.string() + " does not exist");
  }
  const fs::path figures_dir =
      options.figures_dir.empty() ? dir / (output.stem().string() + "_figures") : options.figures_dir;

  ReportSummary summary;
  summary.report = output;
  summary.figures_dir = figures_dir;
  summary.missing = c.missing;
  summary.warnings = c.warnings;
  summary.bins_compared = c.bins_compared();
  summary.bins_agree = c.bins_agree;
  summary.summary = c.summary;

  const PathNamer namer(dir);
  std::vector<BenchResults> bench;
  for (const fs::path& b : options.bench) {
    bench.push_back(ReadBench(b));  // InputError when unreadable
    if (bench.back().knobs.empty()) {
      summary.missing.push_back(namer.Name(b) + ": no benchmark rows recognised");
    }
  }
  const std::string data = FigureDataJson(c, bench, options.paper);

  OutputBatch out;
  std::map<std::string, Figure> figures;
  std::vector<std::string> problems;
  if (!options.draw_figures) {
    problems.push_back("figures: not drawn (figures switched off)");
  } else {
    DrawFigures(options, dir, data, figures_dir, &out, &summary, &figures, &problems);
  }
  if (fs::is_directory(figures_dir, ec)) {
    // The stored numbers name the images they drew the way the report does (no absolute path).
    json stored = json::parse(data);
    if (stored.contains("sections")) {
      for (auto& [role, side] : stored["sections"].items()) {
        if (side.contains("image") && side["image"].is_string()) {
          side["image"] = namer.Name(side["image"].get<std::string>());
        }
      }
    }
    out.Add(figures_dir / "figures.json", stored.dump(1));
  }
  summary.missing.insert(summary.missing.end(), problems.begin(), problems.end());

  // Links to the figure files, relative to the report (a moved folder keeps them working).
  std::string rel = fs::absolute(figures_dir)
                        .lexically_normal()
                        .lexically_relative(fs::absolute(dir).lexically_normal())
                        .generic_string();
  if (rel.empty()) rel = figures_dir.filename().string();
  Page page(c, options, bench, std::move(figures), problems, rel, namer);
  out.Add(output, page.Html());
  out.Commit();  // the report and its figures appear together, or (an error) neither
  return summary;
}

}  // namespace tumbler::report
