#pragma once
// Engine internals shared by step.cpp, pair_loop.cpp and neighbor_grid.cpp (not installed).
#include "tumbler/sim/model.h"
#include "tumbler/sim/state.h"
#include "tumbler/sim/walls.h"

namespace tumbler::sim::detail {

// Rebuilds the cell grid, the pair and wall lists (carrying the contact histories over), the
// warning checks (nonfinite, outside) and, when `sort` is true, re-sorts the slots by cell.
void RebuildLists(const Model& model, State& state, const WallPrimitive* prims, int n_prims, bool sort);

// The force blocks (neighbor.h) of the current pair list, when it changed since they were cut:
// about kEntriesPerBlock list entries each, so their count depends on the list alone, never on
// the threads. Smaller blocks balance the threads better and cost more scratch rows; measured
// at D = 8 cm (bench/dem_throughput, 48,000 entries): 2 threads balanced within 3 % at 1,024 or
// 2,048, one thread about 3 % slower than with a single block.
inline constexpr int kEntriesPerBlock = 1024;
void BuildForceBlocks(State& state);

// Fixed particles: x = R_z(wall_angle) x_ref, v = omega z^ x x, angular velocity omega z^.
void PlaceFixed(const Model& model, State& state);

inline bool SortDue(const Model& model, const State& state) {
  const int k = model.execution.sort_every;
  return k > 0 && state.rebuilds % k == 0;
}

}  // namespace tumbler::sim::detail
