#pragma once
// What `tumbler fit-material` writes: FIT.json (and --json on stdout) and the HTML report with
// the misfit landscape.
//
// FIT.json: { "parameters": { KEY: { "value", "interval": [lo, hi], "standard_error",
//   "identifiable", "range": [lo, hi], "note" } }, "correlation": { "keys", "matrix" },
//   "flat_directions", "chi2_min", "dof", "scale2", "threshold", "observables": [ { "key",
//   "family", "unit", "experiment", "experiment_se", "noise_sd", "uncertainty", "fitted", "pull",
//   "sensitivity" } ], "evaluations": [ { KEY: value..., "misfit", "cpu_seconds", "cached",
//   "run", "simulated": { key: value } } ], "cpu_seconds", "method", "warnings", ... }
// A parameter that is not identifiable has "value": null.
#include <string>

#include <nlohmann/json.hpp>

#include "tumbler/material/fit_material.h"

namespace tumbler::material {

nlohmann::json FitJson(const FitMaterialResult& result);

// A self-contained HTML page: the fitted values and intervals, the misfit landscape (an SVG heat
// map of chi2 over the first two parameters with the design's runs, the fit and its interval; a
// chi2 curve for one parameter), the observables with their pulls, and every run.
std::string FitReportHtml(const FitMaterialResult& result);

}  // namespace tumbler::material
