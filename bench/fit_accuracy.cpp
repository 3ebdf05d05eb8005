// Accuracy vs cost of the peak fitter: NIST StRD Gauss1/Gauss2 (truth = certified values) and
// synthetic band profiles with known truth (Gaussian band on a linear baseline, noise, several
// seeds; with and without 5 % gross outliers), for each method: analytic vs automatic
// derivatives, given vs automatic start, with and without a robust (Cauchy) loss.
// Prints ONE table: parameter error and wall time per fit. --json FILE writes the knob file
// (docs/formats.md): the Jacobian, the loss and the start, each value with the others at their
// defaults, against CPU time per fit.
//
//   build/<dir>/bench/fit_accuracy [repetitions] [--json FILE]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "knob_file.h"
#include "tumbler/core/peak_fit.h"

using tumbler::core::Baseline;
using tumbler::core::Derivatives;
using tumbler::core::FitPeaks;
using tumbler::core::PeakFitOptions;
using tumbler::core::PeakFitResult;
using tumbler::core::RobustLoss;

namespace {

struct Problem {
  std::vector<double> x, y;
  std::vector<double> truth;  // packed
  std::vector<double> given;  // a user start
  double cert_rss = 0;        // NIST only
};

struct Dataset {
  std::string name;
  Baseline baseline;
  int peaks;
  std::vector<Problem> problems;  // several seeds for synthetic sets
};

Problem ReadNist(const std::string& file) {
  Problem p;
  std::ifstream f(std::string(TUMBLER_SOURCE_DIR) + "/tests/data/nist/" + file);
  if (!f) {
    std::fprintf(stderr, "cannot open %s\n", file.c_str());
    std::exit(1);
  }
  std::string line;
  bool data = false;
  double s1[8] = {}, cert[8] = {};
  while (std::getline(f, line)) {
    std::istringstream ss(line);
    if (data) {
      double yv, xv;
      if (ss >> yv >> xv) {
        p.y.push_back(yv);
        p.x.push_back(xv);
      }
      continue;
    }
    if (line.find("Data:") != std::string::npos && line.find(" y ") != std::string::npos) {
      data = true;
      continue;
    }
    std::string b, eq;
    double a, c, d, e;
    if (ss >> b >> eq >> a >> c >> d >> e && b.size() == 2 && b[0] == 'b' && eq == "=") {
      s1[b[1] - '1'] = a;
      cert[b[1] - '1'] = d;
    }
    const std::string key = "Residual Sum of Squares:";
    if (line.find(key) != std::string::npos) p.cert_rss = std::stod(line.substr(line.find(key) + key.size()));
  }
  auto ours = [](const double* b) {
    const double r2 = std::sqrt(2.0);
    return std::vector<double>{b[0], b[1], b[2], b[3], b[4] / r2, b[5], b[6], b[7] / r2};
  };
  p.truth = ours(cert);
  p.given = ours(s1);
  return p;
}

Problem Band(unsigned seed, bool outliers) {
  Problem p;
  const double c0 = 20.0, c1 = 0.05, a = 60.0, mu = 157.3, sigma = 18.0, noise = 3.0;
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd(0.0, noise);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  for (int i = 0; i < 320; ++i) {
    const double x = i, u = (x - mu) / sigma;
    double y = c0 + c1 * x + a * std::exp(-0.5 * u * u) + nd(gen);
    if (outliers && ud(gen) < 0.05) y += (ud(gen) < 0.5 ? -1 : 1) * (40.0 + 40.0 * ud(gen));
    p.x.push_back(x);
    p.y.push_back(y);
  }
  p.truth = {c0, c1, a, mu, sigma};
  p.given = {0.8 * c0, 0.0, 0.7 * a, mu + 0.6 * sigma, 1.4 * sigma};
  return p;
}

struct Row {
  double max_rel_err = 0;  // mean over problems of max_i |p_i - t_i| / |t_i|
  double center_err = 0;   // RMS over problems of max_k |mu_k - mu_k,true| (x units)
  double rss_rel = 0;      // NIST: max |rss / certified - 1|
  double ms = 0;           // wall time per fit
  double cpu_ms = 0;       // CPU time per fit (the machine is shared: wall time is noisy)
  int converged = 0, total = 0;
};

Row Run(const Dataset& d, Derivatives der, bool given, RobustLoss loss, int reps) {
  Row row;
  double ce2 = 0;
  for (const Problem& pr : d.problems) {
    PeakFitOptions o;
    o.baseline = d.baseline;
    o.num_peaks = d.peaks;
    o.derivatives = der;
    o.loss = loss;
    if (given) o.start = pr.given;
    PeakFitResult r;
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    for (int i = 0; i < reps; ++i) r = FitPeaks(pr.x, pr.y, o);
    const std::clock_t c1 = std::clock();
    const auto t1 = std::chrono::steady_clock::now();
    row.ms += std::chrono::duration<double, std::milli>(t1 - t0).count() / reps;
    row.cpu_ms += 1000.0 * static_cast<double>(c1 - c0) / CLOCKS_PER_SEC / reps;
    ++row.total;
    row.converged += r.converged;
    double worst = 0;
    for (size_t i = 0; i < pr.truth.size(); ++i)
      worst = std::max(worst, std::abs(r.parameters[i] - pr.truth[i]) / std::abs(pr.truth[i]));
    row.max_rel_err += worst / d.problems.size();
    const int b = tumbler::core::BaselineParameterCount(d.baseline);
    double cw = 0;
    for (int k = 0; k < d.peaks; ++k)
      cw = std::max(cw, std::abs(r.parameters[b + 3 * k + 1] - pr.truth[b + 3 * k + 1]));
    ce2 += cw * cw / d.problems.size();
    if (pr.cert_rss > 0) row.rss_rel = std::max(row.rss_rel, std::abs(r.rss / pr.cert_rss - 1.0));
  }
  row.ms /= d.problems.size();
  row.cpu_ms /= d.problems.size();
  row.center_err = std::sqrt(ce2);
  return row;
}

// The table of every data set x loss x start x Jacobian (stdout).
void PrintTable(const std::vector<Dataset>& sets, int reps) {
  std::printf(
      "fit_accuracy: %d repetitions per fit; truth = NIST certified values, or the "
      "generating parameters of the synthetic bands (noise sigma 3, 320 points).\n",
      reps);
  std::printf(
      "max rel err = mean over seeds of max_i |p_i - truth_i|/|truth_i|; center err = "
      "RMS over seeds of |mu - mu_true| (x units); rss rel = |rss/rss_cert - 1|.\n\n");
  std::printf("| %-17s | %-9s | %-9s | %-6s | %-5s | %-12s | %-11s | %-9s | %-9s | %-9s |\n", "data set", "jacobian",
              "start", "loss", "conv", "max rel err", "center err", "rss rel", "wall ms", "cpu ms");
  std::printf(
      "|-------------------|-----------|-----------|--------|-------|--------------|-------"
      "------|-----------|-----------|-----------|\n");
  for (const Dataset& d : sets) {
    for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kCauchy}) {
      for (bool given : {true, false}) {
        for (Derivatives der : {Derivatives::kAnalytic, Derivatives::kAutomatic}) {
          const Row r = Run(d, der, given, loss, reps);
          char rss[32];
          if (d.problems[0].cert_rss > 0)
            std::snprintf(rss, sizeof rss, "%.2e", r.rss_rel);
          else
            std::snprintf(rss, sizeof rss, "-");
          std::printf("| %-17s | %-9s | %-9s | %-6s | %2d/%-2d | %12.3e | %11.3e | %-9s | %9.3f | %9.3f |\n",
                      d.name.c_str(), der == Derivatives::kAnalytic ? "analytic" : "automatic",
                      given ? "given" : "automatic", loss == RobustLoss::kNone ? "none" : "cauchy", r.converged,
                      r.total, r.max_rel_err, r.center_err, rss, r.ms, r.cpu_ms);
        }
      }
    }
  }
}

}  // namespace

