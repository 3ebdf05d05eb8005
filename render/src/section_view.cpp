// (c) The section: the plane x = x0 photographed straight on (orthographic), with its label mask.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "internal.h"
#include "tumbler/core/error.h"
#include "tumbler/core/species.h"
#include "tumbler/sim/section_cut.h"

namespace tumbler::render {

using internal::Canvas;
using internal::Coverage;
using internal::Layer;
using internal::Layers;

bool SectionRenderOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (std::string m = internal::CheckImageAndShell(width, height, inner_radius, thickness); !m.empty()) return fail(m);
  if (!(std::abs(plane_x) < 0.98 * inner_radius))
    return fail(fmt::format("plane x: expected |x| < 0.98 x the inner radius {} m, got {} m", inner_radius, plane_x));
  if (!(px_per_m >= 0) || !std::isfinite(px_per_m)) return fail("scale: expected >= 0 px/m (0 = automatic)");
  return effects.IsValid(why);
}

SectionRender RenderSection(const Frame& frame, const SectionRenderOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("render section: " + why);
  if (frame.diameter.size() != frame.particles())
    throw InputError(fmt::format("render section: frame at step {}: no diameter per particle", frame.step));
  const int W = o.width, H = o.height;
  const double ri = o.inner_radius, ro = ri + (o.draw_shell ? o.thickness : 0.0);
  const double ric = std::sqrt(ri * ri - o.plane_x * o.plane_x);
  const double roc = std::sqrt(ro * ro - o.plane_x * o.plane_x);
  const double s = o.px_per_m > 0 ? o.px_per_m : 0.46 * std::min(W, H) / roc;
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  const std::vector<sim::SectionDisk> disks =
      sim::CutDisks(frame.view(), o.plane_x, 0.0, /*include_wall_particles=*/true);
  std::vector<std::array<double, 4>> boxes;
  boxes.reserve(disks.size());
  for (const sim::SectionDisk& d : disks) {
    const double u = cx + d.z * s, v = cy - d.y * s, rp = d.radius * s + 2;
    boxes.push_back({u - rp, v - rp, u + rp, v + rp});
  }
  internal::TileBins bins;
  bins.Build(W, H, boxes);

  SectionRender out;
  out.labels.width = W;
  out.labels.height = H;
  out.labels.channels = 1;
  out.labels.data.assign(static_cast<std::size_t>(W) * H, 0);
  const Palette& pal = o.palette;
  Canvas canvas(W, H);
  std::int64_t n_light = 0, n_dark = 0, n_gel = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double pz = (x - cx) / s, py = -(y - cy) / s;
      const double rho = std::hypot(pz, py);
      const double a_outer = Coverage((rho - roc) * s), a_inner = Coverage((rho - ric) * s);
      Bgr base = internal::Mix(pal.background, pal.shell, a_outer);
      base = internal::Mix(base, pal.gelatin, a_inner);
      const bool inside = rho < ric;
      Layers layers;
      for (const int* it = bins.begin(x, y); it != bins.end(x, y); ++it) {
        const sim::SectionDisk& d = disks[*it];
        const double dist = std::hypot(pz - d.z, py - d.y);
        const double alpha = Coverage((dist - d.radius) * s) * a_inner;
        if (alpha <= 0) continue;
        Layer l;
        l.depth = -d.radius;  // the larger cut in front where two overlap
        l.alpha = alpha;
        const int sp =
            d.species == kSpeciesLight
                ? kSpeciesLight
                : (IsWallSpecies(d.species) ? kSpeciesWall : kSpeciesDark);  // tracer drawn and labelled dark
        l.color = pal.ColorOf(sp);
        if (o.effects.shading)
          l.color =
              internal::Scale(l.color, 0.8 + 0.2 * std::sqrt(std::max(0.0, 1 - (dist / d.radius) * (dist / d.radius))));
        l.label = sp == 1 ? 3 : 2;
        l.centre_inside = dist < d.radius;
        layers.Add(l);
      }
      layers.Sort();
      int label = 0;
      canvas.Set(x, y, layers.Composite(base, 1, &label));
      if (!inside) label = 0;
      out.labels.data[static_cast<std::size_t>(y) * W + x] = static_cast<std::uint8_t>(label);
      n_light += label == 3;
      n_dark += label == 2;
      n_gel += label == 1;
    }
  SectionTruth& t = out.truth;
  t.cx = cx;
  t.cy = cy;
  t.r_inner_px = ric * s;
  t.r_outer_px = roc * s;
  t.px_per_m = s;
  for (const sim::SectionDisk& d : disks) (d.species == kSpeciesLight ? t.disks_light : t.disks_dark) += 1;
  const double tot = static_cast<double>(n_light + n_dark + n_gel);
  if (tot > 0) {
    t.fraction_light = n_light / tot;
    t.fraction_dark = n_dark / tot;
    t.fraction_gelatin = n_gel / tot;
  }
  out.image = internal::Finish(canvas, o.effects, 0);
  return out;
}

}  // namespace tumbler::render
