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
#include <string>
#include <vector>

#include "tumbler/report/compare.h"

namespace tumbler::report {

// One row of benchmark results: what a method's accuracy cost in time.
struct BenchRow {
  std::string name;
  double time_s = 0.0;        // wall (real) time per iteration, s; NaN if not given
  double error = 0.0;         // the error counter; NaN if none
  std::string error_label;    // the counter's name, e.g. "rms_px"
  std::vector<std::pair<std::string, double>> counters;  // every other numeric field
};

struct BenchResults {
  std::filesystem::path path;
  std::string context;           // e.g. "2 CPUs, 2026-12-14" from a Google Benchmark context
  std::vector<BenchRow> rows;
};

// Reads Google Benchmark JSON (--benchmark_out_format=json: {"context", "benchmarks": [...]},
// time from real_time + time_unit, error = the first counter whose name contains "err", "rms"
// or "bias"), or a plain {"rows": [...]} / [...] list of objects with "name"/"method", a time
// ("time_s", "seconds", "wall_seconds" or "real_time" + "time_unit") and numeric counters.
// Throws InputError if the file cannot be read or is not JSON; an unrecognised layout gives
// zero rows.
BenchResults ReadBench(const std::filesystem::path& path);

struct ReportOptions {
  std::filesystem::path output;        // the HTML file
  std::filesystem::path figures_dir;   // empty: "<output stem>_figures" beside the output
  std::filesystem::path bench;         // optional benchmark JSON (ReadBench)
  std::string python = "/usr/bin/python3";  // interpreter with matplotlib, numpy
  std::filesystem::path script;        // empty: the figures.py embedded in the library
  bool draw_figures = true;            // false: no Python; the report says figures are off
  std::string title = "tumbler: experiment vs simulation";

  bool IsValid(std::string* why) const;
};

struct ReportSummary {
  std::filesystem::path report;                  // the HTML written
  std::filesystem::path figures_dir;
  std::vector<std::filesystem::path> figures;    // every PNG and PDF written
  std::vector<std::string> figure_names;         // e.g. "drift", "band"
  std::vector<std::string> missing;              // what the report could not show
  std::vector<std::string> warnings;             // comparison + figure warnings
  std::size_t bins_compared = 0, bins_agree = 0;
  std::string summary;                           // the comparison's one line
};

// Draws the figures, assembles the HTML and writes everything. Throws InputError when the
// output folder cannot be written or !options.IsValid (and for an unreadable bench file).
ReportSummary WriteReport(const Comparison& comparison, const ReportOptions& options);

// Pieces, exposed for tests.
std::string Base64Encode(const std::string& bytes);
std::string HtmlEscape(const std::string& text);
// The JSON figures.py reads (see its docstring), as text.
std::string FigureDataJson(const Comparison& comparison, const BenchResults* bench);
// The figures.py text embedded at build time.
const std::string& EmbeddedFigureScript();

}  // namespace tumbler::report
