#pragma once
// The tracer tracker (paper Sec. IV B): frames of the wall camera -> sub-pixel detections of up
// to kMaxTracers tracer beads (identical to the others but for their colours, one colour each)
// -> sightings per tracer -> wall (z, phi) -> passes per tracer. A tracer's id is the index of
// its colour (the order of --tracer-color, or of the colours found).
//
// Colour model: colours are compared in CIE Lab after normalising lightness (each pixel's RGB
// is scaled so its largest channel is 255 before the Lab conversion), so a tracer in a dark
// corner of an unevenly lit frame has the same (a*, b*) as one in the bright centre; the
// distance is the chroma distance sqrt(da*^2 + db*^2). A 64^3 look-up table over quantised RGB
// gives each pixel the tracer whose colour lies nearest, if within that tracer's threshold
// (half its chroma distance from grey, and under half the distance to the nearest other tracer
// colour, so the tracers' regions never overlap).
// Detection: a whole frame is first read at reduced resolution (the centre pixel of every
// grid_step x grid_step block; point_scan = false: block means, a box filter that also lifts the
// SNR), the windows around open sightings as block means (row sums with SIMD, no per-frame
// allocation); blocks within a colour threshold form candidates; each candidate is re-examined at full resolution in
// its neighbourhood (colour labels on a lightly smoothed copy, one mask per tracer colour present), and rejected by
// size (area vs min/max radius), shape (axis ratio of the second moments) and colour. Localisation runs on the tracer's
// channel: the projection of the pixel's colour on the tracer's chroma direction (grey -> 0, the tracer colour -> 1;
// linear in the mixing fraction, so an anti-aliased or blurred edge keeps its sub-pixel information); pixels near
// another tracer's colour are set to 0 first, so a neighbouring tracer does not pull the estimate; for the disk method
// (the default) so are the pixels more than 2 px outside the tracer's colour blob. Without given colours the tracers
// are found as the odd-coloured beads (ColorFinder): over `auto_color_frames` frames spread over the video, blocks
// whose chroma lies far from the frame's median chroma are collected, and every well-populated hue among them (a peak
// of their hue histogram, bounded by the valleys beside it, so neighbouring hues stay apart) that a bead's worth of
// blocks shows in one frame is a tracer colour (none: no tracer, an empty result with a warning, not an error) unless
// it forms many separate bead-sized blobs in a typical frame (a band or layer of beads of that colour: left out, with
// a warning).
// TrackVideo makes this a first pass over those frames and then rewinds the source.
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

using Rgb = std::array<double, 3>;     // R, G, B in 0..255
inline constexpr int kMaxTracers = 8;  // tracer colours one tracker follows
// Separate blobs one found colour may form in a typical frame (two tracers of neighbouring hues
// that the finder merges into one colour: 2; a smear or a split highlight: 3).
inline constexpr int kMaxBlobsPerTracerColor = 3;

struct TrackerOptions {
  std::vector<Rgb> tracer_colors;      // one per tracer (id = index); empty = find them
  int max_tracers = kMaxTracers;       // colours found at most (auto mode), 1..kMaxTracers
  int auto_color_frames = 300;         // frames examined to find the tracer colours
  double auto_min_chroma = 18.0;       // Lab chroma distance from the median that counts as odd
  double color_threshold = 0.0;        // Lab chroma distance to a tracer colour for its pixels;
                                       // 0 = min(half its chroma, 0.45 x the distance to the
                                       // nearest other tracer colour)
  double min_color_separation = 12.0;  // Lab chroma units: tracer colours closer than this, or
                                       // than 8 x the video's chroma noise, are an error
  double min_value = 25.0;             // pixels darker than this (max channel, 0..255) have no colour
  double min_radius = 2.0;             // px, smallest tracer blob (area >= pi r^2 / 2)
  double max_radius = 30.0;            // px, largest tracer blob (area <= 2 pi r^2)
  double max_axis_ratio = 3.0;         // blob elongation limit (motion blur elongates)
  int grid_step = 0;                   // px, block size of the coarse scan; 0 = from min_radius
  int full_scan_every = 0;             // frames; while every tracer has an open sighting
                                       // (TrackVideo) only the windows around their predicted
                                       // positions are searched; > 0: the whole frame too every
                                       // this many frames; with a tracer not in view, every frame
                                       // is searched whole (block means first, full resolution
                                       // only around candidates)
  bool point_scan = true;              // a whole frame's coarse scan reads one pixel per block
                                       // (its centre) instead of the block mean: ~3x cheaper,
                                       // noisier; false = block means everywhere
  LocalizeOptions localize;            // method and window (half_window 0 = from the blob size)
  LinkOptions link;
  bool IsValid(std::string* why) const;
};

// Counters of one run (numerical trouble and what was rejected; never thrown).
struct TrackCounters {
  std::int64_t frames = 0;           // frames processed
  std::int64_t decode_failures = 0;  // frames that failed to decode (skipped)
  std::int64_t candidates = 0;       // colour blobs examined
  std::int64_t rejected_size = 0;
  std::int64_t rejected_shape = 0;
  std::int64_t rejected_fit = 0;  // localisation failed
  std::int64_t fragments = 0;     // second detections of one bead (DropFragments), dropped
  std::int64_t detections = 0;
  std::int64_t multi_detection_frames = 0;  // frames with more than one tracer-coloured blob
  std::int64_t off_wall = 0;                // detections the wall camera could not map
};

