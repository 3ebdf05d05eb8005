// (b) The top view: a pinhole camera above the tumbler looking down; spheres ray-cast.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "internal.h"
#include "tumbler/core/error.h"
#include "tumbler/core/peak_fit.h"
#include "tumbler/core/species.h"

namespace tumbler::render {

using internal::Canvas;
using internal::Coverage;
using internal::Layer;
using internal::Layers;

bool TopViewRenderOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (std::string m = internal::CheckImageAndShell(width, height, inner_radius, thickness); !m.empty()) return fail(m);
  if (!(camera_height == 0 || camera_height > 1.05 * (inner_radius + thickness)) || !std::isfinite(camera_height))
    return fail("camera height: expected 0 (automatic) or above the tumbler (m)");
  if (!(focal_px >= 0) || !std::isfinite(focal_px)) return fail("focal length: expected >= 0 px (0 = automatic)");
  return effects.IsValid(why);
}

double TopViewRenderOptions::ResolvedCameraHeight() const {
  return camera_height > 0 ? camera_height : 20.0 * (inner_radius + thickness);
}

calibration::Intrinsics TopViewRenderOptions::MakeIntrinsics() const {
  const double ro = inner_radius + thickness, hc = ResolvedCameraHeight();
  const double f = focal_px > 0 ? focal_px : 0.45 * std::min(width, height) * std::sqrt(hc * hc - ro * ro) / ro;
  calibration::Intrinsics k = calibration::Intrinsics::Ideal(width, height, f);
  k.distortion = distortion;
  return k;
}

