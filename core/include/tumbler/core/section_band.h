#pragma once
// The `section_band` table (core/observations.h): one schema, one writer, for the gelatin
// section photos (imaging/section.h MakeSectionBandTable) and the simulated sections (sim
// section_cut.h MakeSectionCutTable). One row per row of a yz section on which a band was found:
//   plane_x        m    the cut plane x = plane_x
//   depth          m    below the free surface (>= 0)
//   y              m    height of the row above the rotation axis (tumbler frame, gravity -y)
//   left, right    m    the band's edges along z
//   level          1    the band level of the row (the maximum of its smoothed light fraction)
//   left_at_wall        bool (0/1): 1 when the band runs into the wall there (the edge is the bed's end)
//   right_at_wall       bool
// Producers add their own columns after these, never in their place: the photos the pixel
// positions (y_px, left_px, right_px in px), the simulation the row's light fraction
// (light_fraction, 1).
#include <string>
#include <vector>

#include "tumbler/core/observations.h"

namespace tumbler::core {

struct SectionBandRow {
  double plane_x = 0.0;  // m
  double depth = 0.0;    // m
  double y = 0.0;        // m
  double left = 0.0;     // m
  double right = 0.0;    // m
  double level = 0.0;    // 1
  bool left_at_wall = false;
  bool right_at_wall = false;
};

// The table of these rows with the columns above, in that order; attribute "source".
ObservationTable MakeSectionBandTable(const std::vector<SectionBandRow>& rows, const std::string& source);

}  // namespace tumbler::core
