// (a) The wall view: beads near the inner wall as disks on the wall, seen through the shell.
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "internal.h"
#include "tumbler/core/error.h"
#include "tumbler/core/species.h"

namespace tumbler::render {

using internal::Canvas;
using internal::Coverage;
using internal::Layer;
using internal::Layers;

bool WallViewOptions::IsValid(std::string* why) const {
  if (!camera.IsValid(why)) return false;
  if (!(visible_depth > 0 && visible_depth <= 2)) {
    if (why) *why = "visible depth: expected (0, 2] bead diameters";
    return false;
  }
  return effects.IsValid(why);
}

calibration::WallCamera DefaultWallCamera(double inner_radius, double thickness, int width, int height,
                                          double refractive_index) {
  calibration::Shell shell;
  shell.inner_radius = inner_radius;
  shell.thickness = thickness;
  shell.refractive_index = refractive_index;
  const calibration::Intrinsics k = calibration::Intrinsics::Ideal(width, height, 1.2 * width);
  return calibration::WallCamera::BelowSphere(k, shell, 1.2 * 2 * inner_radius);
}

struct WallRenderer::Impl {
  WallViewOptions o;
  calibration::WallCamera cam;
  int w = 0, h = 0;
  // Per pixel: wall point P and its derivatives along image x and y (m, m/px); ok flag.
  std::vector<float> p, ju, jv;
  std::vector<std::uint8_t> ok;
  Eigen::Vector3d lo{0, 0, 0}, hi{0, 0, 0};  // bounding box of the seen wall points, m
  double max_mpp = 0;                        // largest metres per pixel on the wall
  std::int64_t wall_pixels = 0;
};

WallRenderer::WallRenderer(const WallViewOptions& options) : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("render wall view: " + why);
  Impl& m = *impl_;
  m.o = options;
  calibration::Shell shell = options.camera.shell();
  if (!options.refraction) {
    shell.refractive_index = 1.0;
    shell.outside_index = 1.0;
    shell.medium_index = 1.0;
  }
  m.cam = calibration::WallCamera(options.camera.intrinsics(), options.camera.cam_from_tumbler(), shell);
  m.w = m.cam.intrinsics().width;
  m.h = m.cam.intrinsics().height;
  const std::size_t n = static_cast<std::size_t>(m.w) * m.h;
  m.p.assign(3 * n, 0.f);
  m.ju.assign(3 * n, 0.f);
  m.jv.assign(3 * n, 0.f);
  m.ok.assign(n, 0);
  m.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
  m.hi = -m.lo;
  const double hd = 0.25;  // px, finite-difference half step
  auto trace = [&](double x, double y, Eigen::Vector3d* out) {
    const calibration::WallHit hit = m.cam.WallFromPixel(Eigen::Vector2d(x, y));
    if (!hit.ok()) return false;
    *out = hit.wall.point_in_tumbler;
    return true;
  };
  for (int y = 0; y < m.h; ++y)
    for (int x = 0; x < m.w; ++x) {
      Eigen::Vector3d c, a, b;
      if (!trace(x, y, &c)) continue;
      Eigen::Vector3d dx, dy;
      const bool xa = trace(x + hd, y, &a), xb = trace(x - hd, y, &b);
      if (xa && xb)
        dx = (a - b) / (2 * hd);
      else if (xa)
        dx = (a - c) / hd;
      else if (xb)
        dx = (c - b) / hd;
      else
        continue;
      const bool ya = trace(x, y + hd, &a), yb = trace(x, y - hd, &b);
      if (ya && yb)
        dy = (a - b) / (2 * hd);
      else if (ya)
        dy = (a - c) / hd;
      else if (yb)
        dy = (c - b) / hd;
      else
        continue;
      const std::size_t i = static_cast<std::size_t>(y) * m.w + x;
      for (int k = 0; k < 3; ++k) {
        m.p[3 * i + k] = static_cast<float>(c[k]);
        m.ju[3 * i + k] = static_cast<float>(dx[k]);
        m.jv[3 * i + k] = static_cast<float>(dy[k]);
      }
      m.ok[i] = 1;
      ++m.wall_pixels;
      m.lo = m.lo.cwiseMin(c);
      m.hi = m.hi.cwiseMax(c);
      m.max_mpp = std::max({m.max_mpp, dx.norm(), dy.norm()});
    }
}

