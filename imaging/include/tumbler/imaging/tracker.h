#pragma once
// The tracer tracker (paper Sec. IV B): frames of the wall camera -> sub-pixel detections of
// the one tracer bead (identical to the others but for its colour) -> sightings -> wall (z, phi)
// -> passes.
//
// Colour model: colours are compared in CIE Lab after normalising lightness (each pixel's RGB
// is scaled so its largest channel is 255 before the Lab conversion), so a tracer in a dark
// corner of an unevenly lit frame has the same (a*, b*) as one in the bright centre; the
// distance is the chroma distance sqrt(da*^2 + db*^2). A 32^3 look-up table over quantised RGB
// makes this one table read per pixel.
// Detection: the frame is block-averaged (grid_step x grid_step blocks: a box filter that also
// lifts the SNR; row sums with SIMD, no per-frame allocation), blocks within the colour threshold form candidates; each candidate is
// re-examined at full resolution in its neighbourhood (colour mask on a lightly smoothed copy),
// and rejected by size (area vs min/max radius), shape (axis ratio of the second moments) and
// colour. Localisation runs on the tracer channel: the projection of the pixel's colour on the
// tracer's chroma direction (grey -> 0, the tracer colour -> 1; linear in the mixing fraction,
// so an anti-aliased or blurred edge keeps its sub-pixel information).
// Without a given colour the tracer is found as the odd-coloured bead: over the first
// `auto_color_frames` frames, blocks whose chroma lies far from the frame's median chroma are
// collected, and the most populated hue among them is the tracer's colour (no outliers: no
// tracer, an empty result, not an error). Those frames are kept (a constant number) and then
// tracked like the rest.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tumbler/calibration/wall_camera.h"
#include "tumbler/imaging/localize.h"
#include "tumbler/imaging/passes.h"
#include "tumbler/imaging/sightings.h"
#include "tumbler/imaging/video_source.h"

namespace tumbler::imaging {

struct TrackerOptions {
  std::optional<std::array<double, 3>> tracer_rgb;  // R, G, B in 0..255; empty = find it
  int auto_color_frames = 30;       // frames examined to find the odd-coloured bead
  double auto_min_chroma = 18.0;    // Lab chroma distance from the median that counts as odd
  double color_threshold = 0.0;     // Lab chroma distance to the tracer for a tracer pixel;
                                    // 0 = half the tracer's chroma distance from grey
  double min_value = 25.0;          // pixels darker than this (max channel, 0..255) have no colour
  double min_radius = 2.0;          // px, smallest tracer blob (area >= pi r^2 / 2)
  double max_radius = 30.0;         // px, largest tracer blob (area <= 2 pi r^2)
  double max_axis_ratio = 3.0;      // blob elongation limit (motion blur elongates)
  int grid_step = 0;                // px, block size of the coarse scan; 0 = from min_radius
  int full_scan_every = 4;          // frames; while a sighting is open (TrackVideo), only the
                                    // windows around its predicted positions are searched and
                                    // the whole frame every this many frames (1 = every frame);
                                    // with nothing tracked, every frame is searched whole
  LocalizeOptions localize;         // method and window (half_window 0 = from the blob size)
  LinkOptions link;
  bool IsValid(std::string* why) const;
};

// Counters of one run (numerical trouble and what was rejected; never thrown).
struct TrackCounters {
  std::int64_t frames = 0;              // frames processed
  std::int64_t decode_failures = 0;     // frames that failed to decode (skipped)
  std::int64_t candidates = 0;          // colour blobs examined
  std::int64_t rejected_size = 0;
  std::int64_t rejected_shape = 0;
  std::int64_t rejected_fit = 0;        // localisation failed
  std::int64_t detections = 0;
  std::int64_t multi_detection_frames = 0;  // frames with more than one tracer-coloured blob
  std::int64_t off_wall = 0;            // detections the wall camera could not map
};

// Frame-by-frame tracker (streaming). Construct with a known colour, or call FindTracerColor
// first. Not thread-safe; one per video.
class Tracker {
 public:
  explicit Tracker(const TrackerOptions& options);  // throws InputError if !options.IsValid
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  // Sets the tracer colour (R, G, B 0..255). Throws InputError if the colour is too close to
  // grey to be told apart (chroma < 10 Lab units).
  void SetTracerColor(const std::array<double, 3>& rgb);
  bool has_color() const;
  std::array<double, 3> tracer_color() const;  // R, G, B
  // The tracer channel is c = w . (B, G, R) + offset... (grey -> 0, tracer -> 1): w in BGR order.
  std::array<double, 3> channel_weights_bgr() const;
  double threshold() const;  // the colour threshold in use (Lab units)

  // Detections in one frame (frame numbers are copied into them). No wall mapping here.
  std::vector<Detection> Detect(std::int64_t frame, const BgrView& image);
  // The same, searching only the squares of half size `radius` px around `points` (px): the
  // positions predicted for the open sightings. Blobs reaching out of a square are examined
  // whole (the full-resolution window around a candidate is not clipped to the square).
  std::vector<Detection> DetectNear(std::int64_t frame, const BgrView& image,
                                    const std::vector<Eigen::Vector2d>& points, double radius);
  const TrackCounters& counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Finds the odd-coloured bead's colour over a few frames (see the file comment); empty if none.
std::optional<std::array<double, 3>> FindTracerColor(const std::vector<BgrView>& frames,
                                                     const TrackerOptions& options);

struct TrackResult {
  double fps = 0.0;
  std::int64_t frames = 0;
  std::int64_t decode_failures = 0;
  std::vector<std::string> warnings;
  bool tracer_found = false;                 // a colour was given or found
  std::array<double, 3> tracer_rgb{0, 0, 0};
  bool tracer_color_auto = false;
  std::vector<Detection> detections;
  std::vector<Sighting> sightings;
  bool has_passes = false;                   // wall camera + rpm + fill were given
  PassesSummary passes;
  TrackCounters counters;
  double seconds = 0.0;                      // wall time of the run
};

struct TrackRunOptions {
  TrackerOptions tracker;
  std::optional<calibration::WallCamera> wall_camera;  // maps detections to (z, phi)
  std::optional<PassOptions> passes;                    // needs the wall camera
  // Called every `progress_every` frames with (frames done, frame count hint or -1).
  std::function<void(std::int64_t, std::int64_t)> progress;
  std::int64_t progress_every = 300;
};

// The whole pipeline over a source. Throws InputError on bad options.
TrackResult TrackVideo(VideoSource& source, const TrackRunOptions& options);

}  // namespace tumbler::imaging
