// `tumbler drift FILE.h5... [--fold] [--bin-width 1.25] [--json]`: the paper's drift recipe
// (Sec. III B and its footnote) on one side's passes, without a report: bins of 1.25 d in z/w
// with means and 95 % confidence intervals, the weighted cubic with sampling weights N/n, its
// lack-of-fit F-test at 1 %, the fitted extremum and its position, and the poleward peak (the
// paper's Delta z_max: the fit's interior maximum) with a bootstrap interval. Several files are
// one side (their passes pooled), as in `tumbler compare`.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/stats.h"
#include "tumbler/report/compare.h"

namespace tumbler::app {
namespace {

struct DriftArgs {
  std::vector<std::string> files;
  bool fold = false;
  double bin_width = 1.25;
  int degree = 3;
  int peak_replicas = 400;
  std::vector<double> region;  // lo, hi in z/w: the mean drift of the passes there
};

struct RegionMean {
  std::size_t n = 0;
  double mean = 0.0, ci_half = 0.0;  // dz/d and its 95 % Student-t half width
};

RegionMean MeanIn(const report::SideAnalysis& s, double lo, double hi) {
  RegionMean r;
  std::vector<double> v;
  for (std::size_t i = 0; i < s.z_over_w.size(); ++i)
    if (s.z_over_w[i] > lo && s.z_over_w[i] < hi) v.push_back(s.dz_over_d[i]);
  r.n = v.size();
  if (r.n < 2) return {r.n, std::nan(""), std::nan("")};
  for (double x : v) r.mean += x / r.n;
  double ss = 0.0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.ci_half = core::StudentTQuantile(0.95, r.n - 1) * std::sqrt(ss / (r.n - 1) / r.n);
  return r;
}

int RunDrift(const DriftArgs& a, const GlobalFlags& flags) {
  report::CompareOptions o;
  o.fold = a.fold;
  o.bin_width_d = a.bin_width;
  o.fit_degree = a.degree;
  o.peak_replicas = a.peak_replicas;
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  std::vector<std::filesystem::path> paths(a.files.begin(), a.files.end());
  const std::string role = paths.front().string();
  const report::SideAnalysis s = report::AnalyzeSide(paths, "simulation", o);
  if (s.z_over_w.empty())
    throw InputError(
        fmt::format("{}: no drift to analyse ({})", role, s.missing.empty() ? "no passes" : s.missing.front()));
  if (flags.json) {
    nlohmann::json j;
    j["files"] = a.files;
    j["tumbler"] = s.tumbler.Describe();
    j["folded"] = a.fold;
    j["passes"] = s.z_over_w.size();
    j["bin_width_d"] = a.bin_width;
    nlohmann::json bins = nlohmann::json::array();
    for (const report::DriftBin& b : s.bins)
      bins.push_back(
          {{"lo", b.lo}, {"hi", b.hi}, {"center", b.center}, {"n", b.n}, {"mean", b.mean}, {"ci_half", b.ci_half}});
    j["bins"] = bins;  // z/w, dz/d
    j["fit"] = {{"ok", s.fit.ok},
                {"degree", s.fit.degree},
                {"coefficients", s.fit.coefficients},
                {"f_statistic", s.fit.f_statistic},
                {"df_lack_of_fit", s.fit.df_lack_of_fit},
                {"df_pure_error", s.fit.df_pure_error},
                {"p_value", s.fit.p_value},
                {"accepted", s.fit.accepted},
                {"note", s.fit.note}};
    j["maximum"] = {{"ok", s.master.ok},
                    {"z_over_w", s.master.z_max_over_w},
                    {"dz_over_d", s.master.dz_max_over_d},
                    {"note", s.master.note}};
    j["peak"] = {{"found", s.peak.found},
                 {"z_over_w", JsonNumber(s.peak.z_over_w)},
                 {"dz_over_d", JsonNumber(s.peak.dz_over_d)},
                 {"z_interval", {JsonNumber(s.peak.z_lo), JsonNumber(s.peak.z_hi)}},
                 {"dz_interval", {JsonNumber(s.peak.dz_lo), JsonNumber(s.peak.dz_hi)}},
                 {"replicas", s.peak.replicas},
                 {"replicas_with_peak", s.peak.replicas_with_peak},
                 {"note", s.peak.note}};
    if (a.region.size() == 2) {
      const RegionMean r = MeanIn(s, a.region[0], a.region[1]);
      j["region"] = {{"lo", a.region[0]}, {"hi", a.region[1]}, {"n", r.n}, {"mean", r.mean}, {"ci_half", r.ci_half}};
    }
    j["warnings"] = s.warnings;
    PrintJson(j);
    return 0;
  }
  std::printf("%s: %s, %zu passes%s, bins of %g d\n", role.c_str(), s.tumbler.Describe().c_str(), s.z_over_w.size(),
              a.fold ? " (folded about the equator)" : "", a.bin_width);
  std::printf("%8s %8s %6s %9s %9s\n", "z/w lo", "z/w hi", "n", "dz/d", "95% CI");
  for (const report::DriftBin& b : s.bins)
    std::printf("%8.3f %8.3f %6zu %9.3f %9.3f\n", b.lo, b.hi, b.n, b.mean, b.ci_half);
  if (s.fit.ok)
    std::printf("%s: lack-of-fit F = %.3g (df %d, %d), p = %.3g: %s\n",
                s.fit.degree == 2   ? "parabola"
                : s.fit.degree == 3 ? "cubic"
                                    : fmt::format("degree {}", s.fit.degree).c_str(),
                s.fit.f_statistic, s.fit.df_lack_of_fit, s.fit.df_pure_error, s.fit.p_value,
                s.fit.accepted ? "accepted at 1 %" : "rejected at 1 %");
  if (s.master.ok)
    std::printf("fitted extremum: dz/d = %.3f at z/w = %.3f%s\n", s.master.dz_max_over_d, s.master.z_max_over_w,
                s.master.note.empty() ? "" : (" (" + s.master.note + ")").c_str());
  if (s.peak.found)
    std::printf(
        "poleward peak: dz/d = %.3f [%.3f, %.3f] at z/w = %.3f [%.3f, %.3f] (95 %%, %d of %d bootstrap "
        "replicas have one)%s\n",
        s.peak.dz_over_d, s.peak.dz_lo, s.peak.dz_hi, s.peak.z_over_w, s.peak.z_lo, s.peak.z_hi,
        s.peak.replicas_with_peak, s.peak.replicas, s.peak.note.empty() ? "" : ("; " + s.peak.note).c_str());
  else
    std::printf("poleward peak: none (%s)\n", s.peak.note.c_str());
  if (a.region.size() == 2) {
    const RegionMean r = MeanIn(s, a.region[0], a.region[1]);
    std::printf("%g < z/w < %g: dz/d = %.3f +- %.3f (95 %%, %zu passes)\n", a.region[0], a.region[1], r.mean, r.ci_half,
                r.n);
  }
  for (const std::string& w : s.warnings) std::printf("note: %s\n", w.c_str());
  return 0;
}

}  // namespace

Action AttachDrift(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<DriftArgs>();
  cmd.add_option("FILES", a->files,
                 "Files with a passes table (RUN.h5 from sim/observe, TRACKS.h5 from track); several are pooled")
      ->required();
  cmd.add_flag("--fold", a->fold, "Fold about the equator: z -> |z|, dz -> sign(z) dz (poleward drift > 0)");
  cmd.add_option("--bin-width", a->bin_width, "Bin width in bead diameters d (the paper: 1.25)")
      ->check(CLI::Range(0.05, 100.0));
  cmd.add_option("--region", a->region, "LO,HI: also the mean dz/d of the passes with LO < z/w < HI, with its 95 % CI")
      ->delimiter(',')
      ->expected(2);
  cmd.add_option("--degree", a->degree, "Degree of the weighted polynomial (the paper: 3, a cubic)")
      ->check(CLI::Range(1, 4));
  cmd.add_option("--peak-replicas", a->peak_replicas,
                 "Bootstrap replicas (passes resampled, refitted) for the 95 % interval of the poleward peak, the "
                 "fit's interior maximum (the paper's dz_max); 0: no interval")
      ->check(CLI::Range(0, 100000));
  return [a, &flags] { return RunDrift(*a, flags); };
}

}  // namespace tumbler::app