WallRenderer::~WallRenderer() = default;
WallRenderer::WallRenderer(WallRenderer&&) noexcept = default;
WallRenderer& WallRenderer::operator=(WallRenderer&&) noexcept = default;

const calibration::WallCamera& WallRenderer::camera() const { return impl_->cam; }
std::int64_t WallRenderer::wall_pixels() const { return impl_->wall_pixels; }

namespace {
struct Disk {
  float q[3];    // centre on the wall, m
  float radius;  // m
  float depth;   // centre's distance from the wall, m (front = small)
  int species;
  int tracer;  // tracer number k, or -1
  std::int64_t id;
};
}  // namespace

calibration::Raster WallRenderer::Render(const Frame& frame, std::int64_t frame_index, TracerTruth* truth,
                                         WallFrameStats* stats) const {
  if (truth == nullptr) return RenderAll(frame, frame_index, nullptr, stats);
  std::vector<TracerTruth> all;
  calibration::Raster img = RenderAll(frame, frame_index, &all, stats);
  *truth = all.empty() ? TracerTruth{} : all.front();
  return img;
}

namespace {

// The tracer number k of particle `id` (tracers sorted), or -1.
int TracerIndex(const std::vector<std::int64_t>& tracers, std::int64_t id) {
  const auto it = std::lower_bound(tracers.begin(), tracers.end(), id);
  return it != tracers.end() && *it == id ? static_cast<int>(it - tracers.begin()) : -1;
}

// The disks of the beads within visible_depth diameters of the wall (radius ri), projected onto
// it, inside the seen wall's box [lo, hi] (with a bead's margin); *rmax the largest disk.
std::vector<Disk> NearWallDisks(const Frame& frame, double ri, double visible_depth, const Eigen::Vector3d& lo,
                                const Eigen::Vector3d& hi, const std::vector<std::int64_t>& tracers, double* rmax) {
  const std::size_t np = frame.particles();
  const bool have_species = frame.species.size() == np;
  std::vector<Disk> disks;
  double& rm = *rmax;
  rm = 0;
  for (std::size_t i = 0; i < np; ++i) {
    const Eigen::Vector3d c(frame.position[3 * i], frame.position[3 * i + 1], frame.position[3 * i + 2]);
    const double rc = c.norm(), r = 0.5 * frame.diameter[i];
    const double s = ri - rc;
    if (!(rc > 0) || s > visible_depth * 2 * r) continue;
    const double rad = s <= r ? r : std::sqrt(std::max(0.0, r * r - (s - r) * (s - r)));
    if (!(rad > 0)) continue;
    const Eigen::Vector3d q = c * (ri / rc);
    if ((q.array() < lo.array() - 2 * r).any() || (q.array() > hi.array() + 2 * r).any()) continue;
    Disk d;
    for (int k = 0; k < 3; ++k) d.q[k] = static_cast<float>(q[k]);
    d.radius = static_cast<float>(rad);
    d.depth = static_cast<float>(s);
    d.species = have_species ? frame.species[i] : 0;
    d.id = static_cast<std::int64_t>(i);
    d.tracer = d.species == kSpeciesTracer ? TracerIndex(tracers, d.id) : -1;
    disks.push_back(d);
    rm = std::max(rm, rad);
  }
  return disks;
}

// A dense grid over the seen wall (cells of 2 reach, at most ~128 per axis: a frame without
// beads near the wall needs no fine grid) listing the disks by the cell of their centre.
struct DiskGrid {
  Eigen::Vector3d g0;
  double cell = 0, reach = 0;
  Eigen::Vector3i dims;
  std::vector<int> cstart, citems;  // disks of cell c: citems[cstart[c] .. cstart[c + 1])
  std::size_t flat(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(iz) * dims[1] + iy) * dims[0] + ix;
  }
};

