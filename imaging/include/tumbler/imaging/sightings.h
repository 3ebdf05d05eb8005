#pragma once
// Detections of the tracers and their linking into sightings.
//
// A sighting is one stay of the tracer in the camera's view while it rides the fixed bed at
// the wall: consecutive frames in which it moves with the wall. Detections are linked when the
// next one lies within `max_link_distance` px of the position predicted from the sighting's
// velocity so far; gaps of up to `max_gap` frames (missed detections) are bridged.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tumbler::imaging {

struct Detection {
  std::int64_t frame = 0;
  double x = 0.0, y = 0.0;  // px, sub-pixel, OpenCV convention
  double area = 0.0;        // px^2 of the colour blob
  double amplitude = 0.0;   // spot amplitude in the tracer channel (1 = the tracer colour)
  double axis_ratio = 1.0;  // major/minor axis of the blob
  bool wall_ok = false;     // the wall camera mapped it to the wall
  double z = 0.0;           // m (valid iff wall_ok)
  double phi = 0.0;         // rad (valid iff wall_ok)
  std::int64_t id = 0;      // tracer id (the index of its colour)
};

struct Sighting {
  std::int64_t first_frame = 0;
  std::int64_t last_frame = 0;
  int detections = 0;         // frames with a detection (<= last - first + 1)
  double x = 0.0, y = 0.0;    // mean position, px
  double vx = 0.0, vy = 0.0;  // mean velocity, px/frame (0 for a single detection)
  double t_mid = 0.0;         // middle time (first + last) / 2 / fps, s
  bool wall_ok = false;       // at least one detection mapped to the wall
  double z = 0.0;             // mean z of the mapped detections, m
  double phi = 0.0;           // mean phi, rad
  std::int64_t id = 0;        // tracer id
};

struct LinkOptions {
  double max_link_distance = 12.0;  // px, from the predicted position
  int max_gap = 2;                  // missed frames bridged inside a sighting
  int min_detections = 1;           // shorter sightings are dropped
  bool IsValid(std::string* why) const;
};

// Streaming linker of ONE tracer's detections: feed them frame by frame (non-decreasing
// frames), then Finish(). Its sightings take the id of their detections.
class SightingLinker {
 public:
  explicit SightingLinker(LinkOptions options, double fps);
  void Add(const std::vector<Detection>& frame_detections, std::int64_t frame);
  // Closes the open sightings; returns all sightings sorted by first frame.
  std::vector<Sighting> Finish();
  // Where the open sightings that `frame` can still continue are predicted at `frame` (px);
  // empty when nothing is being tracked.
  std::vector<Eigen::Vector2d> Predictions(std::int64_t frame) const;

 private:
  struct Track {
    std::vector<Detection> dets;
    std::int64_t last_frame() const { return dets.back().frame; }
    Eigen::Vector2d Predict(std::int64_t frame) const;
  };
  void Close(Track& t);
  LinkOptions options_;
  double fps_;
  std::vector<Track> open_;
  std::vector<Sighting> done_;
};

// Links each tracer id's detections on their own; sightings sorted by first frame, then id.
std::vector<Sighting> LinkSightings(const std::vector<Detection>& detections, const LinkOptions& options, double fps);
// Sorts sightings of several tracers by first frame, then id (stable).
void SortSightings(std::vector<Sighting>* sightings);

}  // namespace tumbler::imaging
