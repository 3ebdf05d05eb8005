#include "tumbler/sim/section_cut.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "tumbler/core/band_edges.h"
#include "tumbler/core/error.h"
#include "tumbler/core/section_band.h"
#include "tumbler/core/species.h"

namespace tumbler::sim {
namespace {

enum Label : std::uint8_t { kOutside = 0, kGelatin = 1, kDark = 2, kLight = 3 };

bool Fail(std::string* why, const std::string& m) {
  if (why) *why = m;
  return false;
}

// Normalised Gaussian taps for sigma (cells); radius as OpenCV's automatic kernel size for
// float images (ksize = round(8 sigma + 1) | 1).
std::vector<float> GaussianTaps(double sigma) {
  const int ksize = static_cast<int>(std::lround(sigma * 8 + 1)) | 1;
  const int r = ksize / 2;
  std::vector<float> k(2 * r + 1);
  double sum = 0;
  for (int i = -r; i <= r; ++i) sum += std::exp(-0.5 * i * i / (sigma * sigma));
  for (int i = -r; i <= r; ++i) k[i + r] = static_cast<float>(std::exp(-0.5 * i * i / (sigma * sigma)) / sum);
  return k;
}

// Reflect-101 border (OpenCV's default): -1 -> 1, n -> n - 2.
int Reflect(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;
  return i;
}

}  // namespace

double SectionDisk::area() const { return M_PI * radius * radius; }

std::vector<SectionDisk> CutDisks(const FrameView& frame, double plane_x, double diameter,
                                  bool include_wall_particles) {
  const std::size_t n = frame.position.size() / 3;
  const bool has_diam = frame.diameter.size() == n;
  const bool has_species = frame.species.size() == n;
  if (!std::isfinite(plane_x)) throw InputError("section: plane_x: expected a finite value (m)");
  if (n > 0 && !has_diam && !(diameter > 0))
    throw InputError(fmt::format("section: frame at step {} has no diameters; give the bead diameter", frame.step));
  std::vector<SectionDisk> disks;
  for (std::size_t p = 0; p < n; ++p) {
    const std::int32_t sp = has_species ? frame.species[p] : 0;
    if (sp == kSpeciesWall && !include_wall_particles) continue;
    const double r = 0.5 * (has_diam ? frame.diameter[p] : diameter);
    const double s = frame.position[3 * p] - plane_x;
    if (!(std::abs(s) < r)) continue;
    SectionDisk d;
    d.y = frame.position[3 * p + 1];
    d.z = frame.position[3 * p + 2];
    d.radius = std::sqrt((r - s) * (r + s));
    d.s = s;
    d.species = sp;
    d.index = static_cast<std::int64_t>(p);
    disks.push_back(d);
  }
  return disks;
}

bool SectionCutOptions::IsValid(std::string* why) const {
  auto nonneg = [](double v) { return v >= 0 && std::isfinite(v); };
  if (!std::isfinite(plane_x)) return Fail(why, "plane_x: expected a finite value (m)");
  if (!tumbler.IsValid(why)) return false;
  if (!nonneg(diameter)) return Fail(why, fmt::format("diameter: expected >= 0 m, got {:g}", diameter));
  if (!nonneg(pixel)) return Fail(why, fmt::format("pixel: expected >= 0 m, got {:g}", pixel));
  if (!nonneg(rim_margin)) return Fail(why, fmt::format("rim_margin: expected >= 0 m, got {:g}", rim_margin));
  if (!(surface_coverage > 0 && surface_coverage < 1))
    return Fail(why, fmt::format("surface_coverage: expected (0, 1), got {:g}", surface_coverage));
  if (surface_level && !std::isfinite(*surface_level)) return Fail(why, "surface_level: expected a finite height (m)");
  if (!nonneg(smoothing)) return Fail(why, fmt::format("smoothing: expected >= 0 m, got {:g}", smoothing));
  if (!(min_band_level > 0 && min_band_level <= 1))
    return Fail(why, fmt::format("min_band_level: expected (0, 1], got {:g}", min_band_level));
  if (!nonneg(depth_step)) return Fail(why, fmt::format("depth_step: expected >= 0 m, got {:g}", depth_step));
  return true;
}

std::string SectionCut::BriefReport() const {
  if (!ok) return "section: " + message;
  int band = 0;
  for (const SectionRow& r : rows) band += r.band;
  return fmt::format(
      "section x = {:.4g} m: {} disks; light {:.3f}, dark {:.3f}, gelatin {:.3f}; free surface {}; "
      "band on {} of {} rows",
      plane_x, disks.size(), fraction_light, fraction_dark, fraction_gelatin,
      surface_found ? fmt::format("at y = {:.4g} m", surface_y) : std::string("not found"), band, rows.size());
}

ObservationTable MakeSectionCutTable(const std::vector<SectionCut>& cuts) {
  std::vector<core::SectionBandRow> rows;
  std::vector<double> lf;
  for (const SectionCut& c : cuts)
    for (const SectionRow& r : c.rows) {
      if (!r.band) continue;
      core::SectionBandRow row;
      row.plane_x = c.plane_x;
      row.depth = r.depth;
      row.y = r.y;
      row.left = r.left;
      row.right = r.right;
      row.level = r.level;
      row.left_at_wall = r.left_at_wall;
      row.right_at_wall = r.right_at_wall;
      rows.push_back(row);
      lf.push_back(r.light_fraction);
    }
  ObservationTable t = core::MakeSectionBandTable(rows, "simulation section");
  t.AddReal("light_fraction", "1", lf);
  return t;
}

ObservationTable SectionCut::ToTable() const { return MakeSectionCutTable({*this}); }

namespace {

// The label raster of a section: nz columns along the axis (z) by ny rows (y, top down), cells
// of `p` metres; the inside of the tumbler is gelatin unless a cut disk covers the cell.
struct SectionRaster {
  double p = 0;  // cell size, m
  int nz = 0, ny = 0;
  double z0 = 0, ytop = 0;            // z of the left edge, y of the top edge, m
  int row_first = -1, row_last = -1;  // the rows with an inside cell
  std::vector<std::uint8_t> lab;