DiskGrid BuildDiskGrid(const std::vector<Disk>& disks, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                       double reach) {
  DiskGrid g;
  g.reach = reach;
  g.cell = std::max({2 * reach, 1e-6, (hi - lo).maxCoeff() / 128.0});
  g.g0 = lo - Eigen::Vector3d::Constant(reach);
  for (int k = 0; k < 3; ++k)
    g.dims[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo[k] + 2 * reach) / g.cell)) + 1);
  const std::size_t ncell = static_cast<std::size_t>(g.dims[0]) * g.dims[1] * g.dims[2];
  g.cstart.assign(ncell + 1, 0);
  g.citems.assign(disks.size(), 0);
  std::vector<std::size_t> dcell(disks.size());
  for (std::size_t k = 0; k < disks.size(); ++k) {
    const float* q = disks[k].q;
    const int ix = std::clamp(static_cast<int>((q[0] - g.g0[0]) / g.cell), 0, g.dims[0] - 1);
    const int iy = std::clamp(static_cast<int>((q[1] - g.g0[1]) / g.cell), 0, g.dims[1] - 1);
    const int iz = std::clamp(static_cast<int>((q[2] - g.g0[2]) / g.cell), 0, g.dims[2] - 1);
    dcell[k] = g.flat(ix, iy, iz);
    ++g.cstart[dcell[k] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) g.cstart[c + 1] += g.cstart[c];
  std::vector<int> fill(g.cstart.begin(), g.cstart.end() - 1);
  for (std::size_t k = 0; k < disks.size(); ++k) g.citems[fill[dcell[k]]++] = static_cast<int>(k);
  return g;
}

// The layers of one pixel: every disk whose edge (antialiased over the pixel's footprint on
// the wall, Ju and Jv per image px) covers the wall point P.
void PixelLayers(const float* P, const float* Ju, const float* Jv, const DiskGrid& grid, const std::vector<Disk>& disks,
                 double max_mpp, const Palette& pal, bool shading, Layers* layers) {
  const double reach = grid.reach, cell = grid.cell;
  const Eigen::Vector3d& g0 = grid.g0;
  const Eigen::Vector3i& dims = grid.dims;
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::clamp(static_cast<int>((P[k] - reach - g0[k]) / cell), 0, dims[k] - 1);
    hi[k] = std::clamp(static_cast<int>((P[k] + reach - g0[k]) / cell), 0, dims[k] - 1);
  }
  for (int iz = lo[2]; iz <= hi[2]; ++iz)
    for (int iy = lo[1]; iy <= hi[1]; ++iy)
      for (int ix = lo[0]; ix <= hi[0]; ++ix) {
        const std::size_t c = grid.flat(ix, iy, iz);
        for (int k = grid.cstart[c]; k < grid.cstart[c + 1]; ++k) {
          const Disk& d = disks[grid.citems[k]];
          const double dx = P[0] - d.q[0], dy = P[1] - d.q[1], dz = P[2] - d.q[2];
          const double dist2 = dx * dx + dy * dy + dz * dz;
          if (dist2 > (d.radius + 1.5 * max_mpp) * (d.radius + 1.5 * max_mpp)) continue;
          const double dist = std::sqrt(dist2);
          double alpha;
          if (dist < 1e-12) {
            alpha = 1.0;
          } else {
            const double gu = (Ju[0] * dx + Ju[1] * dy + Ju[2] * dz) / dist;
            const double gv = (Jv[0] * dx + Jv[1] * dy + Jv[2] * dz) / dist;
            const double g = std::sqrt(gu * gu + gv * gv);
            alpha = g > 0 ? Coverage((dist - d.radius) / g) : (dist < d.radius ? 1.0 : 0.0);
          }
          if (alpha <= 0) continue;
          Layer l;
          l.depth = d.depth;
          l.alpha = alpha;
          l.color = d.tracer >= 0 ? pal.TracerColor(d.tracer) : pal.ColorOf(d.species);
          if (shading) l.color = internal::Scale(l.color, internal::SphereShade(std::min(1.0, dist / d.radius)));
          l.label = d.species;
          l.id = d.id;
          l.centre_inside = dist < d.radius;
          layers->Add(l);
        }
      }
}

// Adds each tracer's visible weight at pixel (x, y) to its coverage and first moments.
void AddTracerCoverage(const Layers& layers, const std::vector<std::int64_t>& tracers, int x, int y,
                       std::vector<double>& tw, std::vector<double>& twx, std::vector<double>& twy) {
  for (int k = 0; k < layers.n; ++k) {
    const std::int64_t id = layers.l[k].id;
    if (layers.l[k].label != kSpeciesTracer) continue;
    const int t = TracerIndex(tracers, id);
    if (t < 0) continue;
    bool first = true;  // the same tracer twice at a pixel is impossible, but count it once
    for (int q = 0; q < k; ++q) first &= layers.l[q].id != id;
    if (!first) continue;
    const double w = layers.VisibleWeight(id);
    tw[t] += w;
    twx[t] += w * x;
    twy[t] += w * y;
  }
}