namespace {
// cam_from_tumbler rows: X_cam = +z, Y_cam = -x, Z_cam = -y.
const Eigen::Matrix3d& TopRotation() {
  static const Eigen::Matrix3d r = (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
  return r;
}
}  // namespace

namespace {

constexpr int kNoBead = -99;  // id map: no bead covers the pixel's centre

// The beads in front of the camera, in order of camera depth, with their projected bounding
// boxes binned into tiles (so each tile lists its beads front to back and a pixel stops once a
// bead covers it fully).
struct DepthOrderedBeads {
  std::vector<double> zcam;  // per particle, camera depth of its centre
  std::vector<int> order;    // the particles in front of the camera, nearest first
  internal::TileBins bins;
};

DepthOrderedBeads OrderBeads(const Frame& frame, const calibration::Intrinsics& k, const Eigen::Matrix3d& R,
                             const Eigen::Vector3d& C, int W, int H) {
  const std::size_t np = frame.particles();
  DepthOrderedBeads b;
  b.zcam.assign(np, 0.0);
  b.order.reserve(np);
  std::vector<std::array<double, 4>> boxes;
  boxes.reserve(np);
  for (std::size_t i = 0; i < np; ++i) {
    const Eigen::Vector3d c(frame.position[3 * i], frame.position[3 * i + 1], frame.position[3 * i + 2]);
    b.zcam[i] = (R * (c - C)).z();
    if (b.zcam[i] > 0.5 * frame.diameter[i]) b.order.push_back(static_cast<int>(i));
  }
  std::sort(b.order.begin(), b.order.end(), [&](int l, int r) { return b.zcam[l] < b.zcam[r]; });
  for (const int i : b.order) {
    const Eigen::Vector3d c(frame.position[3 * i], frame.position[3 * i + 1], frame.position[3 * i + 2]);
    const Eigen::Vector3d pc = R * (c - C);
    const double r = 0.5 * frame.diameter[i];
    const Eigen::Vector2d px = k.Project(pc);
    const double rp = 1.2 * k.fx * r / (pc.z() - r) * (k.HasDistortion() ? 1.3 : 1.0) + 2;
    boxes.push_back({px.x() - rp, px.y() - rp, px.x() + rp, px.y() + rp});
  }
  b.bins.Build(W, H, boxes);
  return b;
}

// The bead whose surface the pixel's centre ray meets first: its species and the z of the hit.
struct FrontBead {
  int species = kNoBead;
  double z = 0;
};

// One pixel: the shell silhouettes, then the beads the ray passes, composited front to back.
Bgr RenderTopPixel(int x, int y, const Frame& frame, const TopViewRenderOptions& o, const calibration::Intrinsics& k,
                   const Eigen::Vector3d& C, const Eigen::Matrix3d& Rt, const DepthOrderedBeads& beads,
                   FrontBead* front) {
  const bool have_species = frame.species.size() == frame.particles();
  const Palette& pal = o.palette;
  const double f = k.fx, ri = o.inner_radius, ro = ri + o.thickness;
  const std::vector<double>& zcam = beads.zcam;
  const std::vector<int>& order = beads.order;
  const internal::TileBins& bins = beads.bins;
  const Eigen::Vector3d d = Rt * k.Ray(Eigen::Vector2d(x, y));
  // The shell silhouettes (spheres about the origin).
  const double tc0 = -C.dot(d);
  const double perp0 = std::sqrt(std::max(0.0, C.squaredNorm() - tc0 * tc0));
  const double mpp0 = tc0 / f;
  const double a_outer = Coverage((perp0 - ro) / mpp0), a_inner = Coverage((perp0 - ri) / mpp0);
  Bgr base = internal::Mix(pal.background, pal.rim, a_outer);
  base = internal::Mix(base, pal.shell, a_inner);
  Layers layers;
  double near = 0;  // rays passing within a radius of a bead surface see the bed's dark inside
  double best_t = 1e300;
  int best_species = kNoBead;
  double best_z = 0;
  double z_full = 1e300;  // far side (camera depth) of the front-most bead covering the pixel fully
  for (const int* it = bins.begin(x, y); it != bins.end(x, y); ++it) {
    const int i = order[*it];
    if (zcam[i] - 0.5 * frame.diameter[i] > z_full) break;
    const Eigen::Vector3d v(frame.position[3 * i] - C.x(), frame.position[3 * i + 1] - C.y(),
                            frame.position[3 * i + 2] - C.z());
    const double r = 0.5 * frame.diameter[i];
    const double tc = v.dot(d);
    if (!(tc > 0)) continue;
    const double perp2 = std::max(0.0, v.squaredNorm() - tc * tc), perp = std::sqrt(perp2);
    near = std::max(near, std::clamp(1.0 - (perp - r) / r, 0.0, 1.0));
    const double alpha = Coverage((perp - r) / (tc / f));
    if (alpha <= 0) continue;
    if (alpha >= 1.0) z_full = std::min(z_full, zcam[i] + r);
    const int sp = have_species ? frame.species[i] : 0;
    Layer l;
    l.depth = tc;
    l.alpha = alpha;
    l.color = pal.ColorOf(sp);
    if (o.effects.shading) l.color = internal::Scale(l.color, internal::SphereShade(std::min(1.0, perp / r)));
    l.label = sp;
    l.centre_inside = perp < r;
    layers.Add(l);
    if (perp < r) {
      const double th = tc - std::sqrt(r * r - perp2);
      if (th < best_t) {
        best_t = th;
        best_species = sp;
        best_z = C.z() + th * d.z();
      }
    }
  }
  layers.Sort();
  if (near > 0) base = internal::Mix(base, pal.gap, near * near * (3 - 2 * near));
  front->species = best_species;
  front->z = best_z;
  return layers.Composite(base, 0, nullptr);
}

// A single Gaussian (constant baseline) fitted to the light fraction num/den of the bins with
// at least min_count pixels; false (and why in *msg) when there is no band to fit.
bool FitTruthBand(const std::vector<double>& num, const std::vector<double>& den, double x0, double dx,
                  double min_count, bool any_light, double* center, double* sigma, std::string* msg) {
  std::vector<double> xs, ys, ws;
  for (std::size_t i = 0; i < den.size(); ++i)
    if (den[i] >= min_count) {
      xs.push_back(x0 + dx * i);
      ys.push_back(num[i] / den[i]);
      ws.push_back(den[i]);
    }
  if (xs.size() < 8 || !any_light) {
    *msg = "no band: too few light bead pixels";
    return false;
  }
  core::PeakFitOptions po;
  po.num_peaks = 1;
  po.baseline = core::Baseline::kConstant;
  try {
    const core::PeakFitResult r = core::FitPeaks(xs, ys, po, ws);
    *msg = r.BriefReport();
    if (!r.converged || r.peaks.empty()) return false;
    *center = r.peaks[0].center;
    *sigma = r.peaks[0].sigma;
    return true;
  } catch (const InputError& e) {
    *msg = e.what();
    return false;
  }
}

// The truth of a top view: the rim, and the band of the visible bead surface fitted per image
// column (px) and per z bin (m).
void FillTopTruth(const Frame& frame, const TopViewRenderOptions& o, const calibration::Intrinsics& k, double hc,
                  const std::vector<int>& id_species, const std::vector<float>& id_z, TopTruth* truth) {
  const int W = o.width, H = o.height;
  const double f = k.fx, ri = o.inner_radius, ro = ri + o.thickness;
  *truth = TopTruth{};
  truth->rim_cx = k.cx;
  truth->rim_cy = k.cy;
  truth->rim_r_px = f * ro / std::sqrt(hc * hc - ro * ro);
  truth->rim_diameter_m = 2 * ro;
  truth->camera_height_m = hc;
  // Light fraction per image column and per z bin of the visible bead surface.
  std::vector<double> col_light(W, 0), col_all(W, 0);
  const double dbin =
      frame.diameter.empty() ? ri / 50 : 0.25 * *std::min_element(frame.diameter.begin(), frame.diameter.end());
  const int nz = static_cast<int>(std::ceil(2 * ro / dbin)) + 1;
  std::vector<double> z_light(nz, 0), z_all(nz, 0);
  std::int64_t light = 0, all = 0;
  double sum_z = 0, sum_x = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t pi = static_cast<std::size_t>(y) * W + x;
      const int sp = id_species[pi];
      if (sp == kNoBead) continue;
      const bool is_light = sp == kSpeciesLight;
      col_all[x] += 1;
      col_light[x] += is_light;
      const int b = std::clamp(static_cast<int>(std::floor((id_z[pi] + ro) / dbin)), 0, nz - 1);
      z_all[b] += 1;
      z_light[b] += is_light;
      all += 1;
      light += is_light;
      if (is_light) {
        sum_z += id_z[pi];
        sum_x += x;
      }
    }
  truth->bead_pixels = all;
  truth->light_fraction = all > 0 ? double(light) / all : 0.0;
  if (light > 0) {
    truth->light_mean_m = sum_z / light;
    truth->light_mean_px = sum_x / light;
  }
  const double max_col = *std::max_element(col_all.begin(), col_all.end());
  const double max_z = *std::max_element(z_all.begin(), z_all.end());
  std::string m1, m2;
  const bool ok_px =
      FitTruthBand(col_light, col_all, 0.0, 1.0, 0.1 * max_col, light > 0, &truth->center_px, &truth->sigma_px, &m1);
  const bool ok_m = FitTruthBand(z_light, z_all, -ro + 0.5 * dbin, dbin, 0.1 * max_z, light > 0, &truth->center_m,
                                 &truth->sigma_m, &m2);
  truth->band_found = ok_px && ok_m;
  truth->message = "px: " + m1 + "; m: " + m2;
}

}  // namespace

