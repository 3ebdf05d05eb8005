#pragma once
// Neighbour bookkeeping of the engine (part of the State; plain data so a State can be copied
// and checkpointed). Slot indices refer to the State's current memory order (state.h).
//
//  - PairList: half Verlet list in compressed rows: for slot i, partners j > i in
//    [start[i], start[i+1]) with |x_i - x_j| < r_i + r_j + skin at the last rebuild, pairs of
//    two fixed particles left out. Beside each entry its tangential spring zeta (3 doubles),
//    present only when the model has friction. zeta is the tangential displacement of i
//    relative to j (force on i is -k_s zeta); it is carried across rebuilds and re-sorts.
//  - WallList: (slot, wall primitive) candidates within reach of a wall (signed distance
//    < r + skin at the last rebuild), ordered by slot, each with its zeta.
// Rebuild rule: when the largest displacement of any particle since the last rebuild exceeds
// skin / 2 (fixed particles included: they turn with the wall).
#include <cstdint>
#include <vector>

namespace tumbler::sim {

struct PairList {
  std::vector<std::int32_t> start;    // (n_slots + 1) row offsets
  std::vector<std::int32_t> partner;  // (n_pairs) slot j > i
  std::vector<double> zeta;           // (n_pairs x 3), m; empty without friction
};

struct WallList {
  std::vector<std::int32_t> slot;       // (n_entries) particle slot, ascending
  std::vector<std::int32_t> primitive;  // (n_entries) index into the engine's wall primitives
  std::vector<double> zeta;             // (n_entries x 3), m; empty without friction
};

// Internal scratch of the cell grid (kept to avoid reallocation; not needed for a checkpoint).
struct CellGrid {
  double origin[3] = {0, 0, 0};  // m, corner of cell (0, 0, 0)
  double cell = 0.0;             // cell edge, m
  int dims[3] = {0, 0, 0};
  std::vector<std::int32_t> cell_start;  // (n_cells + 1)
  std::vector<std::int32_t> cell_of;     // (n_slots) cell index of each slot at the rebuild
  std::vector<std::int32_t> order;       // (n_slots) slots sorted by cell
};

}  // namespace tumbler::sim