// The tracers' truth: where the camera sees each centre (when near enough the wall), and the
// centroid and area of its visible coverage.
void TracerTruths(const Frame& frame, const std::vector<std::int64_t>& tracers, const std::vector<double>& tw,
                  const std::vector<double>& twx, const std::vector<double>& twy, const calibration::WallCamera& cam,
                  double visible_depth, int w, int h, const Palette& pal, std::vector<TracerTruth>* truths) {
  const double ri = cam.shell().inner_radius;
  truths->assign(tracers.size(), TracerTruth{});
  for (std::size_t k = 0; k < tracers.size(); ++k) {
    TracerTruth& tr = (*truths)[k];
    const std::int64_t t = tracers[k];
    tr.index = static_cast<int>(k);
    tr.color = pal.TracerColor(static_cast<int>(k));
    tr.present = true;
    tr.id = t;
    const Eigen::Vector3d c(frame.position[3 * t], frame.position[3 * t + 1], frame.position[3 * t + 2]);
    const double rc = c.norm(), r = 0.5 * frame.diameter[t];
    tr.depth = ri - rc;
    tr.image_area = tw[k];
    if (tw[k] > 0) {
      tr.image_x = twx[k] / tw[k];
      tr.image_y = twy[k] / tw[k];
    }
    if (rc > 0 && tr.depth <= visible_depth * 2 * r) {
      const Eigen::Vector3d q = c * (ri / rc);
      const double z = q.z(), phi = std::atan2(q.x(), -q.y());
      const calibration::PixelHit ph = cam.PixelFromWall(z, phi);
      if (ph.ok() && ph.pixel.x() >= 0 && ph.pixel.x() <= w - 1 && ph.pixel.y() >= 0 && ph.pixel.y() <= h - 1) {
        tr.visible = true;
        tr.x = ph.pixel.x();
        tr.y = ph.pixel.y();
        tr.z = z;
        tr.phi = phi;
      }
    }
  }
}

}  // namespace

calibration::Raster WallRenderer::RenderAll(const Frame& frame, std::int64_t frame_index,
                                            std::vector<TracerTruth>* truths, WallFrameStats* stats) const {
  const Impl& m = *impl_;
  const double ri = m.cam.shell().inner_radius;
  const std::size_t np = frame.particles();
  if (frame.diameter.size() != np)
    throw InputError(
        fmt::format("render wall view: frame at step {}: {} diameters for {} particles (the "
                    "snapshots must store /particles/all/diameter)",
                    frame.step, frame.diameter.size(), np));
  const std::vector<std::int64_t> tracers = FindTracers(frame);
  double rmax = 0;
  const std::vector<Disk> disks = NearWallDisks(frame, ri, m.o.visible_depth, m.lo, m.hi, tracers, &rmax);
  if (stats) stats->beads_drawn = static_cast<int>(disks.size());
  const DiskGrid grid = BuildDiskGrid(disks, m.lo, m.hi, rmax + 1.5 * m.max_mpp);
  // Each tracer's visible coverage and its first moments.
  std::vector<double> tw(tracers.size(), 0.0), twx(tracers.size(), 0.0), twy(tracers.size(), 0.0);
  // Per pixel: the disks covering it, composited front to back over the gap colour.
  Canvas canvas(m.w, m.h);
  const Palette& pal = m.o.palette;
  for (int y = 0; y < m.h; ++y)
    for (int x = 0; x < m.w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * m.w + x;
      if (!m.ok[i]) {
        canvas.Set(x, y, pal.background);
        continue;
      }
      Layers layers;
      PixelLayers(&m.p[3 * i], &m.ju[3 * i], &m.jv[3 * i], grid, disks, m.max_mpp, pal, m.o.effects.shading, &layers);
      layers.Sort();
      canvas.Set(x, y, layers.Composite(pal.gap, 0, nullptr));
      AddTracerCoverage(layers, tracers, x, y, tw, twx, twy);
    }
  if (truths) TracerTruths(frame, tracers, tw, twx, twy, m.cam, m.o.visible_depth, m.w, m.h, pal, truths);
  return internal::Finish(canvas, m.o.effects, frame_index);
}

}  // namespace tumbler::render
