#include "tumbler/core/section_band.h"

#include <cstdint>

namespace tumbler::core {

ObservationTable MakeSectionBandTable(const std::vector<SectionBandRow>& rows, const std::string& source) {
  ObservationTable t;
  t.name = tables::kSectionBand;
  using R = SectionBandRow;
  t.AddColumn("plane_x", "m", rows, [](const R& r) { return r.plane_x; });
  t.AddColumn("depth", "m", rows, [](const R& r) { return r.depth; });
  t.AddColumn("y", "m", rows, [](const R& r) { return r.y; });
  t.AddColumn("left", "m", rows, [](const R& r) { return r.left; });
  t.AddColumn("right", "m", rows, [](const R& r) { return r.right; });
  t.AddColumn("level", "1", rows, [](const R& r) { return r.level; });
  t.AddColumn("left_at_wall", "", rows, [](const R& r) { return r.left_at_wall; });
  t.AddColumn("right_at_wall", "", rows, [](const R& r) { return r.right_at_wall; });
  t.attributes["source"] = source;
  return t;
}

}  // namespace tumbler::core
