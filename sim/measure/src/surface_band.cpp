#include "tumbler/sim/surface_band.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>
#include <utility>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "tumbler/core/band_peak.h"
#include "tumbler/core/error.h"
#include "tumbler/core/species.h"

namespace tumbler::sim {
namespace {

bool Fail(std::string* why, const std::string& m) {
  if (why) *why = m;
  return false;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  return v[h];
}

}  // namespace

bool SurfaceBandOptions::IsValid(std::string* why) const {
  auto nonneg = [](double v) { return v >= 0 && std::isfinite(v); };
  if (!nonneg(diameter)) return Fail(why, fmt::format("diameter: expected >= 0 m, got {:g}", diameter));
  if (surface != SurfaceMode::kFit && surface != SurfaceMode::kGiven) return Fail(why, "surface: unknown mode");
  if (!std::isfinite(level)) return Fail(why, "level: expected a finite height (m)");
  if (!nonneg(layer_depth)) return Fail(why, fmt::format("layer_depth: expected >= 0 m, got {:g}", layer_depth));
  if (!nonneg(column)) return Fail(why, fmt::format("column: expected >= 0 m, got {:g}", column));
  if (min_column_beads < 1) return Fail(why, fmt::format("min_column_beads: expected >= 1, got {}", min_column_beads));
  if (!nonneg(z_bin)) return Fail(why, fmt::format("z_bin: expected >= 0 m, got {:g}", z_bin));
  if (!(streamwise_fraction > 0 && streamwise_fraction <= 1))
    return Fail(why, fmt::format("streamwise_fraction: expected (0, 1], got {:g}", streamwise_fraction));
  if (!(min_bin_fraction >= 0 && min_bin_fraction < 1))
    return Fail(why, fmt::format("min_bin_fraction: expected [0, 1), got {:g}", min_bin_fraction));
  if (!std::isfinite(rotations)) return Fail(why, "rotations: expected a finite number");
  return fit.IsValid(why);
}

std::string SurfaceBand::BriefReport() const {
  if (!peak.ok) return "surface band: not measured: " + peak.message;
  return fmt::format(
      "surface band: centre {:.2f} +- {:.2f} mm, sigma {:.2f} mm, amplitude {:.3f} "
      "({} beads in the top layer, {} light)",
      1e3 * peak.center, 1e3 * peak.center_err, 1e3 * peak.sigma, peak.amplitude, layer_beads, light_beads);
}

ObservationTable SurfaceBand::ToTable() const { return MakeSurfaceBandTable({*this}); }

ObservationTable MakeSurfaceBandTable(const std::vector<SurfaceBand>& results) {
  ObservationTable t;
  t.name = tables::kBand;
  std::vector<double> rot, c, s, e, se, a;
  std::vector<std::int64_t> nb;
  std::string missing;
  for (const SurfaceBand& r : results) {
    if (!r.peak.ok) {
      missing += fmt::format("{}{:g}: {}", missing.empty() ? "" : "; ", r.rotations, r.peak.message);
      continue;
    }
    rot.push_back(r.rotations);
    c.push_back(r.peak.center);
    s.push_back(r.peak.sigma);
    e.push_back(r.peak.center_err);
    se.push_back(r.peak.sigma_err);
    a.push_back(r.peak.amplitude);
    nb.push_back(r.layer_beads);
  }
  t.AddReal("rotations", "1", rot);
  t.AddReal("center", "m", c);
  t.AddReal("sigma", "m", s);
  t.AddReal("center_err", "m", e);
  t.AddReal("sigma_err", "m", se);
  t.AddReal("amplitude", "1", a);
  t.AddInteger("layer_beads", "1", nb);
  t.attributes["source"] = "simulation surface band";
  if (!missing.empty()) t.attributes["not_measured"] = missing;
  return t;
}

namespace {

// The top bead of each column (col x col in x, z) holding at least min_column_beads beads, in a
// deterministic order.
struct ColumnTop {
  double x = 0, y = -INFINITY, z = 0;
  int count = 0;
};

std::vector<ColumnTop> ColumnTops(const FrameView& frame, const std::vector<std::size_t>& beads, double col,
                                  int min_beads) {
  auto X = [&](std::size_t p, int a) { return frame.position[3 * p + a]; };
  std::unordered_map<std::int64_t, ColumnTop> cols;
  for (std::size_t p : beads) {
    const std::int64_t ix = static_cast<std::int64_t>(std::floor(X(p, 0) / col));
    const std::int64_t iz = static_cast<std::int64_t>(std::floor(X(p, 2) / col));
    ColumnTop& t = cols[(ix << 32) ^ (iz & 0xffffffff)];
    ++t.count;
    if (X(p, 1) > t.y) {
      t.x = X(p, 0);
      t.y = X(p, 1);
      t.z = X(p, 2);
    }
  }
  std::vector<ColumnTop> tops;
  for (const auto& [k, t] : cols)
    if (t.count >= min_beads) tops.push_back(t);
  std::sort(tops.begin(), tops.end(), [](const ColumnTop& l, const ColumnTop& r) {
    return l.x != r.x ? l.x < r.x : l.z < r.z;  // deterministic order
  });
  return tops;
}

// The free surface y = a + b x + c z fitted to the column tops, robustly (six rounds, tops
// farther than max(d/2, 3 MAD) from the plane left out). False when fewer than three tops (or a
// degenerate set) remain.
bool FitSurfacePlane(const std::vector<ColumnTop>& tops, double d, SurfaceBand& res) {
  double a = 0, b = 0, c = 0;
  std::vector<char> keep(tops.size(), 1);
  bool fitted = false;
  for (int it = 0; it < 6; ++it) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    int used = 0;
    for (std::size_t i = 0; i < tops.size(); ++i)
      if (keep[i]) {
        const Eigen::Vector3d m(1.0, tops[i].x, tops[i].z);
        A += m * m.transpose();
        rhs += m * tops[i].y;
        ++used;
      }
    if (used < 3) break;
    Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
    if (lu.rank() < 3) break;
    const Eigen::Vector3d s = lu.solve(rhs);
    a = s[0];
    b = s[1];
    c = s[2];
    fitted = true;
    res.surface_columns = used;
    if (it == 5) break;
    std::vector<double> r(tops.size()), rk;
    for (std::size_t i = 0; i < tops.size(); ++i) {
      r[i] = tops[i].y - (a + b * tops[i].x + c * tops[i].z);
      if (keep[i]) rk.push_back(r[i]);
    }
    const double med = Median(rk);
    std::vector<double> dev;
    for (double v : rk) dev.push_back(std::abs(v - med));
    const double thr = std::max(0.5 * d, 3 * 1.4826 * Median(dev));
    for (std::size_t i = 0; i < tops.size(); ++i) keep[i] = std::abs(r[i] - med) <= thr;
  }
  if (!fitted) return false;
  res.surface_a = a;
  res.surface_b = b;
  res.surface_c = c;
  return true;
}

// The light fraction of the top layer (within layer_depth of the surface) in bins of z_bin along
// the axis, over the middle streamwise fraction of each bin; bins with too few beads left out.
void LayerProfile(const FrameView& frame, const std::vector<std::size_t>& beads, double d,
                  const SurfaceBandOptions& options, SurfaceBand& res) {
  const bool has_diam = frame.diameter.size() == frame.position.size() / 3;
  auto X = [&](std::size_t p, int k) { return frame.position[3 * p + k]; };
  const double a = res.surface_a, b = res.surface_b, c = res.surface_c;
  const double depth = options.layer_depth > 0 ? options.layer_depth : 1.0 * d;
  const double zb = options.z_bin > 0 ? options.z_bin : d;
  struct Bin {
    std::vector<std::size_t> members;
    double xmin = INFINITY, xmax = -INFINITY;
  };
  std::map<std::int64_t, Bin> bins;
  for (std::size_t p : beads) {
    const double surf = a + b * X(p, 0) + c * X(p, 2);
    if (X(p, 1) < surf - depth) continue;
    ++res.layer_beads;
    if (frame.species[p] == kSpeciesLight) ++res.light_beads;
    Bin& bin = bins[static_cast<std::int64_t>(std::floor(X(p, 2) / zb))];
    bin.members.push_back(p);
    bin.xmin = std::min(bin.xmin, X(p, 0));
    bin.xmax = std::max(bin.xmax, X(p, 0));
  }
  if (res.light_beads == 0) return;
  std::vector<double> pz, pf, pn;
  for (const auto& [k, bin] : bins) {
    const double mid = 0.5 * (bin.xmin + bin.xmax), half = 0.5 * (bin.xmax - bin.xmin) * options.streamwise_fraction;
    double area = 0, light = 0, zsum = 0;
    int cnt = 0;
    for (std::size_t p : bin.members) {
      if (std::abs(X(p, 0) - mid) > half + 1e-12 * d) continue;
      const double dd = has_diam ? frame.diameter[p] : d;
      area += dd * dd;
      if (frame.species[p] == kSpeciesLight) light += dd * dd;
      zsum += X(p, 2);
      ++cnt;
    }
    if (cnt == 0) continue;
    pz.push_back(zsum / cnt);
    pf.push_back(light / area);
    pn.push_back(cnt);
  }
  const double nmax = pn.empty() ? 0 : *std::max_element(pn.begin(), pn.end());
  for (std::size_t i = 0; i < pz.size(); ++i)
    if (pn[i] >= options.min_bin_fraction * nmax && pn[i] >= 3) {
      res.profile.z.push_back(pz[i]);
      res.profile.fraction.push_back(pf[i]);
      res.profile.beads.push_back(pn[i]);
    }
}

}  // namespace