  double zc(double c) const { return z0 + (c + 0.5) * p; }    // z of (fractional) column c
  double yr(double j) const { return ytop - (j + 0.5) * p; }  // y of (fractional) row j
  std::uint8_t& at(int j, int c) { return lab[static_cast<std::size_t>(j) * nz + c]; }
  std::uint8_t at(int j, int c) const { return lab[static_cast<std::size_t>(j) * nz + c]; }
};

// Rasterises the section: the inside (rim margin from the options, or rs / 150 + one cell), then
// every cut disk as light (band species) or dark; sets the class fractions.
SectionRaster LabelSection(const Tumbler& tumbler, const SectionCutOptions& options, double p, SectionCut& res) {
  const double W = tumbler.half_width(), rs = res.section_radius;
  SectionRaster g;
  g.p = p;
  g.nz = std::max(1, static_cast<int>(std::ceil(2 * W / p)));
  g.ny = std::max(1, static_cast<int>(std::ceil(2 * rs / p)));
  if (static_cast<double>(g.nz) * g.ny > 4e8)
    throw InputError(fmt::format("section: pixel {:g} m gives a {} x {} raster; use a larger pixel", p, g.nz, g.ny));
  g.z0 = -0.5 * g.nz * p;
  g.ytop = 0.5 * g.ny * p;
  const double margin = options.rim_margin > 0 ? options.rim_margin : rs / 150 + p;
  const bool sphere = tumbler.shape() == TumblerShape::kSphere;
  const double x2 = options.plane_x * options.plane_x;
  auto inside = [&](double y, double z) {
    if (sphere) return std::hypot(y, z) <= rs - margin;
    if (std::abs(z) > W - margin) return false;
    return std::sqrt(x2 + y * y) <= tumbler.Radius(z) - margin;
  };
  g.lab.assign(static_cast<std::size_t>(g.nz) * g.ny, kOutside);
  for (int j = 0; j < g.ny; ++j)
    for (int c = 0; c < g.nz; ++c)
      if (inside(g.yr(j), g.zc(c))) {
        g.at(j, c) = kGelatin;
        if (g.row_first < 0) g.row_first = j;
        g.row_last = j;
      }
  if (g.row_first < 0) throw InputError("section: the tumbler's section is smaller than one cell; use a smaller pixel");
  for (const SectionDisk& k : res.disks) {
    const std::uint8_t v = k.species == kSpeciesLight ? kLight : kDark;
    const int j0 = std::max(0, static_cast<int>(std::floor((g.ytop - k.y - k.radius) / p - 0.5)));
    const int j1 = std::min(g.ny - 1, static_cast<int>(std::ceil((g.ytop - k.y + k.radius) / p - 0.5)));
    const int c0 = std::max(0, static_cast<int>(std::floor((k.z - k.radius - g.z0) / p - 0.5)));
    const int c1 = std::min(g.nz - 1, static_cast<int>(std::ceil((k.z + k.radius - g.z0) / p - 0.5)));
    const double r2 = k.radius * k.radius;
    for (int j = j0; j <= j1; ++j) {
      const double dy = g.yr(j) - k.y;
      for (int c = c0; c <= c1; ++c) {
        const double dz = g.zc(c) - k.z;
        if (dy * dy + dz * dz <= r2 && g.at(j, c) != kOutside) g.at(j, c) = v;
      }
    }
  }
  long long n_in = 0, n_cls[4] = {0, 0, 0, 0};
  for (std::uint8_t v : g.lab)
    if (v != kOutside) {
      ++n_in;
      ++n_cls[v];
    }
  res.fraction_gelatin = double(n_cls[kGelatin]) / n_in;
  res.fraction_dark = double(n_cls[kDark]) / n_in;
  res.fraction_light = double(n_cls[kLight]) / n_in;
  return g;
}

// The free surface as a fractional row: the options' level, or the first row from the top whose
// bead coverage (averaged over 2 hw + 1 rows) reaches the options' coverage. Sets
// res.surface_found and res.surface_y.
double FindSurfaceRow(const SectionRaster& g, const SectionCutOptions& options, SectionCut& res) {
  if (options.surface_level) {
    res.surface_found = true;
    res.surface_y = *options.surface_level;
    return (g.ytop - res.surface_y) / g.p - 0.5;
  }
  std::vector<double> cover(g.ny, 0.0);
  for (int j = g.row_first; j <= g.row_last; ++j) {
    int nin = 0, nb = 0;
    for (int c = 0; c < g.nz; ++c) {
      nin += g.at(j, c) != kOutside;
      nb += g.at(j, c) >= kDark;
    }
    cover[j] = nin > 0 ? double(nb) / nin : 0.0;
  }
  const int hw = std::max(1, static_cast<int>(res.section_radius / g.p / 100));
  for (int j = g.row_first + hw; j < g.row_last + 1 - hw; ++j) {
    double m = 0;
    for (int k = -hw; k <= hw; ++k) m += cover[j + k];
    if (m / (2 * hw + 1) >= options.surface_coverage) {
      res.surface_found = true;
      res.surface_y = g.yr(j);
      return j;
    }
  }
  return 0;
}

// Light and bead maps smoothed along z (sigma sm cells), a row at a time, computed when a
// sampled row first needs them (rows reflected at the raster's edges, as OpenCV's border).
class ZSmoothedRows {
 public:
  ZSmoothedRows(const SectionRaster& g, double sm)
      : g_(g),
        kz_(GaussianTaps(sm)),
        rz_(static_cast<int>(kz_.size()) / 2),
        lz_(static_cast<std::size_t>(g.ny) * g.nz),
        bz_(lz_.size()),
        done_(g.ny, 0) {}

