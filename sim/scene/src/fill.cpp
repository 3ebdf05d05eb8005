#include "tumbler/sim/fill.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/sim/rough_wall.h"
#include "tumbler/sim/scene_loader.h"
#include "tumbler/sim/step.h"

namespace tumbler::sim {
namespace {

Wall WallFromShape(const TumblerGeometry& s) {
  Wall w;
  switch (s.shape) {
    case TumblerShape::kSphere:
      w.geometry = WallGeometry::kSphere;
      w.radius = s.diameter / 2.0;
      break;
    case TumblerShape::kCylinder:
      w.geometry = WallGeometry::kCylinder;
      w.radius = s.diameter / 2.0;
      w.half_width = s.width / 2.0;
      break;
    case TumblerShape::kDoubleCone:
      w.geometry = WallGeometry::kDoubleCone;
      w.radius = s.equator_diameter / 2.0;
      w.pole_radius = s.pole_diameter / 2.0;
      w.half_width = s.width / 2.0;
      break;
  }
  w.rotates = true;
  return w;
}

const char* ShapeEffect(TumblerShape s) {
  switch (s) {
    case TumblerShape::kSphere:
      return "tumbler:sphere";
    case TumblerShape::kCylinder:
      return "tumbler:cylinder";
    case TumblerShape::kDoubleCone:
      return "tumbler:double-cone";
  }
  return "tumbler";
}

// Is p at least `margin` inside the shape?
bool InsideBy(const TumblerGeometry& s, const Eigen::Vector3d& p, double margin) {
  const double r = std::hypot(p.x(), p.y());
  switch (s.shape) {
    case TumblerShape::kSphere:
      return p.norm() <= s.diameter / 2.0 - margin;
    case TumblerShape::kCylinder:
      return r <= s.diameter / 2.0 - margin && std::abs(p.z()) <= s.width / 2.0 - margin;
    case TumblerShape::kDoubleCone: {
      const double W = s.width / 2.0, re = s.equator_diameter / 2.0, rp = s.pole_diameter / 2.0;
      if (std::abs(p.z()) > W - margin) return false;
      const double slope = (re - rp) / W;  // tan(theta)
      const double cos_t = 1.0 / std::sqrt(1.0 + slope * slope);
      // perpendicular distance to the cone surface = (r(z) - r) cos(theta)
      return (re - slope * std::abs(p.z()) - r) * cos_t >= margin;
    }
  }
  return false;
}

double MaxRadius(const TumblerGeometry& s) {
  return s.shape == TumblerShape::kDoubleCone ? s.equator_diameter / 2.0 : s.diameter / 2.0;
}
double HalfWidth(const TumblerGeometry& s) {
  return s.shape == TumblerShape::kSphere ? s.diameter / 2.0 : s.width / 2.0;
}

// All lattice sites inside the shape by `margin`; cubic (fcc = false) or FCC.
std::vector<Eigen::Vector3d> Sites(const TumblerGeometry& s, double a, double margin, bool fcc) {
  std::vector<Eigen::Vector3d> out;
  const double R = MaxRadius(s), W = HalfWidth(s);
  const int nx = static_cast<int>(std::ceil(R / a)) + 1, nz = static_cast<int>(std::ceil(W / a)) + 1;
  // FCC: cubic cells of edge a * sqrt(2) with 4 sites each (nearest neighbours at a).
  const double cell = fcc ? a * std::sqrt(2.0) : a;
  const int mx = static_cast<int>(std::ceil(R / cell)) + 1, mz = static_cast<int>(std::ceil(W / cell)) + 1;
  static const double kBasis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const int nb = fcc ? 4 : 1;
  (void)nx;
  (void)nz;
  for (int j = -mx; j <= mx; ++j)  // y slowest: lowest layers first after the sort anyway
    for (int k = -mz; k <= mz; ++k)
      for (int i = -mx; i <= mx; ++i)
        for (int b = 0; b < nb; ++b) {
          const Eigen::Vector3d p((i + kBasis[b][0]) * cell, (j + kBasis[b][1]) * cell, (k + kBasis[b][2]) * cell);
          if (InsideBy(s, p, margin)) out.push_back(p);
        }
  return out;
}

// Where the tracer beads go among the insertion lattice `sites` (the first `n_beads` of them
// are the bed). One tracer: the site nearest (0, y_mid, 0), the middle of the bed. Several:
// tracer k at the lowest site (at the wall) of the slice |z - z_k| <= spacing / 2, with z_k
// spread evenly over (-0.85, 0.85) x the bed's largest |z|, so each starts as a surface bead at
// its own place along the axis.
std::vector<Eigen::Vector3d> PlaceTracers(const Scene& scene, const std::vector<Eigen::Vector3d>& sites,
                                          std::size_t n_beads, int count, double margin, double spacing) {
  const TumblerGeometry& shape = scene.tumbler->geometry;
  const double d = scene.bed.diameter, dt_d = *scene.bed.tracer_diameter;
  const double tmargin = margin + (dt_d - d) / 2.0;
  std::vector<Eigen::Vector3d> out;
  if (count == 1) {
    const double y_mid = sites[n_beads / 2].y();
    const Eigen::Vector3d target = scene.bed.tracer_near.value_or(Eigen::Vector3d(0.0, y_mid, 0.0));
    double best = 1e300;
    Eigen::Vector3d pos = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : sites) {
      if (!InsideBy(shape, p, tmargin)) continue;
      const double dist = (p - target).squaredNorm();
      if (dist < best) {
        best = dist;
        pos = p;
      }
    }
    if (best == 1e300)
      throw InputError(
          fmt::format("{}: [particles] tracer_diameter: a {:g} m tracer does not fit "
                      "into the tumbler",
                      scene.source_name, dt_d));
    out.push_back(pos);
    return out;
  }
  double zmax = 0;
  for (std::size_t i = 0; i < n_beads && i < sites.size(); ++i) zmax = std::max(zmax, std::abs(sites[i].z()));
  for (int k = 0; k < count; ++k) {
    const double zk = 0.85 * zmax * (2.0 * (k + 0.5) / count - 1.0);
    const Eigen::Vector3d* best = nullptr;
    for (std::size_t i = 0; i < n_beads && i < sites.size(); ++i) {
      const Eigen::Vector3d& p = sites[i];
      if (std::abs(p.z() - zk) > 0.5 * spacing || !InsideBy(shape, p, tmargin)) continue;
      bool clear = true;
      for (const Eigen::Vector3d& q : out) clear &= (p - q).norm() >= 1.001 * dt_d;
      if (clear && (best == nullptr || p.y() < best->y())) best = &p;
    }
    if (best == nullptr)
      throw InputError(fmt::format("{}: [particles] tracers: no room for tracer {} of {} ({:g} m) near z = {:g} m",
                                   scene.source_name, k + 1, count, dt_d, zk));
    out.push_back(*best);
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector3d> LatticeSites(const TumblerGeometry& shape, double d, double margin, std::size_t count,
                                          std::uint64_t jitter_seed, double* spacing) {
  std::vector<Eigen::Vector3d> sites;
  double a = 0.0;
  bool ok = false;
  // As loose as possible (a looser lattice settles into a random packing, not a crystal).
  for (double f = 1.15; f >= 1.02 - 1e-12 && !ok; f -= 0.01) {
    a = f * d;
    sites = Sites(shape, a, margin, false);
    ok = sites.size() >= count;
  }
  for (double f = 1.10; f >= 1.02 - 1e-12 && !ok; f -= 0.02) {
    a = f * d;
    sites = Sites(shape, a, margin, true);
    ok = sites.size() >= count;
  }
  if (!ok)
    throw InputError(
        fmt::format("[tumbler] fill: {} beads of diameter {:g} m do not fit into the tumbler without overlap "
                    "(at most {}); lower fill or [fill] packing_fraction",
                    count, d, sites.size()));
  // Lowest first; ties (one lattice layer) in a fixed order (x, then z).
  std::stable_sort(sites.begin(), sites.end(), [](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return p.x() < q.x();
  });
  sites.resize(count);
  // Jitter within the gap: |offset| <= (a - 1.001 d)/2 per site keeps every pair apart.
  std::mt19937_64 rng(jitter_seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double amp = std::max(0.0, (a - 1.001 * d) / 2.0) / std::sqrt(3.0);
  for (Eigen::Vector3d& p : sites) {
    Eigen::Vector3d off(u(rng), u(rng), u(rng));
    Eigen::Vector3d q = p + amp * off;
    if (InsideBy(shape, q, margin)) p = q;
  }
  if (spacing) *spacing = a;
  return sites;
}

namespace {

// The model's contact laws, gravity, time step and skin from the scene; the effects they switch on.
void SetModelFromScene(const Scene& scene, int threads, BuiltScene& b) {
  Model& m = b.model;
  const ContactParams& c = scene.contact;
  m.particle_particle = {c.particle.stiffness, c.particle.damping, c.particle.tangential_stiffness,
                         c.particle.friction};
  m.particle_wall = {c.wall.stiffness, c.wall.damping, c.wall.tangential_stiffness, c.wall.friction};
  m.gravity = scene.gravity;
  m.dt = scene.integration.dt;
  m.skin = 0.25 * scene.reference_diameter;
  m.execution.threads = threads;
  m.tangential_law = scene.material.tangential_law;
  if (c.particle.friction > 0.0) b.effects.push_back("tangential_history");
  if (c.particle.friction > 0.0 && m.tangential_law != TangentialLaw::kCundallStrack)
    b.effects.push_back(std::string("tangential_law: ") + ToString(m.tangential_law));
  if (scene.gravity.squaredNorm() > 0.0) b.effects.push_back("gravity");
}

// An explicit scene: its [[particle]] entries and [[wall]]s (curved walls centred at the origin,
// all rotating walls at one rate).
void BuildExplicit(const Scene& scene, BuiltScene& b) {
  Model& m = b.model;
  const double rho = scene.material.density;
  for (const ParticleSpec& p : scene.particles) {
    AddSphere(m, p.diameter, rho, p.species);
    for (int k = 0; k < 3; ++k) {
      b.x0.push_back(p.position[k]);
      b.v0.push_back(p.velocity[k]);
      b.w0.push_back(p.angular_velocity[k]);
    }
  }
  b.n_bed = static_cast<int>(scene.particles.size());
  double rpm = 0.0;
  for (const WallSpec& ws : scene.walls) {
    Wall w;
    if (ws.kind == WallKind::kPlane) {
      w.geometry = WallGeometry::kPlane;
      w.point = ws.point;
      w.normal = ws.normal;
      w.rotates = false;
    } else {
      if (ws.center.norm() != 0.0)
        throw InputError(
            fmt::format("{}:{}: [[wall]] center: the engine's curved walls are centred at the origin, got "
                        "[{:g}, {:g}, {:g}]",
                        scene.source_name, ws.line, ws.center.x(), ws.center.y(), ws.center.z()));
      w = WallFromShape(ws.geometry);
      w.rotates = ws.rpm != 0.0;
      if (ws.rpm != 0.0) {
        if (rpm != 0.0 && rpm != ws.rpm)
          throw InputError(
              fmt::format("{}:{}: [[wall]] rpm: all rotating walls turn together; "
                          "expected {:g}, got {:g}",
                          scene.source_name, ws.line, rpm, ws.rpm));
        rpm = ws.rpm;
      }
      if (m.container < 0) m.container = static_cast<int>(m.walls.size());
    }
    m.walls.push_back(w);
  }
  m.omega = rpm * 2.0 * std::numbers::pi / 60.0;
  b.rotation_omega = m.omega;
  if (m.omega != 0.0) b.effects.push_back("rotation");
  b.effects.push_back("explicit_particles");
}

// A tumbler scene: the wall (smooth, or rough: a fixed monolayer with a backstop), the bed on a
// lattice with the tracers placed, still; rotation starts after settling.
void BuildTumbler(const Scene& scene, std::optional<std::size_t> bead_count, BuiltScene& b) {
  Model& m = b.model;
  const double rho = scene.material.density;
  const TumblerSpec& t = *scene.tumbler;
  const double d = scene.bed.diameter;
  b.effects.push_back(ShapeEffect(t.geometry.shape));
  const Wall wall = WallFromShape(t.geometry);
  double margin = 0.55 * d;
  std::vector<Eigen::Vector3d> wall_sites;
  if (t.wall == WallSurface::kRough) {
    RoughWallOptions ro;
    ro.diameter = t.wall_bead_diameter.value_or(d);
    ro.spacing = 1.0;
    wall_sites = RoughWallPositions(wall, ro);
    m.walls.push_back(BackstopWall(wall, ro.diameter / 2.0));
    margin = 0.55 * d + 0.5 * ro.diameter;  // wall beads sit on the surface and protrude half their size inward
    b.effects.push_back("rough_wall");
  } else {
    m.walls.push_back(wall);
    b.effects.push_back("smooth_wall");
  }
  m.container = 0;
  const std::size_t n_beads = bead_count.value_or(BedParticleCount(scene));
  const int n_tracers = scene.bed.tracer_diameter ? std::max(1, scene.bed.tracers) : 0;
  const double dt_d = n_tracers > 0 ? *scene.bed.tracer_diameter : 0.0;
  // Enough sites for the beads plus the ones the tracers displace.
  const double excl = n_tracers > 0 ? std::pow((dt_d + d) / d, 3.0) : 0.0;
  const std::size_t want =
      n_beads + static_cast<std::size_t>(n_tracers) * (static_cast<std::size_t>(std::ceil(2.0 * excl)) + 8);
  std::vector<Eigen::Vector3d> sites = LatticeSites(t.geometry, d, margin, want, scene.seed, &b.lattice_spacing);
  std::vector<Eigen::Vector3d> beads;
  std::vector<Eigen::Vector3d> tracer_pos;
  if (n_tracers > 0) {
    tracer_pos = PlaceTracers(scene, sites, n_beads, n_tracers, margin, b.lattice_spacing);
    for (const Eigen::Vector3d& p : sites) {
      if (beads.size() == n_beads) break;
      bool free = true;
      for (const Eigen::Vector3d& q : tracer_pos) free &= (p - q).norm() >= 1.001 * (dt_d + d) / 2.0;
      if (free) beads.push_back(p);
    }
    if (beads.size() < n_beads)
      throw InputError(fmt::format("{}: [tumbler] fill: the beads and the tracer do not fit", scene.source_name));
  } else {
    beads = std::move(sites);
  }
  double ymin = 1e300, ymax = -1e300;
  for (const Eigen::Vector3d& p : beads) {
    AddSphere(m, d, rho, kSpeciesDark);
    for (int k = 0; k < 3; ++k) b.x0.push_back(p[k]);
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  for (const Eigen::Vector3d& p : tracer_pos) {
    b.tracer_ids.push_back(AddSphere(m, dt_d, rho, kSpeciesTracer));
    for (int k = 0; k < 3; ++k) b.x0.push_back(p[k]);
  }
  if (!tracer_pos.empty()) {
    b.tracer_id = b.tracer_ids.front();
    b.n_tracers = static_cast<int>(tracer_pos.size());
    b.effects.push_back("tracer");
  }
  b.n_bed = m.n;
  b.fall_height = ymax - ymin;
  for (const Eigen::Vector3d& p : wall_sites) {
    AddFixedSphere(m, t.wall_bead_diameter.value_or(d), p, kSpeciesWall);
    for (int k = 0; k < 3; ++k) b.x0.push_back(p[k]);
  }
  b.n_wall_particles = static_cast<int>(wall_sites.size());
  b.v0.assign(b.x0.size(), 0.0);
  b.w0.assign(b.x0.size(), 0.0);
  m.omega = 0.0;  // settling first
  b.rotation_omega = t.omega();
  b.effects.push_back("settling");
  if (b.rotation_omega != 0.0) b.effects.push_back("rotation");
  if (scene.bed.has_band()) b.effects.push_back("band");
}

}  // namespace

BuiltScene BuildScene(const Scene& scene, int threads, std::optional<std::size_t> bead_count) {
  BuiltScene b;
  SetModelFromScene(scene, threads, b);
  if (!scene.tumbler)
    BuildExplicit(scene, b);
  else
    BuildTumbler(scene, bead_count, b);
  if (b.v0.empty()) {
    b.v0.assign(b.x0.size(), 0.0);
    b.w0.assign(b.x0.size(), 0.0);
  }
  ValidateModel(b.model);
  return b;
}

double MeasureLevel(const State& state, int n_moving, const TumblerGeometry& shape, double d) {
  const double R = MaxRadius(shape), lim = R / 3.0, cell = 2.0 * d;
  const int nc = std::max(1, static_cast<int>(std::floor(2.0 * lim / cell)));
  std::vector<double> top(static_cast<std::size_t>(nc * nc), -1e300);
  for (int s = 0; s < n_moving; ++s) {
    const double x = state.x[3 * s], y = state.x[3 * s + 1], z = state.x[3 * s + 2];
    if (!std::isfinite(y) || std::abs(x) >= lim || std::abs(z) >= lim) continue;
    const int i = std::min(nc - 1, static_cast<int>((x + lim) / cell));
    const int k = std::min(nc - 1, static_cast<int>((z + lim) / cell));
    double& t = top[static_cast<std::size_t>(i * nc + k)];
    t = std::max(t, y + state.radius[s]);
  }
  std::vector<double> v;
  for (double t : top)
    if (t > -1e299) v.push_back(t);
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

SettleSummary Settle(const Scene& scene, const BuiltScene& built, State& state,
                     const std::function<void(double, double)>& progress) {
  SettleSummary out;
  const Model& m = built.model;
  const double d = scene.bed.diameter;
  const double bead_mass = SphereMass(scene.material.density, d);
  out.threshold = 0.5 * bead_mass * scene.fill.settle_speed * scene.fill.settle_speed;
  const double g = std::max(1e-12, scene.gravity.norm());
  const double t_min = std::sqrt(2.0 * (built.fall_height + d) / g);
  const double t_max = std::max(scene.fill.settle_max_time, t_min);
  const std::int64_t chunk = std::max<std::int64_t>(1, std::llround(0.01 / m.dt));
  const int n_moving = std::max(1, state.n_moving);
  const std::int64_t step0 = state.step;
  const double time0 = state.time;
  while (true) {
    StepN(m, state, chunk);
    const double t = state.time - time0;
    out.kinetic_per_particle = KineticEnergy(m, state) / n_moving;
    if (progress) progress(t, t_max);
    if (t >= t_min && out.kinetic_per_particle < out.threshold) {
      out.converged = true;
      break;
    }
    if (t >= t_max) break;
  }
  out.steps = state.step - step0;
  out.time = state.time - time0;
  const TumblerGeometry& shape = scene.tumbler->geometry;
  out.level = MeasureLevel(state, state.n_moving, shape, d);
  out.predicted_level = FreeSurfaceLevel(Tumbler(shape), scene.tumbler->fill);
  return out;
}

int AssignBand(Model& model, const State& state, double z1, double z2) {
  int count = 0;
  for (int s = 0; s < state.n_moving; ++s) {
    const int id = state.id[s];
    if (model.species[id] != kSpeciesDark) continue;
    const double z = state.x[3 * s + 2];
    if (z1 < z && z < z2) {
      model.species[id] = kSpeciesLight;
      ++count;
    }
  }
  return count;
}

}  // namespace tumbler::sim