calibration::Raster RenderTopView(const Frame& frame, const TopViewRenderOptions& o, TopTruth* truth) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("render top view: " + why);
  const std::size_t np = frame.particles();
  if (frame.diameter.size() != np)
    throw InputError(fmt::format("render top view: frame at step {}: no diameter per particle", frame.step));
  const calibration::Intrinsics k = o.MakeIntrinsics();
  const double hc = o.ResolvedCameraHeight();
  const Eigen::Vector3d C(0, hc, 0);
  const Eigen::Matrix3d& R = TopRotation();
  const int W = o.width, H = o.height;
  const DepthOrderedBeads beads = OrderBeads(frame, k, R, C, W, H);
  Canvas canvas(W, H);
  std::vector<int> id_species(static_cast<std::size_t>(W) * H, kNoBead);  // front bead's species
  std::vector<float> id_z(static_cast<std::size_t>(W) * H, 0.f);
  const Eigen::Matrix3d Rt = R.transpose();
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      FrontBead front;
      canvas.Set(x, y, RenderTopPixel(x, y, frame, o, k, C, Rt, beads, &front));
      const std::size_t pi = static_cast<std::size_t>(y) * W + x;
      id_species[pi] = front.species;
      id_z[pi] = static_cast<float>(front.z);
    }
  if (truth) FillTopTruth(frame, o, k, hc, id_species, id_z, truth);
  return internal::Finish(canvas, o.effects, 0);
}

}  // namespace tumbler::render