// Frame-by-frame tracker (streaming). Construct with known colours, or set them later (e.g.
// from a ColorFinder). Not thread-safe; one per video.
class Tracker {
 public:
  explicit Tracker(const TrackerOptions& options);  // throws InputError if !options.IsValid
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  // Sets the tracer colours (R, G, B 0..255; id = index). Throws InputError naming the colour
  // if one is too close to grey to be told apart (chroma < 10 Lab units), and naming both if
  // two are closer than max(min_color_separation, 8 x chroma_noise) (chroma_noise: the video's
  // colour noise per Lab axis, EstimateChromaNoise; 0 = unknown).
  void SetTracerColors(const std::vector<Rgb>& colors, double chroma_noise = 0.0);
  bool has_color() const;  // at least one tracer colour
  int tracers() const;     // number of tracer colours
  Rgb tracer_color(int id) const;
  // Tracer id's channel is c = w . (B, G, R) (grey -> 0, the tracer colour -> 1): w in BGR order.
  std::array<double, 3> channel_weights_bgr(int id = 0) const;
  double threshold(int id = 0) const;  // its colour threshold in use (Lab units)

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

// Lab chroma distance of two colours after normalising their lightness (see the file comment).
double ColorDistance(const Rgb& a, const Rgb& b);

// The colour noise of a frame per Lab axis (Lab units): 1.4826 x the median absolute difference
// of the normalised (a*, b*) of horizontally adjacent, well-lit pixels (max channel >= 100) of a
// lightly smoothed copy, over sqrt(2). Edges barely move the median.
double EstimateChromaNoise(const BgrView& image);

// Finds the odd-coloured beads' colours over a few frames (see the file comment), streaming.
class ColorFinder {
 public:
  explicit ColorFinder(const TrackerOptions& options);
  ~ColorFinder();
  void Add(const BgrView& frame);
  // The colours found (R, G, B), most populated first, at most options.max_tracers, none two
  // closer than options.min_color_separation (the weaker of such a pair is dropped). A colour
  // that forms more than kMaxBlobsPerTracerColor separate bead-sized blobs in a typical frame
  // (the median over the frames it shows in) is a band or layer of beads, not a tracer: it is
  // left out, with one line in `rejected` naming it.
  std::vector<Rgb> Colors(std::vector<std::string>* rejected = nullptr) const;
  int frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::vector<Rgb> FindTracerColors(const std::vector<BgrView>& frames, const TrackerOptions& options);
// Over a video: options.auto_color_frames frames in all, in kColorSampleRuns runs of consecutive
// frames spread evenly over it (each run one Seek), or the first frames when the video is no
// longer than that or its length is unknown. The source is left where the last frame was read
// (Rewind it to track). `examined`: the number of frames looked at.
inline constexpr int kColorSampleRuns = 10;
std::vector<Rgb> FindTracerColors(VideoSource& source, const TrackerOptions& options,
                                  std::vector<std::string>* rejected = nullptr, int* examined = nullptr);

struct TracerSummary {
  std::int64_t id = 0;
  Rgb rgb{0, 0, 0};
  std::int64_t detections = 0;
  std::int64_t sightings = 0;
  std::int64_t passes = 0;
};

struct TrackResult {
  double fps = 0.0;
  std::int64_t frames = 0;
  std::int64_t decode_failures = 0;
  std::vector<std::string> warnings;   // undecodable frames, tracers never seen, no colour found
  bool tracer_found = false;           // a colour was given or found
  bool tracer_color_auto = false;      // the colours were found (not given)
  std::vector<TracerSummary> tracers;  // per tracer id: colour and counts
  double chroma_noise = 0.0;           // EstimateChromaNoise of the first frame
  std::vector<Detection> detections;   // by frame, then id
  std::vector<Sighting> sightings;     // by first frame, then id
  bool has_passes = false;             // wall camera + rpm + fill were given
  PassesSummary passes;                // all tracers' passes (each keeps its id), by t_first
  TrackCounters counters;
  double seconds = 0.0;  // wall time of the run
};

struct TrackRunOptions {
  TrackerOptions tracker;
  std::optional<calibration::WallCamera> wall_camera;  // maps detections to (z, phi)
  // m; > 0 with the wall camera: a detection (the centroid of the bead's image) is moved to
  // the image of the bead's wall point, the centroid less the perspective offset of a disk of
  // this diameter on the curved wall (calibration WallDiskImageOffset), before it is mapped
  double bead_diameter = 0.0;
  std::optional<ComputePassesOptions> passes;  // needs the wall camera
  // Called every `progress_every` frames with (frames done, frame count hint or -1).
  std::function<void(std::int64_t, std::int64_t)> progress;
  std::int64_t progress_every = 300;
};

// The whole pipeline over a source: without given colours a first pass over auto_color_frames
// frames spread over the video finds them (FindTracerColors) and the source is rewound. Throws
// InputError on bad options, and on tracer colours too close to tell apart in this video.
TrackResult TrackVideo(VideoSource& source, const TrackRunOptions& options);

}  // namespace tumbler::imaging
