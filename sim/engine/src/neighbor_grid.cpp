// Cell grid, half Verlet pair list, wall candidate list, re-sort by cell and the transfer of
// contact histories across rebuilds (neighbor.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "engine_internal.h"

namespace tumbler::sim::detail {
namespace {

template <class T>
void Permute(std::vector<T>& a, int comps, const std::vector<std::int32_t>& perm, std::vector<T>& scratch) {
  if (a.empty()) return;
  scratch.resize(a.size());
  const int n = static_cast<int>(perm.size());
  for (int s = 0; s < n; ++s)
    for (int c = 0; c < comps; ++c) scratch[comps * s + c] = a[comps * perm[s] + c];
  a.swap(scratch);
}

// Looks zeta of the old pair (oa, ob) up (old slots); copies it into out with the sign of the
// new orientation. Returns false if the old list did not hold the pair.
bool FindOldZeta(const PairList& old, int oa, int ob, double* out) {
  double sign = 1.0;
  if (oa > ob) {
    std::swap(oa, ob);
    sign = -1.0;
  }
  if (oa + 1 >= static_cast<int>(old.start.size())) return false;
  for (int k = old.start[oa]; k < old.start[oa + 1]; ++k) {
    if (old.partner[k] == ob) {
      out[0] = sign * old.zeta[3 * k];
      out[1] = sign * old.zeta[3 * k + 1];
      out[2] = sign * old.zeta[3 * k + 2];
      return true;
    }
    if (old.partner[k] > ob) break;  // rows are ascending
  }
  return false;
}

}  // namespace

void RebuildLists(const Model& model, State& s, const WallPrimitive* prims, int n_prims, bool sort) {
  const int n = s.n;
  const int nm = s.n_moving;
  const bool history = model.HasFriction();
  const double skin = model.skin;

  // ---- finite check and bounding box ---------------------------------------------------
  std::vector<std::uint8_t> ok(n, 1);
  double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::max()};
  double hi[3] = {-lo[0], -lo[1], -lo[2]};
  double rmax = 0.0;
  for (int i = 0; i < n; ++i) {
    bool finite = true;
    for (int c = 0; c < 3; ++c)
      finite =
          finite && std::isfinite(s.x[3 * i + c]) && std::isfinite(s.v[3 * i + c]) && std::isfinite(s.omega[3 * i + c]);
    if (!finite) {
      ok[i] = 0;
      ++s.warnings.nonfinite;
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], s.x[3 * i + c]);
      hi[c] = std::max(hi[c], s.x[3 * i + c]);
    }
    rmax = std::max(rmax, s.radius[i]);
  }
  CellGrid& g = s.grid;
  double cell = 2.0 * rmax + skin;
  if (!(cell > 0.0)) cell = 1.0;
  long long cells = 1;
  for (;;) {
    cells = 1;
    for (int c = 0; c < 3; ++c) {
      const double extent = hi[c] >= lo[c] ? hi[c] - lo[c] : 0.0;
      g.dims[c] = static_cast<int>(std::min(extent / cell, 1e6)) + 1;
      cells *= g.dims[c];
    }
    if (cells <= 8LL * n + 1000) break;
    cell *= 1.26;  // a particle far away: coarser cells rather than a huge grid
  }
  g.cell = cell;
  for (int c = 0; c < 3; ++c) g.origin[c] = hi[c] >= lo[c] ? lo[c] : 0.0;
  const double inv_cell = 1.0 / cell;
  auto cell_index = [&](int i) {
    int ci[3];
    for (int c = 0; c < 3; ++c) {
      ci[c] = static_cast<int>((s.x[3 * i + c] - g.origin[c]) * inv_cell);
      ci[c] = std::clamp(ci[c], 0, g.dims[c] - 1);
    }
    return (ci[2] * g.dims[1] + ci[1]) * g.dims[0] + ci[0];
  };
  g.cell_of.resize(n);
  for (int i = 0; i < n; ++i) g.cell_of[i] = ok[i] ? cell_index(i) : -1;

  // ---- re-sort: moving block and fixed block each by cell (stable) -------------------------
  std::vector<std::int32_t> perm(n);  // perm[new slot] = old slot
  for (int i = 0; i < n; ++i) perm[i] = i;
  if (sort && n > 1) {
    // Morton (Z-order) key of each slot's cell: neighbours in all three directions stay close
    // in memory. Nonfinite particles sort last.
    std::vector<std::uint64_t> key(n);
    auto spread = [](std::uint64_t v) {
      v &= 0x1fffff;
      v = (v | v << 32) & 0x1f00000000ffffULL;
      v = (v | v << 16) & 0x1f0000ff0000ffULL;
      v = (v | v << 8) & 0x100f00f00f00f00fULL;
      v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
      v = (v | v << 2) & 0x1249249249249249ULL;
      return v;
    };
    for (int i = 0; i < n; ++i) {
      const int c = g.cell_of[i];
      if (c < 0) {
        key[i] = ~0ULL;
        continue;
      }
      const int cx = c % g.dims[0], cy = (c / g.dims[0]) % g.dims[1], cz = c / (g.dims[0] * g.dims[1]);
      key[i] = spread(cx) | spread(cy) << 1 | spread(cz) << 2;
    }
    auto by_cell = [&](int a, int b) { return key[a] < key[b]; };
    std::stable_sort(perm.begin(), perm.begin() + nm, by_cell);
    std::stable_sort(perm.begin() + nm, perm.end(), by_cell);
    bool identity = true;
    for (int i = 0; i < n && identity; ++i) identity = perm[i] == i;
    if (!identity) {
      std::vector<double> sd;
      std::vector<std::int32_t> si;
      std::vector<std::uint8_t> su;
      Permute(s.x, 3, perm, sd);
      Permute(s.v, 3, perm, sd);
      Permute(s.omega, 3, perm, sd);
      Permute(s.force, 3, perm, sd);
      Permute(s.torque, 3, perm, sd);
      Permute(s.radius, 1, perm, sd);
      Permute(s.inv_mass, 1, perm, sd);
      Permute(s.inv_inertia, 1, perm, sd);
      Permute(s.x_ref, 3, perm, sd);
      Permute(s.id, 1, perm, si);
      Permute(g.cell_of, 1, perm, si);
      Permute(ok, 1, perm, su);
      for (int i = 0; i < n; ++i) s.slot_of[s.id[i]] = i;
    }
  }

  // ---- cell lists ---------------------------------------------------------------------
  const int n_cells = static_cast<int>(cells);
  g.cell_start.assign(n_cells + 1, 0);
  for (int i = 0; i < n; ++i)
    if (g.cell_of[i] >= 0) ++g.cell_start[g.cell_of[i] + 1];
  for (int c = 0; c < n_cells; ++c) g.cell_start[c + 1] += g.cell_start[c];
  g.order.resize(g.cell_start[n_cells]);
  {
    std::vector<std::int32_t> fill(g.cell_start.begin(), g.cell_start.end() - 1);
    for (int i = 0; i < n; ++i)
      if (g.cell_of[i] >= 0) g.order[fill[g.cell_of[i]]++] = i;
  }

  // ---- half pair list (rows of moving slots; j > i) ----------------------------------------
  PairList old = std::move(s.pairs);
  PairList& pl = s.pairs;
  pl.start.assign(n + 1, 0);
  pl.partner.clear();
  pl.partner.reserve(old.partner.size() + old.partner.size() / 4 + 16);
  const int dx = g.dims[0], dy = g.dims[1], dz = g.dims[2];
  for (int i = 0; i < n; ++i) {
    pl.start[i] = static_cast<std::int32_t>(pl.partner.size());
    if (i >= nm || !ok[i]) continue;
    const double xi = s.x[3 * i], yi = s.x[3 * i + 1], zi = s.x[3 * i + 2];
    const double ri = s.radius[i];
    const int c = g.cell_of[i];
    const int cx = c % dx, cy = (c / dx) % dy, cz = c / (dx * dy);
    const std::size_t row0 = pl.partner.size();
    for (int z = std::max(cz - 1, 0); z <= std::min(cz + 1, dz - 1); ++z)
      for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, dy - 1); ++y)
        for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, dx - 1); ++x) {
          const int cc = (z * dy + y) * dx + x;
          for (int k = g.cell_start[cc]; k < g.cell_start[cc + 1]; ++k) {
            const int j = g.order[k];
            if (j <= i) continue;
            const double ddx = xi - s.x[3 * j], ddy = yi - s.x[3 * j + 1], ddz = zi - s.x[3 * j + 2];
            const double cut = ri + s.radius[j] + skin;
            if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) pl.partner.push_back(j);
          }
        }
    std::sort(pl.partner.begin() + row0, pl.partner.end());
  }
  pl.start[n] = static_cast<std::int32_t>(pl.partner.size());

  // ---- carry the tangential springs over ------------------------------------------------
  pl.zeta.clear();
  if (history) {
    pl.zeta.assign(3 * pl.partner.size(), 0.0);
    if (!old.zeta.empty()) {
      for (int i = 0; i < nm; ++i)
        for (int k = pl.start[i]; k < pl.start[i + 1]; ++k)
          FindOldZeta(old, perm[i], perm[pl.partner[k]], &pl.zeta[3 * k]);
    }
  }

  // ---- wall candidates --------------------------------------------------------------------
  WallList oldw = std::move(s.wall_contacts);
  WallList& wl = s.wall_contacts;
  wl.slot.clear();
  wl.primitive.clear();
  wl.zeta.clear();
  std::vector<std::int32_t> old_first;
  if (history && !oldw.zeta.empty()) {
    old_first.assign(n + 1, 0);
    for (int slot : oldw.slot) ++old_first[slot + 1];
    for (int i = 0; i < n; ++i) old_first[i + 1] += old_first[i];
  }
  for (int i = 0; i < nm; ++i) {
    if (!ok[i]) continue;
    const double* xi = &s.x[3 * i];
    const double ri = s.radius[i];
    bool outside = false;
    for (int p = 0; p < n_prims; ++p) {
      double nn[3];
      const double gap = WallGap(prims[p], xi, nn);
      if (prims[p].wall == model.container && gap < -ri) outside = true;
      if (gap < ri + skin) {
        wl.slot.push_back(i);
        wl.primitive.push_back(p);
        if (history) {
          double z[3] = {0.0, 0.0, 0.0};
          if (!old_first.empty()) {
            const int oi = perm[i];
            for (int k = old_first[oi]; k < old_first[oi + 1]; ++k)
              if (oldw.primitive[k] == p) {
                z[0] = oldw.zeta[3 * k];
                z[1] = oldw.zeta[3 * k + 1];
                z[2] = oldw.zeta[3 * k + 2];
                break;
              }
          }
          wl.zeta.insert(wl.zeta.end(), z, z + 3);
        }
      }
    }
    if (outside) ++s.warnings.outside;
  }

  s.x_at_build = s.x;
  ++s.rebuilds;
}

}  // namespace tumbler::sim::detail
