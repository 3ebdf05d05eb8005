#include "tumbler/material/estimate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <string>

#include <Eigen/Dense>
#include <boost/math/distributions/chi_squared.hpp>
#include <fmt/format.h>

namespace tumbler::material {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Term {  // one observable's surface and its fixed uncertainty
  QuadraticSurface surface;
  double experiment = 0.0;
  double uncertainty2 = 0.0;
};

double Chi2(const std::vector<Term>& terms, const Eigen::VectorXd& u) {
  double c = 0.0;
  for (const Term& t : terms) {
    const double d = t.surface.Predict(u) - t.experiment;
    c += d * d / (t.uncertainty2 + t.surface.PredictionVariance(u));
  }
  return c;
}

double RootMeanSquare(const std::vector<double>& v) {
  double s = 0.0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x * x, ++n;
  return n > 0 ? std::sqrt(s / n) : kNaN;
}

// The full grid: point index -> u (each axis: grid points from -1 to 1).
struct Grid {
  int k = 0, g = 0;
  std::size_t size() const {
    std::size_t n = 1;
    for (int i = 0; i < k; ++i) n *= static_cast<std::size_t>(g);
    return n;
  }
  double Axis(int index) const { return -1.0 + 2.0 * index / (g - 1); }
  int Index(std::size_t point, int axis) const {
    for (int i = 0; i < axis; ++i) point /= static_cast<std::size_t>(g);
    return static_cast<int>(point % static_cast<std::size_t>(g));
  }
  Eigen::VectorXd At(std::size_t point) const {
    Eigen::VectorXd u(k);
    for (int i = 0; i < k; ++i) u(i) = Axis(Index(point, i));
    return u;
  }
};

// Where the profile crosses `level` between grid points a (inside) and b (outside).
double Crossing(const Grid& grid, const std::vector<double>& profile, int a, int b, double level) {
  const double pa = profile[a], pb = profile[b];
  const double t = pb > pa ? (level - pa) / (pb - pa) : 0.0;
  return grid.Axis(a) + std::clamp(t, 0.0, 1.0) * (grid.Axis(b) - grid.Axis(a));
}

// Vertex of the parabola through three equally spaced profile values around index i.
double RefinedMinimum(const Grid& grid, const std::vector<double>& profile, int i) {
  if (i <= 0 || i >= grid.g - 1) return grid.Axis(i);
  const double a = profile[i - 1], b = profile[i], c = profile[i + 1];
  const double den = a - 2.0 * b + c;
  if (!(den > 0.0)) return grid.Axis(i);
  const double shift = 0.5 * (a - c) / den;
  return grid.Axis(i) + std::clamp(shift, -1.0, 1.0) * (grid.Axis(1) - grid.Axis(0));
}

Eigen::MatrixXd Hessian(const std::vector<Term>& terms, const Eigen::VectorXd& u0) {
  const int k = static_cast<int>(u0.size());
  const double h = 1e-3;
  Eigen::MatrixXd hess(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = i; j < k; ++j) {
      Eigen::VectorXd pp = u0, pm = u0, mp = u0, mm = u0;
      pp(i) += h, pp(j) += h;
      pm(i) += h, pm(j) -= h;
      mp(i) -= h, mp(j) += h;
      mm(i) -= h, mm(j) -= h;
      hess(i, j) = hess(j, i) = (Chi2(terms, pp) - Chi2(terms, pm) - Chi2(terms, mp) + Chi2(terms, mm)) / (4 * h * h);
    }
  return hess;
}

double ToValue(const VaryRange& r, double u) { return r.lo + 0.5 * (u + 1.0) * (r.hi - r.lo); }

// The run-to-run noise of each observable: the surfaces' residual scatter, pooled over the
// observables of one family in units of the runs' own standard errors (the drift bins share one
// ratio R = residual / se, estimated from all their residual degrees of freedom, as the report's
// seed spread does), so a bin whose few residuals happen to be small does not claim a tiny noise.
// Without residual dof the runs' own standard errors stand in. A family whose runs give no
// standard error (the section band's edges) pools the residual scatter itself (scale 1).
double RunScale(const ObservableRuns& o) {
  const double se = RootMeanSquare(o.simulated_se);
  return se > 0.0 ? se : 1.0;
}

std::map<std::string, double> FamilyNoiseRatios(const std::vector<ObservableRuns>& observables,
                                                const std::vector<QuadraticSurface>& surfaces) {
  std::map<std::string, std::pair<double, int>> sums;  // family -> (sum RSS / se^2, sum dof)
  for (std::size_t o = 0; o < observables.size(); ++o) {
    const QuadraticSurface& s = surfaces[o];
    const double se = RunScale(observables[o]);
    if (!s.ok || s.dof <= 0) continue;
    auto& [ratio2, dof] = sums[observables[o].family];
    ratio2 += s.residual_sd * s.residual_sd * s.dof / (se * se);
    dof += s.dof;
  }
  std::map<std::string, double> ratios;
  for (const auto& [family, sum] : sums) ratios[family] = std::sqrt(sum.first / sum.second);
  return ratios;
}

std::vector<Term> FitSurfaces(const std::vector<std::vector<double>>& points, const std::vector<VaryRange>& ranges,
                              const std::vector<ObservableRuns>& observables, Estimate* e) {
  std::vector<Eigen::VectorXd> u;
  for (const std::vector<double>& p : points) {
    Eigen::VectorXd v(ranges.size());
    for (std::size_t i = 0; i < ranges.size(); ++i)
      v(i) = 2.0 * (p[i] - ranges[i].lo) / (ranges[i].hi - ranges[i].lo) - 1.0;
    u.push_back(v);
  }
  std::vector<QuadraticSurface> surfaces;
  for (const ObservableRuns& o : observables) surfaces.push_back(FitQuadratic(u, o.simulated));
  const std::map<std::string, double> ratios = FamilyNoiseRatios(observables, surfaces);
  std::vector<Term> terms;
  for (std::size_t i = 0; i < observables.size(); ++i) {
    const ObservableRuns& o = observables[i];
    Term t;
    t.surface = surfaces[i];
    if (!t.surface.ok || !std::isfinite(o.experiment)) continue;
    ObservableEstimate oe;
    oe.key = o.key, oe.family = o.family, oe.unit = o.unit;
    oe.experiment = o.experiment, oe.experiment_se = o.experiment_se;
    const double se = RunScale(o);
    const auto ratio = ratios.find(o.family);
    oe.noise_sd = ratio != ratios.end() ? ratio->second * se : kNaN;
    const double noise = std::isfinite(oe.noise_sd) ? oe.noise_sd : RootMeanSquare(o.simulated_se);
    if (std::isfinite(noise)) t.surface.residual_sd = noise;  // the surface's own uncertainty uses it too
    oe.uncertainty =
        std::max(std::isfinite(o.experiment_se) ? o.experiment_se : 0.0, std::isfinite(noise) ? noise : 0.0);
    if (!(oe.uncertainty > 0.0)) continue;  // nothing says how well it is known: it cannot weigh
    t.experiment = o.experiment;
    t.uncertainty2 = oe.uncertainty * oe.uncertainty;
    const auto [mn, mx] = std::minmax_element(o.simulated.begin(), o.simulated.end());
    oe.sensitivity = (*mx - *mn) / oe.uncertainty;
    e->observables.push_back(oe);
    terms.push_back(t);
  }
  return terms;
}

void Profiles(const Grid& grid, const std::vector<double>& chi2, const std::vector<VaryRange>& ranges,
              Eigen::VectorXd* best_u, Estimate* e) {
  for (int i = 0; i < grid.k; ++i) {
    std::vector<double> profile(grid.g, std::numeric_limits<double>::infinity());
    for (std::size_t p = 0; p < chi2.size(); ++p) {
      double& v = profile[grid.Index(p, i)];
      v = std::min(v, chi2[p]);
    }
    const int at = static_cast<int>(std::min_element(profile.begin(), profile.end()) - profile.begin());
    const double level = e->chi2_min + e->threshold;
    int a = at, b = at;
    while (a > 0 && profile[a - 1] <= level) --a;
    while (b < grid.g - 1 && profile[b + 1] <= level) ++b;
    ParameterEstimate& pe = e->parameters[i];
    pe.clipped_lo = a == 0;
    pe.clipped_hi = b == grid.g - 1;
    pe.profile_lo = ToValue(ranges[i], pe.clipped_lo ? -1.0 : Crossing(grid, profile, a, a - 1, level));
    pe.profile_hi = ToValue(ranges[i], pe.clipped_hi ? 1.0 : Crossing(grid, profile, b, b + 1, level));
    pe.interval_lo = pe.profile_lo, pe.interval_hi = pe.profile_hi;
    pe.bootstrap_lo = pe.bootstrap_hi = kNaN;
    (*best_u)(i) = RefinedMinimum(grid, profile, at);
    pe.value = ToValue(ranges[i], (*best_u)(i));
    for (int q = 0; q < grid.g; ++q)  // a second valley inside the threshold
      if ((q < a || q > b) && profile[q] <= level) pe.note = "the chi2 profile has a second minimum";
  }
}

void Curvature(const std::vector<Term>& terms, const Eigen::VectorXd& best_u, const std::vector<VaryRange>& ranges,
               Estimate* e) {
  const int k = static_cast<int>(ranges.size());
  const Eigen::MatrixXd hu = Hessian(terms, best_u);
  Eigen::VectorXd to_u(k);  // du/dtheta
  for (int i = 0; i < k; ++i) to_u(i) = 2.0 / (ranges[i].hi - ranges[i].lo);
  const Eigen::MatrixXd h = to_u.asDiagonal() * hu * to_u.asDiagonal();
  e->correlation.assign(k, std::vector<double>(k, kNaN));
  const Eigen::LLT<Eigen::MatrixXd> llt(h);
  if (llt.info() == Eigen::Success) {
    const Eigen::MatrixXd cov = 2.0 * e->scale2 * llt.solve(Eigen::MatrixXd::Identity(k, k));
    for (int i = 0; i < k; ++i) {
      e->parameters[i].standard_error = std::sqrt(cov(i, i));
      for (int j = 0; j < k; ++j) e->correlation[i][j] = cov(i, j) / std::sqrt(cov(i, i) * cov(j, j));
    }
  } else {
    for (ParameterEstimate& p : e->parameters) p.standard_error = kNaN;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(hu);
  for (int c = 0; c < k; ++c) {
    if (0.5 * eig.eigenvalues()(c) >= e->threshold) continue;  // chi2 rises enough over half the box
    std::string dir;
    for (int i = 0; i < k; ++i)
      dir += fmt::format("{}{:.2f} {}", i == 0 ? "" : " + ", eig.eigenvectors()(i, c), ranges[i].key);
    e->flat_directions.push_back(dir + " (range-scaled units)");
  }
}

// The parametric bootstrap (EstimateOptions::bootstrap): the replicas' minima on a coarse grid.
void Bootstrap(const std::vector<Term>& terms, const std::vector<VaryRange>& ranges, const EstimateOptions& options,
               Estimate* e) {
  const int k = static_cast<int>(ranges.size());
  if (options.bootstrap <= 0) return;
  const Grid coarse{k, k == 1 ? 201 : k == 2 ? 61 : 17};
  std::vector<Eigen::MatrixXd> chol;
  for (const Term& t : terms) {
    const Eigen::LLT<Eigen::MatrixXd> llt(t.surface.normal_inverse);
    chol.push_back(llt.info() == Eigen::Success
                       ? Eigen::MatrixXd(llt.matrixL())
                       : Eigen::MatrixXd::Zero(t.surface.coefficients.size(), t.surface.coefficients.size()));
  }
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::vector<double>> minima(k);
  std::vector<Term> replica = terms;
  for (int b = 0; b < options.bootstrap; ++b) {
    for (std::size_t o = 0; o < terms.size(); ++o) {
      const Term& t = terms[o];
      Eigen::VectorXd z(t.surface.coefficients.size());
      for (int c = 0; c < z.size(); ++c) z(c) = normal(rng);
      const double sd = std::isfinite(t.surface.residual_sd) ? t.surface.residual_sd : 0.0;
      replica[o].surface.coefficients = t.surface.coefficients + chol[o] * z * sd;
      replica[o].experiment = t.experiment + normal(rng) * std::sqrt(t.uncertainty2);
    }
    std::size_t best = 0;
    double best_chi2 = std::numeric_limits<double>::infinity();
    for (std::size_t p = 0; p < coarse.size(); ++p) {
      const double c = Chi2(replica, coarse.At(p));
      if (c < best_chi2) best_chi2 = c, best = p;
    }
    for (int i = 0; i < k; ++i) minima[i].push_back(ToValue(ranges[i], coarse.Axis(coarse.Index(best, i))));
  }
  const double tail = 0.5 * (1.0 - options.confidence);
  for (int i = 0; i < k; ++i) {
    std::sort(minima[i].begin(), minima[i].end());
    const auto at = [&](double q) {
      return minima[i][static_cast<std::size_t>(std::lround(q * (minima[i].size() - 1)))];
    };
    ParameterEstimate& pe = e->parameters[i];
    pe.bootstrap_lo = at(tail), pe.bootstrap_hi = at(1.0 - tail);
    const double step = (ranges[i].hi - ranges[i].lo) / (coarse.g - 1);
    pe.interval_lo = std::min(pe.profile_lo, pe.bootstrap_lo);
    pe.interval_hi = std::max(pe.profile_hi, pe.bootstrap_hi);
    pe.clipped_lo = pe.clipped_lo || pe.bootstrap_lo < ranges[i].lo + 0.5 * step;
    pe.clipped_hi = pe.clipped_hi || pe.bootstrap_hi > ranges[i].hi - 0.5 * step;
  }
}

// Identifiability and the notes, once the intervals are final.
void Finalize(Estimate* e) {
  for (ParameterEstimate& pe : e->parameters) {
    const double covered = (pe.interval_hi - pe.interval_lo) / (pe.hi - pe.lo);
    pe.identifiable = covered < 0.9 && !(pe.clipped_lo && pe.clipped_hi);
    if (!pe.identifiable) {
      pe.value = kNaN;
      pe.note = fmt::format("not identifiable from these observables: the {:g} % interval covers {:.0f} % of the range",
                            100.0 * e->confidence, 100.0 * std::min(covered, 1.0));
    } else if (pe.clipped_lo || pe.clipped_hi) {
      pe.note = fmt::format("the interval reaches the {} end of the range: widen it", pe.clipped_lo ? "low" : "high");
    }
  }
}

void FillLandscape(const Grid& grid, const std::vector<double>& chi2, const std::vector<VaryRange>& ranges,
                   std::size_t best, Estimate* e) {
  for (int i = 0; i < grid.g; ++i) e->landscape.x.push_back(ToValue(ranges[0], grid.Axis(i)));
  if (grid.k == 1) {
    e->landscape.chi2 = chi2;
    return;
  }
  for (int i = 0; i < grid.g; ++i) e->landscape.y.push_back(ToValue(ranges[1], grid.Axis(i)));
  const std::size_t g = grid.g;
  const std::size_t rest = grid.k == 3 ? static_cast<std::size_t>(grid.Index(best, 2)) * g * g : 0;
  for (std::size_t iy = 0; iy < g; ++iy)
    for (std::size_t ix = 0; ix < g; ++ix) e->landscape.chi2.push_back(chi2[rest + iy * g + ix]);
}

}  // namespace

Estimate EstimateParameters(const std::vector<VaryRange>& ranges, const std::vector<std::vector<double>>& points,
                            const std::vector<ObservableRuns>& observables, const EstimateOptions& options) {
  Estimate e;
  const int k = static_cast<int>(ranges.size());
  e.confidence = options.confidence;
  if (k < 1 || k > 3) {
    e.failure = "a fit varies one to three parameters";
    return e;
  }
  for (const VaryRange& r : ranges) {
    ParameterEstimate p;
    p.key = r.key, p.lo = r.lo, p.hi = r.hi;
    e.parameters.push_back(p);
  }
  const std::vector<Term> terms = FitSurfaces(points, ranges, observables, &e);
  if (terms.empty()) {
    e.failure = fmt::format("no observable could be fitted by a quadratic surface over the {} runs", points.size());
    return e;
  }
  Grid grid{k, options.grid > 2 ? options.grid : (k == 1 ? 401 : k == 2 ? 201 : 41)};
  std::vector<double> chi2(grid.size());
  for (std::size_t p = 0; p < chi2.size(); ++p) chi2[p] = Chi2(terms, grid.At(p));
  const std::size_t best = std::min_element(chi2.begin(), chi2.end()) - chi2.begin();
  e.chi2_min = chi2[best];
  e.dof = static_cast<int>(terms.size()) - k;
  e.scale2 = e.dof > 0 ? std::max(1.0, e.chi2_min / e.dof) : 1.0;
  e.threshold = boost::math::quantile(boost::math::chi_squared(1.0), options.confidence) * e.scale2;
  Eigen::VectorXd best_u = grid.At(best);
  Profiles(grid, chi2, ranges, &best_u, &e);
  Curvature(terms, best_u, ranges, &e);
  Bootstrap(terms, ranges, options, &e);
  Finalize(&e);
  FillLandscape(grid, chi2, ranges, best, &e);
  for (std::size_t o = 0; o < terms.size(); ++o) {
    ObservableEstimate& oe = e.observables[o];
    oe.fitted = terms[o].surface.Predict(best_u);
    oe.pull =
        (oe.fitted - oe.experiment) / std::sqrt(terms[o].uncertainty2 + terms[o].surface.PredictionVariance(best_u));
  }
  e.ok = true;
  return e;
}

}  // namespace tumbler::material
