#pragma once
// The experiment file of a tracked video (docs/formats.md): /meta (the camera model, the
// tracer colours, the tumbler keys `tumbler compare` reads) and the detections, sightings,
// passes and residence tables, written in one go (nothing half-written on an error).
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "tumbler/imaging/residence.h"
#include "tumbler/imaging/tracker.h"

namespace tumbler::imaging {

// What the file says about where the measurement came from.
struct TrackSource {
  std::string video;               // the video, as given
  std::string camera_text;         // the camera model the wall mapping used (JSON), or ""
  std::string camera_name;         // its file, or ""
  std::string author;              // /h5md/author; "" = core DefaultAuthor()
  double particle_diameter = 0.0;  // m, the beads' diameter for the tumbler keys; 0 = not given
};

// The cycle the passes used, as key/value strings (table attributes; /meta under "passes.").
std::map<std::string, std::string> CycleKeys(const PassesSummary& passes);

// Writes `file` (H5MD, kind experiment) from a TrackVideo run and its residence times.
void WriteTrackStore(const std::filesystem::path& file, const TrackRunOptions& run, const TrackResult& result,
                     const std::optional<ResidenceFromSightings>& residence, const TrackSource& source);

}  // namespace tumbler::imaging
