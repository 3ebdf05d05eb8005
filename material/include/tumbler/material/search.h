#pragma once
// How a material fit chooses its runs: a full factorial design fixed in advance, or a
// derivative-free optimiser (NLopt's BOBYQA or Nelder-Mead) that picks each next run from the
// misfits of the runs before it. Either way the runs it made are then handed to the same
// estimator (estimate.h), so the methods differ only in where they put a given number of runs.
//
//   SearchOptions s;  s.method = Method::kBobyqa;  s.budget = 25;
//   SearchResult r = MinimizeNoisy(2, s, [&](const std::vector<double>& u) { return Misfit(u); });
//
// The search runs in the unit box u in [-1, 1]^k (each parameter's range mapped onto [-1, 1]) from
// its centre. The objective of a DEM fit is noisy (each run has its own seed): an optimiser reads
// the noise as slope, which is what the comparison in bench/fit_material_method.sh measures.
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tumbler::material {

enum class Method { kFactorial, kBobyqa, kNelderMead };

std::optional<Method> ParseMethod(std::string_view name);  // "factorial" | "bobyqa" | "nelder-mead"
std::string_view MethodName(Method method);

struct SearchOptions {
  Method method = Method::kBobyqa;  // an NLopt method (kFactorial is not a search)
  int budget = 9;                   // at most this many objective evaluations (>= k + 2)
  double initial_step = 0.5;        // in u: a quarter of each range
  double tolerance = 1e-3;          // stop when a step moves every u by less than this
};

struct SearchResult {
  std::vector<std::vector<double>> points;  // every u the objective was evaluated at, in order
  std::vector<double> values;               // the objective there
  std::vector<double> best;                 // the u of the lowest value
  double best_value = 0.0;
  std::string stop;  // why the optimiser stopped, in words
};

// Minimises objective(u) over [-1, 1]^k. Throws std::invalid_argument for kFactorial, k < 1 or a
// budget below k + 2 (BOBYQA's smallest model needs that many points).
SearchResult MinimizeNoisy(int k, const SearchOptions& options,
                           const std::function<double(const std::vector<double>&)>& objective);

}  // namespace tumbler::material
