#pragma once
// The HTML report of a Comparison: one self-contained file (figures embedded as base64 PNG,
// inline CSS and a tiny inline script, no external URL) that opens offline, plus the figures as
// PNG and PDF in "<report stem>_figures/" beside it for papers, and figures.json (the numbers
// behind them). Figures are drawn by matplotlib (report/figures.py, embedded in the library and
// run with Debian's /usr/bin/python3). Every file is written atomically (AtomicFile).
//
// When Python/matplotlib is unavailable or a figure fails, the report is still written: it says
// which figures are missing and why (ReportSummary::warnings, and in the page).
//
// The page's inline script sets, on load, <body data-images="loaded|broken"
// data-image-count="N" data-doc-height="px" data-figure-rects="[[x,y,w,h],...]"> so a headless
// browser can check every image decoded and where the figures are.
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "tumbler/report/compare.h"

namespace tumbler::report {

// Accuracy-cost benchmark results: what each value of a knob (a method, a step size, a
// resolution) costs in time and what it gives in accuracy. The file format is the "knob file"
// of docs/formats.md ("Accuracy-cost benchmark files"), written by every accuracy benchmark
// with --json FILE; the report draws one figure per knob.
struct KnobMetric {
  std::string key, label, unit;
  std::string kind = "error";  // "error" (>= 0, smaller is better) or "value" (a measured
                               // quantity without known truth, drawn with its CI)
};

struct KnobRow {
  std::string value;                                  // the knob's value as a label ("t_c/10", "gaussian")
  double time = 0.0;                                  // in Knob::time_unit; NaN = not measured
  bool is_default = false;                            // the project's default
  bool reference = false;                             // the cost the values are compared to (e.g. one engine step)
  std::map<std::string, double> metrics;              // metric key -> value (NaN = not measured)
  std::map<std::string, double> ci;                   // metric key -> 95 % half width
  std::vector<std::pair<std::string, double>> extra;  // more numbers for the table
  std::string note;
};

struct Knob {
  std::string key, name, unit;        // e.g. "dt", "time step", "s"
  std::string time_label, time_unit;  // e.g. "CPU time per simulated second", "s/s"
  std::string context;                // the knob's own conditions (optional)
  std::vector<KnobMetric> metrics;
  std::vector<KnobRow> rows;  // in knob order
};

struct BenchResults {
  std::filesystem::path path;
  std::string form;       // "knobs", "google-benchmark" or "rows"
  std::string benchmark;  // the program that wrote it (knob files), else the file's stem
  std::string context;    // machine, load, size ("2 CPUs, 2026-12-14" for Google Benchmark)
  std::vector<Knob> knobs;
};

// Reads a knob file ({"format": "tumbler-knobs", "knobs": [...]}), or one of the older forms as
// one knob whose values are the rows: Google Benchmark JSON (--benchmark_out_format=json; time
// from real_time + time_unit, the first counter whose name contains "err", "rms" or "bias" is
// the row's error) or a plain {"rows": [...]} / [...] list of objects with "name"/"method", a
// time ("time_s", "seconds", "wall_seconds" or "real_time" + "time_unit") and numeric counters.
// Throws InputError if the file cannot be read, is not JSON, or is a knob file that breaks the
// format (naming the place); an unrecognised layout gives zero knobs.
BenchResults ReadBench(const std::filesystem::path& path);

// How the report names the files it read: the path relative to the report's folder when the
// file lies below it, else its file name; never an absolute path, so a report folder can be
// moved or sent.
class PathNamer {
 public:
  explicit PathNamer(std::filesystem::path report_dir);
  std::string Name(const std::filesystem::path& p) const;
  // `text` with every absolute path of this machine in it (a token that starts with '/', holds
  // another '/', and exists or lies in an existing folder) replaced by Name(path); HDF5 dataset
  // paths such as /observations/passes stay.
  std::string Scrub(const std::string& text) const;

 private:
  std::filesystem::path dir_;  // absolute, normalised
};

struct ReportOptions {
  std::filesystem::path output;              // the HTML file
  std::filesystem::path figures_dir;         // empty: "<output stem>_figures" beside the output
  std::vector<std::filesystem::path> bench;  // benchmark files (ReadBench), one figure per knob
  bool paper = true;                         // draw the paper's values as a third series where the
                                             // paper has them (report/src/paper_values.cpp)
  std::string python = "/usr/bin/python3";   // interpreter with matplotlib, numpy
  std::filesystem::path script;              // empty: the figures.py embedded in the library
  bool draw_figures = true;                  // false: no Python; the report says figures are off
  std::string title = "tumbler: experiment vs simulation";

  bool IsValid(std::string* why) const;
};

struct ReportSummary {
  std::filesystem::path report;  // the HTML written
  std::filesystem::path figures_dir;
  std::vector<std::filesystem::path> figures;  // every PNG and PDF written
  std::vector<std::string> figure_names;       // e.g. "drift", "band"
  std::vector<std::string> missing;            // what the report could not show
  std::vector<std::string> warnings;           // comparison + figure warnings
  std::size_t bins_compared = 0, bins_agree = 0;
  std::string summary;  // the comparison's one line
};

// Draws the figures, assembles the HTML and writes everything. Throws InputError when the
// output folder cannot be written or !options.IsValid (and for an unreadable bench file).
ReportSummary WriteReport(const Comparison& comparison, const ReportOptions& options);

// Pieces, exposed for tests.
std::string Base64Encode(const std::string& bytes);
// The JSON figures.py reads (see its docstring), as text. `paper`: add the paper's series.
std::string FigureDataJson(const Comparison& comparison, const std::vector<BenchResults>& bench, bool paper = true);
// The name of the figure of the k-th knob (1-based, counted over all benchmark files in order),
// e.g. "knob_2_band_accuracy_bins".
std::string KnobFigureName(std::size_t k, const std::string& benchmark, const std::string& key);
// The figures.py text embedded at build time.
const std::string& EmbeddedFigureScript();

}  // namespace tumbler::report
