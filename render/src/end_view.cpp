// (d) The end view: the bed along the rotation axis as a backlit silhouette (orthographic).
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "internal.h"
#include "tumbler/core/error.h"
#include "tumbler/core/species.h"

namespace tumbler::render {

bool EndViewRenderOptions::IsValid(std::string* why) const {
  if (std::string m = internal::CheckImageAndShell(width, height, inner_radius, thickness); !m.empty()) {
    if (why) *why = m;
    return false;
  }
  if (!(px_per_m >= 0) || !std::isfinite(px_per_m)) {
    if (why) *why = "scale: expected >= 0 px/m (0 = automatic)";
    return false;
  }
  return effects.IsValid(why);
}

calibration::Raster RenderEndView(const Frame& frame, const EndViewRenderOptions& o, EndTruth* truth) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("render end view: " + why);
  if (frame.diameter.size() != frame.particles())
    throw InputError(fmt::format("render end view: frame at step {}: no diameter per particle", frame.step));
  const int W = o.width, H = o.height;
  const double ri = o.inner_radius, ro = ri + o.thickness;
  const double s = o.px_per_m > 0 ? o.px_per_m : 0.46 * std::min(W, H) / ro;
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  std::vector<std::array<double, 3>> disks;  // u, v, radius (px)
  std::vector<std::array<double, 4>> boxes;
  for (std::size_t i = 0; i < frame.particles(); ++i) {
    if (!frame.species.empty() && IsWallSpecies(frame.species[i])) continue;
    const double* p = frame.position.data() + 3 * i;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1])) continue;
    const double u = cx + p[0] * s, v = cy - p[1] * s, rp = 0.5 * frame.diameter[i] * s;
    disks.push_back({u, v, rp});
    boxes.push_back({u - rp - 2, v - rp - 2, u + rp + 2, v + rp + 2});
  }
  internal::TileBins bins;
  bins.Build(W, H, boxes);
  internal::Canvas canvas(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      Bgr c = o.background;
      if (o.draw_shell) {  // a ring between Ri and Ro
        const double rho = std::hypot(x - cx, y - cy) / s;
        const double a = internal::Coverage((rho - ro) * s) * (1.0 - internal::Coverage((rho - ri) * s));
        c = internal::Mix(c, o.shell, a);
      }
      double clear = 1.0;  // light passing all disks (the union of silhouettes)
      for (const int* it = bins.begin(x, y); it != bins.end(x, y); ++it) {
        const auto& d = disks[*it];
        clear *= 1.0 - internal::Coverage(std::hypot(x - d[0], y - d[1]) - d[2]);
        if (clear <= 0.0) break;
      }
      canvas.Set(x, y, internal::Mix(o.bead, c, std::max(clear, 0.0)));
    }
  if (truth) {
    truth->cx = cx;
    truth->cy = cy;
    truth->px_per_m = s;
    truth->beads = static_cast<int>(disks.size());
  }
  return internal::Finish(canvas, o.effects, 0);
}

}  // namespace tumbler::render
