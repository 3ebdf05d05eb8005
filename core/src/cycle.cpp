#include "tumbler/core/cycle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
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
  if (!(min_odd_share >= 0.0 && min_odd_share < 1.0))
    return fail(fmt::format("cycle fit: expected min_odd_share in [0, 1), got {}", min_odd_share));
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

namespace {

// The share of the matched intervals (within the window of n >= 1 cycles) whose n is odd.
double OddShare(std::span<const double> dt, std::span<const double> tau, double offset, double window, int max_passes) {
  int matched = 0, odd = 0;
  for (std::size_t i = 0; i < dt.size(); ++i) {
    const double c = tau[i] + offset;
    if (!(c > 0) || !std::isfinite(dt[i])) continue;
    const double k = dt[i] / c, n = std::round(k);
    if (n < 1 || n > max_passes || std::abs(k - n) > window) continue;
    ++matched;
    odd += static_cast<long>(n) % 2 == 1;
  }
  return matched > 0 ? static_cast<double>(odd) / matched : std::nan("");
}

CycleFit FitInRange(std::span<const double> dt, std::span<const double> tau_geom, double period,
                    const CycleFitOptions& o) {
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
  fit.odd_share = OddShare(dt, tau_geom, offset, o.window, o.max_passes);
  return fit;
}

}  // namespace

CycleFit FitCycleOffset(std::span<const double> dt, std::span<const double> tau_geom, double period,
                        const CycleFitOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  if (dt.size() != tau_geom.size())
    throw InputError(fmt::format("cycle fit: {} intervals but {} stays", dt.size(), tau_geom.size()));
  if (!(period > 0) || !std::isfinite(period))
    throw InputError(fmt::format("cycle fit: expected a period > 0 s, got {}", period));
  CycleFit fit = FitInRange(dt, tau_geom, period, o);
  if (!fit.ok || !(fit.odd_share < o.min_odd_share)) return fit;
  // Nearly every interval an even number of cycles: the estimate is half the cycle (a cycle longer
  // than the range allows). Search again for twice it (1.5 ... 2.5 times, at the median stay).
  std::vector<double> tau(tau_geom.begin(), tau_geom.end());
  std::nth_element(tau.begin(), tau.begin() + tau.size() / 2, tau.end());
  const double tau_ref = tau[tau.size() / 2];
  const double cycle = tau_ref + fit.offset;
  CycleFitOptions twice = o;
  twice.min_offset = (1.5 * cycle - tau_ref) / period;
  twice.max_offset = (2.5 * cycle - tau_ref) / period;
  twice.min_odd_share = 0.0;
  if (!(std::isfinite(twice.min_offset) && std::isfinite(twice.max_offset) && twice.max_offset > twice.min_offset))
    return fit;  // a stay that is not a number: no second search
  CycleFit doubled = FitInRange(dt, tau_geom, period, twice);
  if (!doubled.ok || !(doubled.odd_share >= o.min_odd_share)) return fit;
  doubled.doubled = true;
  doubled.note = fmt::format(
      "at the first estimate (cycle {:.3f} T at the median stay) {:.0f} % of the matched intervals were an odd number "
      "of cycles (at the cycle, the single cycles are odd): it was half the cycle, now {:.3f} T",
      cycle / period, 100.0 * fit.odd_share, (tau_ref + doubled.offset) / period);
  return doubled;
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

namespace {

// A column's values as doubles, whatever its numeric type; empty when absent.
std::vector<double> AsReal(const ObservationTable& t, const char* name) {
  const Column* c = t.Find(name);
  if (c == nullptr) return {};
  if (c->type == ColumnType::kFloat64) return c->real;
  return std::vector<double>(c->integer.begin(), c->integer.end());
}

}  // namespace

WallCycle WallCycleFromPasses(const ObservationTable& t, const Tumbler& tumbler, double level, double period,
                              double from, std::optional<double> count_offset_over_T, int min_intervals) {
  WallCycle r;
  if (!(period > 0) || !std::isfinite(period)) {
    r.note = fmt::format("table {}: no rotation period (the tumbler's rpm) to measure the cycle in", t.name);
    return r;
  }
  for (const char* c : {"z", "dz", "t_first", "t_second"})
    if (t.Find(c) == nullptr) {
      r.note = fmt::format("table {}: no column '{}'", t.name, c);
      return r;
    }
  const std::vector<double> z = AsReal(t, "z"), dz = AsReal(t, "dz"), t1 = AsReal(t, "t_first"),
                            t2 = AsReal(t, "t_second"), id = AsReal(t, "id");
  std::vector<double> dt, tau, bead;  // s, s, id
  for (std::size_t i = 0; i < t.rows(); ++i) {
    if (!(t1[i] >= from) || !std::isfinite(t2[i]) || !std::isfinite(z[i]) || !std::isfinite(dz[i])) continue;
    const double z2 = z[i] + dz[i];
    if (std::abs(z[i]) >= tumbler.half_width() || std::abs(z2) >= tumbler.half_width()) continue;
    const double tg = 0.5 * (TauOverT(tumbler.Radius(z[i]), level) + TauOverT(tumbler.Radius(z2), level));
    if (!(tg > 0)) continue;
    dt.push_back(t2[i] - t1[i]);
    tau.push_back(period * tg);
    bead.push_back(id.empty() ? static_cast<double>(i) : id[i]);
  }
  r.candidates = static_cast<int>(dt.size());
  // Each interval's number of cycles, counted alike on both sides: n = round(dt / cycle) with the
  // cycle fitted to these intervals (FitCycleOffset); the single cycles (n = 1) are measured.
  double offset = 0.0;  // s
  if (count_offset_over_T && std::isfinite(*count_offset_over_T)) {
    offset = *count_offset_over_T * period;
    r.count_given = true;
  } else {
    const CycleFit fit = FitCycleOffset(dt, tau, period);
    if (!fit.ok) {
      r.note = fmt::format("table {}: the cycle could not be counted ({})", t.name, fit.note);
      return r;
    }
    offset = fit.offset;
  }
  r.count_offset_over_T = offset / period;
  std::vector<double> x, xb;
  for (std::size_t i = 0; i < dt.size(); ++i) {
    const double c = tau[i] + offset;
    if (!(c > 0) || std::lround(dt[i] / c) != 1) continue;
    x.push_back((dt[i] - tau[i]) / period);
    xb.push_back(bead[i]);
  }
  r.intervals = static_cast<int>(x.size());
  double m = 0.0;
  for (double v : x) m += v / x.size();
  std::map<double, double> residual_sum;  // per bead
  for (std::size_t i = 0; i < x.size(); ++i) residual_sum[xb[i]] += x[i] - m;
  r.beads = static_cast<int>(residual_sum.size());
  if (r.intervals < min_intervals || r.beads < 2) {
    r.note = fmt::format(
        "table {}: {} single-cycle intervals of {} beads from {:.3g} s on, fewer than the {} intervals of 2 beads "
        "needed to measure the wall cycle",
        t.name, r.intervals, r.beads, from, min_intervals);
    return r;
  }
  double ss = 0.0;
  for (const auto& [b, sum] : residual_sum) ss += sum * sum;
  const double g = r.beads, nn = r.intervals;
  r.ok = true;
  r.offset_over_T = m;
  r.cycle_equator_over_T = TauOverT(tumbler.Radius(0.0), level) + m;
  r.se_over_T = std::sqrt(g / (g - 1.0) * ss) / nn;
  return r;
}

}  // namespace tumbler::core
