#include "tumbler/core/section_band.h"

#include <cstdint>

namespace tumbler::core {

ObservationTable MakeSectionBandTable(const std::vector<SectionBandRow>& rows, const std::string& source) {
  ObservationTable t;
  t.name = tables::kSectionBand;
  std::vector<double> px, depth, y, left, right, level;
  std::vector<std::int64_t> lw, rw;
  for (const SectionBandRow& r : rows) {
    px.push_back(r.plane_x);
    depth.push_back(r.depth);
    y.push_back(r.y);
    left.push_back(r.left);
    right.push_back(r.right);
    level.push_back(r.level);
    lw.push_back(r.left_at_wall ? 1 : 0);
    rw.push_back(r.right_at_wall ? 1 : 0);
  }
  t.AddReal("plane_x", "m", px);
  t.AddReal("depth", "m", depth);
  t.AddReal("y", "m", y);
  t.AddReal("left", "m", left);
  t.AddReal("right", "m", right);
  t.AddReal("level", "1", level);
  t.AddBool("left_at_wall", lw);
  t.AddBool("right_at_wall", rw);
  t.attributes["source"] = source;
  return t;
}

}  // namespace tumbler::core
