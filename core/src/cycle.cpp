#include "tumbler/core/cycle.h"

#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler::core {

bool CycleFitOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!std::isfinite(min_offset) || !std::isfinite(max_offset) || !(max_offset > min_offset))
    return fail(
        fmt::format("cycle fit: expected min_offset < max_offset (in T), got {} and {}", min_offset, max_offset));
  if (!(step > 0) || !std::isfinite(step))
    return fail(fmt::format("cycle fit: expected a step > 0 (in T), got {}", step));
  if (!(window > 0 && window < 0.5))
    return fail(fmt::format("cycle fit: expected a window in (0, 0.5), got {}", window));
  if (max_passes < 1) return fail(fmt::format("cycle fit: expected max_passes >= 1, got {}", max_passes));
  if (min_pairs < 1) return fail(fmt::format("cycle fit: expected min_pairs >= 1, got {}", min_pairs));
  if (refine_iterations < 0) return fail("cycle fit: expected refine_iterations >= 0");
  return true;
}

namespace {

struct Vote {
  int pairs = 0, matched = 0;
  double fraction() const { return pairs > 0 ? static_cast<double>(matched) / pairs : std::nan(""); }
};

Vote Count(std::span<const double> dt, std::span<const double> tau, double offset, double window, int max_passes) {
  Vote v;
  for (std::size_t i = 0; i < dt.size(); ++i) {
    const double c = tau[i] + offset;
    if (!(c > 0) || !std::isfinite(dt[i])) continue;
    const double k = dt[i] / c;
    if (!(k > 0.5) || k > max_passes + 0.5) continue;
    ++v.pairs;
    if (std::abs(k - std::round(k)) <= window) ++v.matched;
  }
  return v;
}

}  // namespace

double IntegerFraction(std::span<const double> dt, std::span<const double> tau_geom, double offset, double window,
                       int max_passes, int* pairs) {
  const Vote v = Count(dt, tau_geom, offset, window, max_passes);
  if (pairs) *pairs = v.pairs;
  return v.fraction();
}

CycleFit FitCycleOffset(std::span<const double> dt, std::span<const double> tau_geom, double period,
                        const CycleFitOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  if (dt.size() != tau_geom.size())
    throw InputError(fmt::format("cycle fit: {} intervals but {} stays", dt.size(), tau_geom.size()));
  if (!(period > 0) || !std::isfinite(period))
    throw InputError(fmt::format("cycle fit: expected a period > 0 s, got {}", period));

  // Grid search: the best fraction (ties: more matched intervals), and the widest run of
  // consecutive grid points that reach it (a plateau's middle is the most robust choice).
  const int steps = static_cast<int>(std::floor((o.max_offset - o.min_offset) / o.step + 1e-9));
  std::vector<double> frac(steps + 1, -1.0);
  std::vector<int> matched(steps + 1, -1);
  double best = -1.0;
  int best_matched = -1;
  for (int k = 0; k <= steps; ++k) {
    const Vote v = Count(dt, tau_geom, (o.min_offset + k * o.step) * period, o.window, o.max_passes);
    if (v.pairs < o.min_pairs) continue;
    frac[k] = v.fraction();
    matched[k] = v.matched;
    if (frac[k] > best + 1e-12 || (std::abs(frac[k] - best) <= 1e-12 && v.matched > best_matched)) {
      best = frac[k];
      best_matched = v.matched;
    }
  }
  int best_lo = -1, best_hi = -1;
  for (int k = 0; k <= steps;) {
    if (!(best >= 0 && std::abs(frac[k] - best) <= 1e-12 && matched[k] == best_matched)) {
      ++k;
      continue;
    }
    int j = k;
    while (j + 1 <= steps && std::abs(frac[j + 1] - best) <= 1e-12 && matched[j + 1] == best_matched) ++j;
    if (best_lo < 0 || j - k > best_hi - best_lo) best_lo = k, best_hi = j;
    k = j + 1;
  }
  CycleFit fit;
  if (best < 0 || best_lo < 0) {
    const Vote v = Count(dt, tau_geom, 0.5 * (o.min_offset + o.max_offset) * period, o.window, o.max_passes);
    fit.pairs = v.pairs;
    fit.note = fmt::format("{} intervals of 1 to {} cycles, fewer than the {} needed to estimate the cycle", v.pairs,
                           o.max_passes, o.min_pairs);
    return fit;
  }
  double offset = (o.min_offset + 0.5 * (best_lo + best_hi) * o.step) * period;

  // Weighted least squares on the assigned integers.
  for (int it = 0; it < o.refine_iterations; ++it) {
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < dt.size(); ++i) {
      const double c = tau_geom[i] + offset;
      if (!(c > 0) || !std::isfinite(dt[i])) continue;
      const double k = dt[i] / c;
      const double n = std::round(k);
      if (n < 1 || n > o.max_passes || std::abs(k - n) > o.window) continue;
      num += dt[i] - n * tau_geom[i];
      den += n;
    }
    if (!(den > 0)) break;
    const double next = num / den;
    if (!std::isfinite(next)) break;
    const bool done = std::abs(next - offset) < 1e-12 * period;
    offset = next;
    if (done) break;
  }
  const Vote v = Count(dt, tau_geom, offset, o.window, o.max_passes);
  fit.ok = true;
  fit.offset = offset;
  fit.pairs = v.pairs;
  fit.matched = v.matched;
  fit.fraction = v.fraction();
  return fit;
}

ResidenceCycle CycleFromResidence(const ObservationTable& t, const Tumbler& tumbler, double level) {
  ResidenceCycle r;
  for (const char* c : {"tau_over_T", "tau_fl_over_T", "z"}) {
    const Column* col = t.Find(c);
    if (col == nullptr || col->type != ColumnType::kFloat64) {
      r.note = fmt::format("table {}: no float64 column '{}'", t.name, c);
      return r;
    }
  }
  const std::vector<double>& tau = t.Real("tau_over_T");
  const std::vector<double>& fl = t.Real("tau_fl_over_T");
  const std::vector<double>& z = t.Real("z");
  std::vector<double> off, cyc;
  for (std::size_t i = 0; i < t.rows(); ++i) {
    if (!std::isfinite(tau[i]) || !std::isfinite(fl[i]) || !std::isfinite(z[i])) continue;
    if (std::abs(z[i]) >= tumbler.half_width()) continue;
    cyc.push_back(tau[i] + fl[i]);
    off.push_back(cyc.back() - TauOverT(tumbler.Radius(z[i]), level));
  }
  r.cycles = static_cast<int>(off.size());
  if (off.empty()) {
    r.note = fmt::format("table {}: no complete cycle", t.name);
    return r;
  }
  double m = 0, mc = 0;
  for (std::size_t i = 0; i < off.size(); ++i) {
    m += off[i] / off.size();
    mc += cyc[i] / cyc.size();
  }
  double ss = 0;
  for (double v : off) ss += (v - m) * (v - m);
  r.ok = true;
  r.offset_over_T = m;
  r.cycle_over_T = mc;
  r.se_over_T = off.size() > 1 ? std::sqrt(ss / (off.size() - 1) / off.size()) : std::nan("");
  return r;
}

}  // namespace tumbler::core
