// `tumbler fit DATA --peaks K --baseline none|constant|linear|exponential [--start v,...]`:
// Gaussian peaks on a baseline fitted to a two-column text file (x y; '#' starts a comment).
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.h"
#include "output.h"
#include "tumbler/core/error.h"
#include "tumbler/core/input_file.h"
#include "tumbler/core/peak_fit.h"

namespace tumbler::app {
namespace {

struct FitArgs {
  std::string data;
  int peaks = 1;
  std::string baseline = "constant";
  std::vector<double> start;
  std::string loss = "none";
  double loss_scale = 0.0;
  std::string derivatives = "analytic";
  int max_iterations = 500;
  int extra_starts = 6;
};

// Reads "x y" lines; blank lines and '#' comments (whole or trailing) are skipped; commas count
// as separators. Any other line, or a non-finite number, is an InputError naming file:line.
void ReadTwoColumns(const std::string& path, std::vector<double>* x, std::vector<double>* y) {
  CheckInputFile(path, "a data file of two columns (x y)");
  std::ifstream f(path);
  if (!f) throw InputError(fmt::format("{}: cannot open the data file", path));
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    std::string s = line.substr(0, line.find('#'));
    for (char& c : s)
      if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
    if (s.find_first_not_of(' ') == std::string::npos) continue;
    const char* p = s.c_str();
    double v[2];
    int got = 0;
    bool bad = false;
    while (true) {
      while (*p == ' ') ++p;
      if (*p == '\0') break;
      char* end = nullptr;
      errno = 0;
      const double d = std::strtod(p, &end);
      if (end == p || (*end != ' ' && *end != '\0')) {
        bad = true;
        break;
      }
      if (!std::isfinite(d))
        throw InputError(fmt::format("{}:{}: expected finite numbers (x y), got '{}'", path, lineno, line));
      if (got < 2) v[got] = d;
      ++got;
      p = end;
    }
    if (bad || got != 2)
      throw InputError(fmt::format("{}:{}: expected two numbers (x y), got '{}'", path, lineno, line));
    x->push_back(v[0]);
    y->push_back(v[1]);
  }
  if (f.bad()) throw InputError(fmt::format("{}: read error", path));
}

int RunFit(const FitArgs& a, const GlobalFlags& flags) {
  core::PeakFitOptions o;
  o.num_peaks = a.peaks;
  if (!core::ParseBaseline(a.baseline, &o.baseline))
    throw InputError(fmt::format("--baseline: expected none, constant, linear or exponential, got '{}'", a.baseline));
  if (a.loss == "none")
    o.loss = core::RobustLoss::kNone;
  else if (a.loss == "huber")
    o.loss = core::RobustLoss::kHuber;
  else if (a.loss == "cauchy")
    o.loss = core::RobustLoss::kCauchy;
  else
    throw InputError(fmt::format("--loss: expected none, huber or cauchy, got '{}'", a.loss));
  if (a.derivatives == "analytic")
    o.derivatives = core::Derivatives::kAnalytic;
  else if (a.derivatives == "automatic")
    o.derivatives = core::Derivatives::kAutomatic;
  else
    throw InputError(fmt::format("--derivatives: expected analytic or automatic, got '{}'", a.derivatives));
  o.loss_scale = a.loss_scale;
  o.start = a.start;
  o.max_iterations = a.max_iterations;
  o.max_extra_starts = a.extra_starts;
  std::string why;
  if (!o.IsValid(&why)) {
    // Name the option rather than the struct field.
    std::string opt = why.rfind("num_peaks", 0) == 0        ? "--peaks"
                      : why.rfind("start", 0) == 0          ? "--start"
                      : why.rfind("loss_scale", 0) == 0     ? "--loss-scale"
                      : why.rfind("max_iterations", 0) == 0 ? "--max-iterations"
                      : why.rfind("max_extra", 0) == 0      ? "--extra-starts"
                                                            : "option";
    throw InputError(fmt::format("{}: {}", opt, why));
  }

  std::vector<double> x, y;
  ReadTwoColumns(a.data, &x, &y);
  if (static_cast<int>(x.size()) < o.NumParameters())
    throw InputError(
        fmt::format("{}: {} data points, but {} peak(s) on a {} baseline have {} parameters: need at least "
                    "as many points as parameters",
                    a.data, x.size(), o.num_peaks, core::BaselineName(o.baseline), o.NumParameters()));

  const core::PeakFitResult r = core::FitPeaks(x, y, o);

  if (flags.json) {
    nlohmann::json j;
    j["converged"] = r.converged;
    j["rss"] = JsonNumber(r.rss);
    j["iterations"] = r.iterations;
    j["message"] = r.message;
    j["starts"] = r.starts_tried;
    j["points"] = r.num_points;
    j["parameters"] = r.num_parameters;
    j["residual_variance"] = JsonNumber(r.residual_variance);
    j["errors_ok"] = r.covariance_ok;
    j["errors_message"] = r.covariance_message;
    j["baseline_kind"] = core::BaselineName(r.baseline_kind);
    nlohmann::json b = nlohmann::json::object();
    const auto names = core::BaselineParameterNames(r.baseline_kind);
    for (size_t i = 0; i < names.size(); ++i) {
      b[names[i]] = JsonNumber(r.baseline[i]);
      b[names[i] + "_err"] = JsonNumber(r.baseline_err[i]);
    }
    j["baseline"] = b;
    nlohmann::json peaks = nlohmann::json::array();
    for (size_t k = 0; k < r.peaks.size(); ++k) {
      peaks.push_back({{"amplitude", JsonNumber(r.peaks[k].amplitude)},
                       {"center", JsonNumber(r.peaks[k].center)},
                       {"sigma", JsonNumber(r.peaks[k].sigma)},
                       {"amplitude_err", JsonNumber(r.peak_errs[k].amplitude)},
                       {"center_err", JsonNumber(r.peak_errs[k].center)},
                       {"sigma_err", JsonNumber(r.peak_errs[k].sigma)}});
    }
    j["peaks"] = peaks;
    PrintJson(j);
  } else {
    std::printf("%s\n", r.BriefReport().c_str());
    const auto names = core::BaselineParameterNames(r.baseline_kind);
    for (size_t i = 0; i < names.size(); ++i)
      std::printf("  baseline %s = %.10g +- %.3g\n", names[i].c_str(), r.baseline[i], r.baseline_err[i]);
    for (size_t k = 0; k < r.peaks.size(); ++k)
      std::printf("  peak %zu: amplitude %.10g +- %.3g, center %.10g +- %.3g, sigma %.10g +- %.3g\n", k + 1,
                  r.peaks[k].amplitude, r.peak_errs[k].amplitude, r.peaks[k].center, r.peak_errs[k].center,
                  r.peaks[k].sigma, r.peak_errs[k].sigma);
  }
  return 0;
}

}  // namespace

