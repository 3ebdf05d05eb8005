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

// The moving rows cut into blocks of about equal list entries: the unit of work of a force
// evaluation (scratch, derived from the pair list at each rebuild; not needed for a checkpoint).
// Block b owns the slots [rows[b], rows[b+1]) (the last block also the fixed slots): their force
// starts at m g (fixed slots: 0), their torque at 0, and both sum the block's own rows in list
// order. A force of
// block b's rows on a slot another block owns goes into one of b's scratch rows (force, then
// torque: 6 doubles), which the owner adds after all blocks ran, in block order (the folds). No
// sum depends on which thread ran a block or on how many threads ran: a run gives the same bits
// on any number of threads.
struct ForceBlocks {
  std::vector<std::int32_t> rows;           // (B + 1) slot boundaries; rows[B] = n_moving
  std::vector<std::int32_t> wall_begin;     // (B + 1) wall-list entries of each block's slots
  std::vector<std::int32_t> scratch_begin;  // (B + 1) scratch rows written by each block
  std::vector<std::int32_t> scratch_row;    // (pair entries) the scratch row of an entry whose
                                            // partner another block owns (0 otherwise)
  // the folds, one per scratch row, sorted by slot, then by scratch row (= block order)
  std::vector<std::int32_t> fold_begin;  // (B + 1) the folds into each block's slots
  std::vector<std::int32_t> fold_slot;   // (scratch rows) the slot a fold adds to
  std::vector<std::int32_t> fold_row;    // (scratch rows) the scratch row it adds
  std::vector<double> scratch;           // (scratch rows x 6), N and N m
  std::int64_t rebuild = -1;             // value of State::rebuilds they were made for
  int count() const { return rows.empty() ? 0 : static_cast<int>(rows.size()) - 1; }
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
