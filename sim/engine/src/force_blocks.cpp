// The force blocks of neighbor.h: cut after every list rebuild (serial, one pass over the list).
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "engine_internal.h"

namespace tumbler::sim::detail {

void BuildForceBlocks(State& s) {
  ForceBlocks& fb = s.blocks;
  if (fb.rebuild == s.rebuilds && fb.count() > 0) return;
  const int n = s.n, nm = s.n_moving;
  const std::int32_t* start = s.pairs.start.data();
  const std::int32_t* partner = s.pairs.partner.data();
  const int entries = start[nm];
  const int blocks = std::clamp(entries / kEntriesPerBlock, 1, std::max(nm, 1));

  fb.rows.assign(blocks + 1, 0);
  for (int b = 1; b < blocks; ++b) {
    const int target = static_cast<int>(static_cast<long long>(entries) * b / blocks);
    fb.rows[b] = static_cast<int>(std::lower_bound(start, start + nm, target) - start);
  }
  fb.rows[blocks] = nm;

  const std::vector<std::int32_t>& wslot = s.wall_contacts.slot;
  fb.wall_begin.resize(blocks + 1);
  for (int b = 0; b <= blocks; ++b)
    fb.wall_begin[b] = static_cast<int>(std::lower_bound(wslot.begin(), wslot.end(), fb.rows[b]) - wslot.begin());

  // scratch rows: one per (block, foreign partner), in block order, then partner order of first use
  fb.scratch_row.assign(entries, 0);
  fb.scratch_begin.assign(blocks + 1, 0);
  std::vector<std::pair<std::int32_t, std::int32_t>> folds;  // (slot, scratch row)
  std::vector<std::int32_t> row_of(n, -1);
  for (int b = 0; b < blocks; ++b) {
    const int own_end = b + 1 == blocks ? n : fb.rows[b + 1];
    fb.scratch_begin[b] = static_cast<int>(folds.size());
    for (int k = start[fb.rows[b]]; k < start[fb.rows[b + 1]]; ++k) {
      const int j = partner[k];
      if (j < own_end) continue;
      if (row_of[j] < 0) {
        row_of[j] = static_cast<int>(folds.size());
        folds.emplace_back(j, row_of[j]);
      }
      fb.scratch_row[k] = row_of[j];
    }
    for (std::size_t g = fb.scratch_begin[b]; g < folds.size(); ++g) row_of[folds[g].first] = -1;
  }
  fb.scratch_begin[blocks] = static_cast<int>(folds.size());

  // folds by owner block; within a slot, in scratch-row (= block) order
  std::sort(folds.begin(), folds.end());
  const int g_count = static_cast<int>(folds.size());
  fb.fold_slot.resize(g_count);
  fb.fold_row.resize(g_count);
  fb.fold_begin.assign(blocks + 1, g_count);
  int b = 0;
  for (int g = 0; g < g_count; ++g) {
    const int j = folds[g].first;
    const int owner = j >= nm
                          ? blocks - 1
                          : static_cast<int>(std::upper_bound(fb.rows.begin(), fb.rows.end(), j) - fb.rows.begin()) - 1;
    for (; b <= owner; ++b) fb.fold_begin[b] = g;
    fb.fold_slot[g] = j;
    fb.fold_row[g] = folds[g].second;
  }
  fb.scratch.assign(6 * static_cast<std::size_t>(g_count), 0.0);
  fb.rebuild = s.rebuilds;
}

}  // namespace tumbler::sim::detail
