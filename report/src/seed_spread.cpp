// The seed-spread null: what two runs of one scene with different seeds differ by.
#include "seed_spread.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace tumbler::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Usable(double d, double u) { return std::isfinite(d) && std::isfinite(u) && u > 0.0; }

const DriftBin* FindBin(const std::vector<DriftBin>& bins, double lo, double tol, std::size_t min_n) {
  for (const DriftBin& b : bins) {
    if (std::abs(b.lo - lo) <= tol) return b.n >= min_n && std::isfinite(b.std_error) ? &b : nullptr;
  }
  return nullptr;
}

const BandPoint* FindBand(const std::vector<BandPoint>& band, double rotations) {
  for (const BandPoint& p : band) {
    if (std::abs(p.rotations - rotations) <= 1e-6) return &p;
  }
  return nullptr;
}

double Rms(const std::vector<double>& v) {
  double s = 0.0;
  std::size_t n = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    s += x * x;
    ++n;
  }
  return n ? std::sqrt(s / n) : kNaN;
}

}  // namespace

const SpreadFamily* SeedSpread::Find(const std::string& family) const {
  for (const SpreadFamily& f : families) {
    if (f.family == family) return &f;
  }
  return nullptr;
}

namespace detail {

namespace {

// Drift: a row for every simulation bin some replica or the experiment also has.
void DriftRows(const Comparison& c, SeedSpread& spread) {
  const std::size_t min_n = c.options.min_bin_count;
  const double tol = 1e-6 * std::max(c.bin_width_over_w, 1e-12);
  for (const DriftBin& bs : c.simulation.bins) {
    if (bs.n < min_n || !std::isfinite(bs.std_error)) continue;
    SpreadRow row;
    row.family = "drift";
    row.where = fmt::format("z/w {:.3f} ... {:.3f}", bs.lo, bs.hi);
    row.x = bs.center;
    row.exp_sim = row.exp_sim_u = kNaN;
    for (const BinComparison& b : c.bins) {
      if (std::abs(b.lo - bs.lo) <= tol) {
        row.exp_sim = b.difference;
        row.exp_sim_u = b.combined_se;
      }
    }
    bool any = std::isfinite(row.exp_sim);
    for (const SideAnalysis& r : c.replicas) {
      const DriftBin* br = FindBin(r.bins, bs.lo, tol, min_n);
      row.sim_sim.push_back(br ? br->mean - bs.mean : kNaN);
      row.sim_sim_u.push_back(br ? std::hypot(br->std_error, bs.std_error) : kNaN);
      any = any || br != nullptr;
    }
    if (any) spread.rows.push_back(std::move(row));
  }
}

// Band centre: a row for every rotation the simulation measured.
void BandRows(const Comparison& c, SeedSpread& spread) {
  for (const BandPoint& ps : c.simulation.band) {
    SpreadRow row;
    row.family = "band";
    row.where = fmt::format("{:g} rotations", ps.rotations);
    row.x = ps.rotations;
    row.exp_sim = row.exp_sim_u = kNaN;
    for (const BandComparison& b : c.band) {
      if (std::abs(b.rotations - ps.rotations) <= 1e-6) {
        row.exp_sim = b.difference;
        row.exp_sim_u = b.combined_err;
      }
    }
    bool any = std::isfinite(row.exp_sim);
    for (const SideAnalysis& r : c.replicas) {
      const BandPoint* pr = FindBand(r.band, ps.rotations);
      row.sim_sim.push_back(pr ? pr->center - ps.center : kNaN);
      row.sim_sim_u.push_back(pr ? std::hypot(pr->center_err, ps.center_err) : kNaN);
      any = any || pr != nullptr;
    }
    if (any) spread.rows.push_back(std::move(row));
  }
}

// Dynamic angle of repose: one number per run.
void ReposeRow(const Comparison& c, SeedSpread& spread) {
  if (c.simulation.repose) {
    const ReposeStats& s = *c.simulation.repose;
    SpreadRow row;
    row.family = "repose";
    row.where = fmt::format("from {:g} rotations on", s.from_rotations);
    row.exp_sim = row.exp_sim_u = kNaN;
    if (c.experiment.repose) {
      row.exp_sim = s.mean_deg - c.experiment.repose->mean_deg;
      row.exp_sim_u = std::hypot(s.se_deg, c.experiment.repose->se_deg);
    }
    for (const SideAnalysis& r : c.replicas) {
      row.sim_sim.push_back(r.repose ? r.repose->mean_deg - s.mean_deg : kNaN);
      row.sim_sim_u.push_back(r.repose ? std::hypot(r.repose->se_deg, s.se_deg) : kNaN);
    }
    spread.rows.push_back(std::move(row));
  }
}

// Per family: the chance ratio (RMS of replica - simulation over its uncertainty), the
// inflation it implies for the verdicts, and the RMS of both differences.
void SummariseFamilies(std::size_t nr, SeedSpread& spread) {
  for (const char* family : {"drift", "band", "repose"}) {
    SpreadFamily f;
    f.family = family;
    f.unit = f.family == "drift" ? "d" : (f.family == "band" ? "m" : "deg");
    std::vector<double> ss, es;
    double sum = 0.0;
    bool rows = false;
    for (const SpreadRow& row : spread.rows) {
      if (row.family != f.family) continue;
      rows = true;
      es.push_back(row.exp_sim);
      for (std::size_t k = 0; k < nr; ++k) {
        ss.push_back(row.sim_sim[k]);
        if (Usable(row.sim_sim[k], row.sim_sim_u[k])) {
          sum += std::pow(row.sim_sim[k] / row.sim_sim_u[k], 2);
          ++f.pairs;
        }
      }
    }
    if (!rows) continue;
    f.chance_ratio = f.pairs ? std::sqrt(sum / f.pairs) : kNaN;
    f.inflation = f.pairs ? std::max(1.0, f.chance_ratio) : 1.0;
    f.rms_sim_sim = Rms(ss);
    f.rms_exp_sim = Rms(es);
    spread.families.push_back(f);
  }
}

// The verdicts against the null: each difference within z times the inflated uncertainty.
void JudgeAgainstSpread(Comparison* c, SeedSpread& spread) {
  const double z = c->agreement_quantile;
  auto within = [z](double d, double u, double k) {
    return std::isfinite(d) && std::isfinite(u) && std::abs(d) <= z * k * u;
  };
  for (SpreadFamily& f : spread.families) {
    if (f.family == "drift") {
      for (BinComparison& b : c->bins) {
        b.agree_null = within(b.difference, b.combined_se, f.inflation);
        ++f.compared;
        f.agree += b.agree ? 1 : 0;
        f.agree_null += b.agree_null ? 1 : 0;
      }
    } else if (f.family == "band") {
      for (BandComparison& b : c->band) {
        b.agree_null = within(b.difference, b.combined_err, f.inflation);
        ++f.compared;
        f.agree += b.agree ? 1 : 0;
        f.agree_null += b.agree_null ? 1 : 0;
      }
    } else {
      for (const SpreadRow& row : spread.rows) {
        if (row.family != "repose" || !std::isfinite(row.exp_sim)) continue;
        ++f.compared;
        f.agree += within(row.exp_sim, row.exp_sim_u, 1.0) ? 1 : 0;
        f.agree_null += within(row.exp_sim, row.exp_sim_u, f.inflation) ? 1 : 0;
      }
    }
  }
}

}  // namespace

void ApplySeedSpread(Comparison* c) {
  for (BinComparison& b : c->bins) b.agree_null = b.agree;
  for (BandComparison& b : c->band) b.agree_null = b.agree;
  if (c->replicas.empty()) return;
  SeedSpread spread;
  DriftRows(*c, spread);
  BandRows(*c, spread);
  ReposeRow(*c, spread);
  SummariseFamilies(c->replicas.size(), spread);
  JudgeAgainstSpread(c, spread);
  c->spread = std::move(spread);
}

}  // namespace detail
}  // namespace tumbler::report
