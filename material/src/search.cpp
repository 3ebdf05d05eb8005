#include "tumbler/material/search.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <nlopt.hpp>

namespace tumbler::material {

std::optional<Method> ParseMethod(std::string_view name) {
  if (name == "factorial") return Method::kFactorial;
  if (name == "bobyqa") return Method::kBobyqa;
  if (name == "nelder-mead") return Method::kNelderMead;
  return std::nullopt;
}

std::string_view MethodName(Method method) {
  switch (method) {
    case Method::kFactorial:
      return "factorial";
    case Method::kBobyqa:
      return "bobyqa";
    case Method::kNelderMead:
      return "nelder-mead";
  }
  return "?";
}

namespace {

struct Recorder {
  const std::function<double(const std::vector<double>&)>* objective;
  SearchResult* result;
};

double Trampoline(const std::vector<double>& u, std::vector<double>& /*grad: derivative-free*/, void* data) {
  auto* r = static_cast<Recorder*>(data);
  const double v = (*r->objective)(u);
  r->result->points.push_back(u);
  r->result->values.push_back(v);
  // NLopt stops on a NaN; a run that measured nothing is as bad as the worst seen so far.
  if (!std::isfinite(v)) return std::numeric_limits<double>::max();
  return v;
}

std::string StopReason(nlopt::result code) {
  switch (code) {
    case nlopt::MAXEVAL_REACHED:
      return "the budget of runs was spent";
    case nlopt::XTOL_REACHED:
      return "the steps became smaller than the tolerance";
    case nlopt::FTOL_REACHED:
      return "the misfit stopped changing";
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
      return "converged";
    default:
      return fmt::format("NLopt result {}", static_cast<int>(code));
  }
}

}  // namespace

SearchResult MinimizeNoisy(int k, const SearchOptions& options,
                           const std::function<double(const std::vector<double>&)>& objective) {
  if (options.method == Method::kFactorial) throw std::invalid_argument("MinimizeNoisy: factorial is not a search");
  if (k < 1) throw std::invalid_argument("MinimizeNoisy: no parameter");
  if (options.budget < k + 2)
    throw std::invalid_argument(
        fmt::format("MinimizeNoisy: a budget of {} runs is below k + 2 = {}", options.budget, k + 2));
  SearchResult result;
  Recorder recorder{&objective, &result};
  nlopt::opt opt(options.method == Method::kBobyqa ? nlopt::LN_BOBYQA : nlopt::LN_NELDERMEAD, static_cast<unsigned>(k));
  opt.set_lower_bounds(std::vector<double>(k, -1.0));
  opt.set_upper_bounds(std::vector<double>(k, 1.0));
  opt.set_min_objective(Trampoline, &recorder);
  opt.set_maxeval(options.budget);
  opt.set_xtol_abs(options.tolerance);
  opt.set_initial_step(std::vector<double>(k, options.initial_step));
  std::vector<double> u(k, 0.0);
  double value = 0.0;
  try {
    result.stop = StopReason(opt.optimize(u, value));
  } catch (const nlopt::roundoff_limited&) {
    result.stop = "roundoff limited (the misfit's noise)";
  } catch (const nlopt::forced_stop&) {
    result.stop = "stopped";
  }
  result.best_value = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < result.values.size(); ++i)
    if (std::isfinite(result.values[i]) && result.values[i] < result.best_value) {
      result.best_value = result.values[i];
      result.best = result.points[i];
    }
  if (result.best.empty()) result.best = u;
  return result;
}

}  // namespace tumbler::material
