#pragma once
// Simulated gelatin sections (paper Fig. 2): the beads cut by the yz plane
// x = plane_x, light/dark, and the band's edges per depth below the free surface, in the
// `section_band` schema of core/section_band.h, which `tumbler section` writes too.
//
// CutDisks: every bead whose centre lies at distance s < r from the plane leaves a disk of
// radius sqrt(r^2 - s^2) at its (y, z) (a plain vector; the renderer draws the same disks).
//
// CutSection runs the photo pipeline of imaging::SegmentSection on those disks, step for step,
// so the two sides' numbers mean the same:
//  1. The section is rasterised on a square grid of cell `pixel` (default d/5) over the
//     tumbler's section: label 0 outside (further than `rim_margin` inside the wall; sphere:
//     the circle of radius sqrt(R^2 - x^2) minus the margin, as the photo's outline), 1 gelatin,
//     2 dark bead (species 0 and the tracer), 3 light bead (species 1). Rows run top (+y) down.
//  2. Free surface: the first row from the top whose bead coverage (bead cells / inside cells,
//     smoothed over 2 hw + 1 rows, hw = max(1, r_px / 100)) reaches `surface_coverage`; or the
//     given `surface_level`.
//  3. Light and bead maps are Gaussian-smoothed (sigma `smoothing` along z, half that along y;
//     default r / 40 with r the section radius, as imaging's r/40 px); on every sampled row
//     (every `depth_step`, default 1/100 of the depth from the surface to the bottom) the light
//     fraction f = light / bead where bead > 0.2 (else 0); the band's edges are where f crosses
//     half its level, core::FindHalfLevelEdges — the same function imaging uses; rows whose
//     level is below `min_band_level`, or whose band runs into the range's end, give no row;
//     an edge with no dark beads beyond it (smoothed dark density < 0.25 up to the wall) is
//     flagged *_at_wall.
//  4. Metres: z of an edge = z of its fractional cell centre (z = 0 at the equator, +z to the
//     right as in the photo), depth = (row - surface row) x pixel, positive downward.
// Failure tiers: bad options, a frame without diameters when `diameter` = 0, or a plane that
// misses the tumbler throw InputError; no bead cut (ok = false), no free surface or no band
// (empty `band`) are flags with a message. No NaN anywhere.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tumbler/core/geometry.h"
#include "tumbler/core/observations.h"
#include "tumbler/core/store.h"

namespace tumbler::sim {

struct SectionDisk {
  double y = 0.0, z = 0.0;   // centre in the plane, m
  double radius = 0.0;       // sqrt(r^2 - s^2), m
  double s = 0.0;            // x - plane_x of the bead centre, m (|s| < r)
  std::int32_t species = 0;  // 0 dark, 1 light, 2 tracer, -1 wall particle (only if asked)
  std::int64_t index = 0;    // particle index in the frame
  double area() const;       // pi radius^2, m^2
};

// The disks of the beads cut by x = plane_x. Diameters from the frame, else `diameter` (m, > 0;
// InputError if neither). Fixed wall particles (species -1) only if include_wall_particles.
std::vector<SectionDisk> CutDisks(const FrameView& frame, double plane_x, double diameter = 0.0,
                                  bool include_wall_particles = false);

struct SectionCutOptions {
  double plane_x = 0.0;                 // x of the cut plane, m (|plane_x| < the tumbler's radius)
  TumblerGeometry tumbler;              // the tumbler, centred at the origin, axis z (required)
  double diameter = 0.0;                // bead diameter when the frame has none, m (0 = from the frame)
  double pixel = 0.0;                   // raster cell, m; 0 = d / 5
  double rim_margin = 0.0;              // inside = this far inside the wall, m; 0 = r / 150 + 1 cell (as imaging)
  double surface_coverage = 0.4;        // bead coverage of a row that marks the free surface, (0, 1)
  std::optional<double> surface_level;  // y of the free surface, m; absent = found (step 2)
  double smoothing = 0.0;               // light-fraction smoothing sigma along z, m; 0 = r / 40
  double min_band_level = 0.3;          // rows whose smoothed light fraction never reaches this: no band
  double depth_step = 0.0;              // m between sampled rows; 0 = automatic (about 100 rows)
  bool include_wall_particles = false;  // cut fixed wall particles too (drawn dark)
  bool IsValid(std::string* why) const;
};

struct SectionRow {
  double depth = 0.0;              // below the free surface, m (>= 0)
  double y = 0.0;                  // height of the row, m
  double light_fraction = 0.0;     // light / (light + dark) bead area along the whole row (unsmoothed), 1
  bool band = false;               // a band was found on this row (the fields below are set)
  double level = 0.0;              // band level (max smoothed light fraction), 1
  double left = 0.0, right = 0.0;  // band edges, z in m
  bool left_at_wall = false, right_at_wall = false;
};

struct SectionCut {
  bool ok = false;              // at least one bead cut by the plane
  std::string message;          // one line: what was found, or why not
  double plane_x = 0.0;         // m
  double section_radius = 0.0;  // r: half height of the tumbler's section (sphere sqrt(R^2 - x^2)), m
  double pixel = 0.0;           // raster cell used, m
  std::vector<SectionDisk> disks;
  double fraction_light = 0.0, fraction_dark = 0.0, fraction_gelatin = 0.0;  // of the inside area
  bool surface_found = false;
  double surface_y = 0.0;        // m
  std::vector<SectionRow> rows;  // every sampled row from the surface down
  // Table "section_band": the rows with a band, in the columns of core/section_band.h (plane_x,
  // depth, y, left, right [m], level [1], left_at_wall, right_at_wall [1], the photos' schema),
  // plus light_fraction [1]. (The photos' pixel columns have no meaning here.)
  ObservationTable ToTable() const;
  std::string BriefReport() const;
};

// Throws InputError for bad options, missing diameters, or a plane outside the tumbler.
SectionCut CutSection(const FrameView& frame, const SectionCutOptions& options);

// One `section_band` table for several planes (rows concatenated, plane order kept).
ObservationTable MakeSectionCutTable(const std::vector<SectionCut>& cuts);

}  // namespace tumbler::sim