Action AttachFit(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<FitArgs>();
  cmd.add_option("DATA", a->data, "Two-column text file: x y per line ('#' comments); units are the file's own")
      ->required();
  cmd.add_option("--peaks", a->peaks, "Number of Gaussian peaks K (count, >= 1)")->capture_default_str();
  cmd.add_option("--baseline", a->baseline,
                 "Baseline: none | constant (c) | linear (c0 + c1 x) | exponential "
                 "(scale exp(-rate x)); units of y, y/x, 1/x")
      ->capture_default_str();
  cmd.add_option("--start", a->start,
                 "Start values, comma separated: baseline parameters in the order of the JSON "
                 "keys, then amplitude (y units), center (x units), sigma (x units) per peak")
      ->delimiter(',');
  cmd.add_option("--loss", a->loss, "Robust loss: none | huber | cauchy")->capture_default_str();
  cmd.add_option("--loss-scale", a->loss_scale, "Robust loss scale (y units); 0 = 2x the noise estimated from the data")
      ->capture_default_str();
  cmd.add_option("--derivatives", a->derivatives, "Jacobian: analytic | automatic")->capture_default_str();
  cmd.add_option("--max-iterations", a->max_iterations, "LM iterations per start (count)")->capture_default_str();
  cmd.add_option("--extra-starts", a->extra_starts, "Extra starts tried when a solve fails or fits poorly (count)")
      ->capture_default_str();
  return [a, &flags] { return RunFit(*a, flags); };
}

}  // namespace tumbler::app