  // The row jj (reflected into the raster); returns its index.
  int Ensure(int jj) {
    const int j = Reflect(jj, g_.ny);
    if (done_[j]) return j;
    float* lo = light(j);
    float* bo = bead(j);
    for (int c = 0; c < g_.nz; ++c) {
      float ls = 0, bs = 0;
      for (int t = -rz_; t <= rz_; ++t) {
        const std::uint8_t v = g_.at(j, Reflect(c + t, g_.nz));
        ls += kz_[t + rz_] * (v == kLight);
        bs += kz_[t + rz_] * (v >= kDark);
      }
      lo[c] = ls;
      bo[c] = bs;
    }
    done_[j] = 1;
    return j;
  }
  float* light(int j) { return &lz_[static_cast<std::size_t>(j) * g_.nz]; }
  float* bead(int j) { return &bz_[static_cast<std::size_t>(j) * g_.nz]; }

 private:
  const SectionRaster& g_;
  std::vector<float> kz_;
  int rz_;
  std::vector<float> lz_, bz_;
  std::vector<char> done_;
};

// Sampled rows below the surface: smoothed light fraction among beads, band edges by the
// half-level rule shared with the photographed sections (core/band_edges.h).
void FindBandRows(const SectionRaster& g, const SectionCutOptions& options, double surface_row, SectionCut& res) {
  const double p = g.p;
  const int nz = g.nz;
  const int j_start = std::max(g.row_first, static_cast<int>(std::ceil(surface_row - 1e-9)));
  const int j_end = g.row_last + 1;
  const int step = options.depth_step > 0 ? std::max(1, static_cast<int>(std::lround(options.depth_step / p)))
                                          : std::max(1, (j_end - j_start) / 100);
  const double sm = options.smoothing > 0 ? options.smoothing / p : std::max(1.0, res.section_radius / p / 40);
  ZSmoothedRows zrows(g, sm);
  const std::vector<float> ky = GaussianTaps(0.5 * sm);
  const int ry = static_cast<int>(ky.size()) / 2;
  std::vector<float> lr(nz), br(nz), f(nz);
  for (int j = j_start; j < j_end; j += step) {
    int x0 = -1, x1 = -1, n_light = 0, n_bead = 0;
    for (int c = 0; c < nz; ++c)
      if (g.at(j, c) != kOutside) {
        if (x0 < 0) x0 = c;
        x1 = c;
        n_light += g.at(j, c) == kLight;
        n_bead += g.at(j, c) >= kDark;
      }
    if (x0 < 0 || x1 - x0 < 8) continue;
    SectionRow row;
    row.y = g.yr(j);
    row.depth = (j - surface_row) * p;
    row.light_fraction = n_bead > 0 ? double(n_light) / n_bead : 0.0;
    std::fill(lr.begin(), lr.end(), 0.f);
    std::fill(br.begin(), br.end(), 0.f);
    for (int t = -ry; t <= ry; ++t) {
      const int jj = zrows.Ensure(j + t);
      const float* lo = zrows.light(jj);
      const float* bo = zrows.bead(jj);
      const float w = ky[t + ry];
      for (int c = 0; c < nz; ++c) {
        lr[c] += w * lo[c];
        br[c] += w * bo[c];
      }
    }
    for (int c = x0; c <= x1; ++c) f[c] = br[c] > 0.2f ? lr[c] / br[c] : 0.f;
    const core::HalfLevelEdges e = core::FindHalfLevelEdges<float>(f, x0, x1, options.min_band_level);
    if (e.found) {
      row.band = true;
      row.level = e.level;
      row.left = g.zc(e.left);
      row.right = g.zc(e.right);
      float dark_l = 0, dark_r = 0;
      for (int c = x0; c <= e.left_index; ++c) dark_l = std::max(dark_l, br[c] - lr[c]);
      for (int c = e.right_index; c <= x1; ++c) dark_r = std::max(dark_r, br[c] - lr[c]);
      row.left_at_wall = dark_l < 0.25f;
      row.right_at_wall = dark_r < 0.25f;
    }
    res.rows.push_back(row);
  }
}

}  // namespace

SectionCut CutSection(const FrameView& frame, const SectionCutOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("section: " + why);
  const Tumbler tumbler(options.tumbler);
  const double R = tumbler.max_radius();
  if (!(std::abs(options.plane_x) < R))
    throw InputError(
        fmt::format("section: plane_x = {:g} m lies outside the tumbler (radius {:g} m)", options.plane_x, R));
  SectionCut res;
  res.plane_x = options.plane_x;
  res.section_radius = std::sqrt((R - options.plane_x) * (R + options.plane_x));
  res.disks = CutDisks(frame, options.plane_x, options.diameter, options.include_wall_particles);
  if (res.disks.empty()) {
    res.message = fmt::format("no bead is cut by the plane x = {:g} m", options.plane_x);
    return res;
  }
  res.ok = true;
  // Bead diameter for the defaults: the largest cut disk's sphere (median would do as well).
  double d = options.diameter;
  if (!(d > 0)) {
    std::vector<double> ds;
    for (const SectionDisk& k : res.disks) ds.push_back(2 * std::hypot(k.radius, k.s));
    std::nth_element(ds.begin(), ds.begin() + ds.size() / 2, ds.end());
    d = ds[ds.size() / 2];
  }
  res.pixel = options.pixel > 0 ? options.pixel : d / 5;
  const SectionRaster g = LabelSection(tumbler, options, res.pixel, res);
  const double surface_row = FindSurfaceRow(g, options, res);
  if (!res.surface_found) {
    res.message = "no free surface found (bead coverage never reaches the threshold)";
    return res;
  }
  FindBandRows(g, options, surface_row, res);
  int band = 0;
  for (const SectionRow& r : res.rows) band += r.band;
  res.message = band ? fmt::format("band on {} of {} sampled rows", band, res.rows.size())
                     : std::string(
                           "no band on any row (no light beads cut, or the smoothed light fraction "
                           "stays below min_band_level)");
  return res;
}

}  // namespace tumbler::sim
