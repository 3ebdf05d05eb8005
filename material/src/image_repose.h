#pragma once
// When the experiment's angle of repose was measured on photos (`tumbler repose`, its
// free_surface table's attributes say so), each run is measured the same way: its snapshots
// rendered end on (render/ RenderEndView, the photos' size) and measured by the same code
// (imaging/repose.h). An end-on photo sees the silhouette of the whole bed, steeper by about a
// degree than the simulation observer's plane through the central half (measured on the
// material-fit twin: 27.4 vs 25.9 deg), so comparing one with the other would bias the fit.
#include <filesystem>
#include <vector>

#include "tumbler/imaging/repose.h"

namespace tumbler::material::internal {

struct PhotoRepose {
  bool from_photos = false;
  int width = 320, height = 320;  // px
  imaging::ReposeOptions options;
};

// From the first experiment file with a free_surface table written by `tumbler repose`.
PhotoRepose PhotoReposeOf(const std::vector<std::filesystem::path>& experiment);

// Renders every snapshot of `run` end on, measures it as the photos were, and writes `out`
// (imaging::WriteReposeStore, the run's tumbler keys and snapshot times). InputError when the
// run has no snapshots.
void MeasureRunLikePhotos(const std::filesystem::path& run, const std::filesystem::path& out, const PhotoRepose& how);

}  // namespace tumbler::material::internal
