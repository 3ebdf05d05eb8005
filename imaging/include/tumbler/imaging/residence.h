#pragma once
// The tracer's residence times from its sightings (paper appendix A, the experiment side). A
// sighting is the time the tracer is seen at the wall riding with it (sightings.h), so
//     tau    = its duration, (last_frame - first_frame + 1) / fps,
//     tau_fl = the time away from the wall until the next sighting, (first' - last - 1) / fps,
// when the next sighting is the next cycle (n = 1 by the pass count of passes.h). The simulation
// side measures the same (sim residence observer, method "wall": the tracer within 0.75 of its
// diameters of the wall, the renderer's visibility, in solid-body rotation), so the two compare
// like with like.
//
// The camera must see the whole stay at the wall: a sighting counts only when the camera could
// have seen the tracer just before its first and just after its last detection (the wall point
// it would have occupied riding the wall, `margin_frames` frames earlier/later at the rotation
// rate, maps into the image at least `edge_px` from its border). Otherwise its start or end is
// the edge of the view, not of the stay (censored). A camera straight below the tumbler sees the
// middle of the stays only; a camera on the axis beyond a pole sees the whole latitude circle of
// the wall at |z| > ~0.25 R on its side.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/observations.h"
#include "tumbler/imaging/passes.h"
#include "tumbler/imaging/sightings.h"

namespace tumbler::imaging {

struct ResidenceFromSightingsOptions {
  double fps = 0.0;            // frames per second of the video (> 0)
  double omega = 0.0;          // rotation rate about +z, rad/s (sign: phi grows for omega > 0; != 0)
  int margin_frames = 2;       // look this many frames before/after a sighting for the view's edge
  double edge_px = 3.0;        // a wall point closer than this to the image border is not seen
  int min_detections = 3;      // shorter sightings give no residence
  std::int64_t tracer_id = 0;  // the `id` column
  bool IsValid(std::string* why) const;
};

struct ResidenceRow {
  double tau_over_T = 0.0;     // the sighting's duration / T
  double tau_fl_over_T = 0.0;  // the gap to the next sighting / T
  double cycle_over_T = 0.0;   // first frame to next first frame / T
  double z = 0.0;              // m, the sighting's mean z
  double t_begin = 0.0;        // s, its first frame
  std::int64_t id = 0;         // tracer id (ComputePassesOptions::tracer_id)
};

struct ResidenceFromSightings {
  std::vector<ResidenceRow> rows;
  int sightings = 0;   // wall-mapped sightings of >= min_detections
  int complete = 0;    // of which the camera saw both ends
  int next_cycle = 0;  // complete ones followed by a sighting one cycle later whose start it saw
};

// `passes` gives the cycle (PassesSummary::cycle_offset, level, period) that decides n = 1.
// Throws InputError if !options.IsValid.
ResidenceFromSightings ResidenceFromSightingsOf(const std::vector<Sighting>& sightings, const PassesSummary& passes,
                                                const calibration::WallCamera& camera, double diameter,
                                                const ResidenceFromSightingsOptions& options);

// The same for the sightings of several tracers (each Sighting keeps its tracer id): each
// tracer's own sightings, its rows with its id; the counts summed.
ResidenceFromSightings ResidenceOfEachTracer(const std::vector<Sighting>& sightings, const PassesSummary& passes,
                                             const calibration::WallCamera& camera, double diameter,
                                             const ResidenceFromSightingsOptions& options);

// Table `residence` (core/observations.h): tau_over_T, tau_fl_over_T, z [m], t_begin [s],
// cycle_over_T, id; attributes method = "wall (camera)", sightings, complete.
ObservationTable ResidenceTable(const ResidenceFromSightings& r);

}  // namespace tumbler::imaging