// fit_accuracy [REPS] [--json FILE]: FILE gets the knob file `tumbler compare --bench FILE`
// draws as "what accuracy costs in time".
int main(int argc, char** argv) {
  int reps = 20;
  std::string json_path;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--json") && a + 1 < argc)
      json_path = argv[++a];
    else
      reps = std::max(1, std::atoi(argv[a]));
  }
  const int seeds = 8;
  std::vector<Dataset> sets;
  sets.push_back({"NIST Gauss1", Baseline::kExponential, 2, {ReadNist("Gauss1.dat")}});
  sets.push_back({"NIST Gauss2", Baseline::kExponential, 2, {ReadNist("Gauss2.dat")}});
  Dataset band{"band (8 seeds)", Baseline::kLinear, 1, {}};
  Dataset band_out{"band+5% outliers", Baseline::kLinear, 1, {}};
  for (int s = 1; s <= seeds; ++s) {
    band.problems.push_back(Band(100 + s, false));
    band_out.problems.push_back(Band(200 + s, true));
  }
  sets.push_back(band);
  sets.push_back(band_out);

  PrintTable(sets, reps);
  // The knob file: each knob's values with the other two at PeakFitOptions' defaults.
  const PeakFitOptions def;
  tumbler::bench::KnobFile file("fit_accuracy",
                                fmt::format("NIST StRD Gauss1/Gauss2 and synthetic bands (8 seeds, 320 points, noise "
                                            "sigma 3; with 5 % gross outliers), {} repetitions per fit, CPU time",
                                            reps));
  const tumbler::bench::KnobTime time{"CPU time per fit, mean over the 4 data sets", "s"};
  struct Setting {
    std::string label;
    Derivatives der;
    bool given;
    RobustLoss loss;
  };
  auto add = [&](const std::string& key, const std::string& name, const std::vector<Setting>& values) {
    auto& k = file.Add(key, name, "", time);
    k.AddMetric("gauss1", "max rel. parameter error, NIST Gauss1", "1")
        .AddMetric("gauss2", "max rel. parameter error, NIST Gauss2", "1")
        .AddMetric("band", "centre error, synthetic band (RMS over seeds)", "points")
        .AddMetric("band_outliers", "centre error, band + 5 % outliers", "points");
    for (const Setting& v : values) {
      double cpu = 0;
      std::vector<Row> r;
      for (const Dataset& d : sets) {
        r.push_back(Run(d, v.der, v.given, v.loss, reps));
        cpu += r.back().cpu_ms * 1e-3 / sets.size();
      }
      auto& row = k.Row(v.label, cpu)
                      .Set("gauss1", r[0].max_rel_err)
                      .Set("gauss2", r[1].max_rel_err)
                      .Set("band", r[2].center_err)
                      .Set("band_outliers", r[3].center_err);
      int conv = 0, total = 0;
      for (const Row& x : r) {
        conv += x.converged;
        total += x.total;
      }
      row.Extra("converged", conv).Extra("fits", total);
      if (v.der == def.derivatives && v.given == !def.start.empty() && v.loss == def.loss) row.Default();
    }
  };
  const bool gs = !def.start.empty();
  add("derivatives", "Jacobian",
      {{"analytic", Derivatives::kAnalytic, gs, def.loss},
       {"automatic (Ceres autodiff)", Derivatives::kAutomatic, gs, def.loss}});
  add("loss", "loss",
      {{"none", def.derivatives, gs, RobustLoss::kNone},
       {"huber", def.derivatives, gs, RobustLoss::kHuber},
       {"cauchy", def.derivatives, gs, RobustLoss::kCauchy}});
  add("start", "start values",
      {{"automatic (from the data)", def.derivatives, false, def.loss},
       {"given (NIST: start 1; bands: 0.6 sigma off)", def.derivatives, true, def.loss}});
  if (!json_path.empty() && !file.Write(json_path)) return 2;
  return 0;
}