SurfaceBand MeasureSurfaceBand(const FrameView& frame, const SurfaceBandOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("surface band: " + why);
  const std::size_t n = frame.position.size() / 3;
  const bool has_species = frame.species.size() == n;
  const bool has_diam = frame.diameter.size() == n;
  if (n > 0 && !has_species)
    throw InputError(fmt::format("surface band: frame at step {} has no species (light/dark)", frame.step));
  SurfaceBand res;
  res.rotations = options.rotations;
  std::vector<std::size_t> beads;
  for (std::size_t p = 0; p < n; ++p)
    if (!IsWallSpecies(frame.species[p])) beads.push_back(p);
  if (beads.empty()) {
    res.peak.message = "no moving beads in the frame";
    return res;
  }
  double d = options.diameter;
  if (d == 0) {
    if (!has_diam)
      throw InputError(
          fmt::format("surface band: frame at step {} has no diameters; give the bead diameter", frame.step));
    std::vector<double> ds;
    ds.reserve(beads.size());
    for (std::size_t p : beads) ds.push_back(frame.diameter[p]);
    d = Median(ds);
    if (!(d > 0)) throw InputError("surface band: the frame's bead diameters are not positive");
  }
  res.diameter = d;
  // Free surface: the options' level, or a plane fitted to the column tops.
  if (options.surface != SurfaceMode::kFit) {
    res.surface_a = options.level;
  } else {
    const double col = options.column > 0 ? options.column : 2 * d;
    const std::vector<ColumnTop> tops = ColumnTops(frame, beads, col, options.min_column_beads);
    if (!FitSurfacePlane(tops, d, res)) {
      res.peak.message =
          fmt::format("free surface not found ({} columns of >= {} beads)", tops.size(), options.min_column_beads);
      return res;
    }
  }
  LayerProfile(frame, beads, d, options, res);
  if (res.light_beads == 0) {
    res.peak.message = fmt::format("no light beads in the top layer ({} beads)", res.layer_beads);
    return res;
  }
  const SurfaceProfile& P = res.profile;
  if (static_cast<int>(P.z.size()) < options.fit.NumParameters() + 3) {
    res.peak.message = fmt::format("profile too short ({} bins)", P.z.size());
    return res;
  }
  // The same fit as imaging::MeasureBand, each bin weighted by its beads.
  core::BandFit band = core::FitBandProfile(P.z, P.fraction, P.beads, options.fit);
  res.fit = std::move(band.fit);
  res.peak = std::move(band.peak);
  if (res.fit.peaks.empty()) return res;
  res.baseline = res.fit.baseline.empty() ? 0.0 : res.fit.baseline[0];
  return res;
}

}  // namespace tumbler::sim
