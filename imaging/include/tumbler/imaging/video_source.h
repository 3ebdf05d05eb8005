#pragma once
// Streaming frame input for the tracker: a video file OpenCV's FFmpeg backend reads (AVI, MKV,
// MP4; lossless FFV1/PNG or lossy MJPG/H.264...) or an image sequence, one frame in memory at a
// time (constant memory for hours of video).
//
// Image sequences: a printf pattern with one integer conversion ("frames/img_%04d.png"; the
// numbering starts at the first existing index in 0..1000 and stops at the first missing
// index after it) or a glob with '*' / '?' in the file name ("frames/*.png", sorted by name).
// A frame that fails to decode (a corrupt image file, a damaged video packet) is skipped with a
// warning and counted; the frame numbers of the frames after it are kept (frame = position in
// the sequence).
//
// Frames are 8-bit BGR (OpenCV order), row-major, pixel (x, y) at data[y * stride + 3 x].
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tumbler::imaging {

// A non-owning view of an 8-bit BGR image.
struct BgrView {
  int width = 0;
  int height = 0;
  std::size_t stride = 0;  // bytes per row
  const std::uint8_t* data = nullptr;
  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
};

struct VideoFrame {
  std::int64_t index = 0;  // frame number (0-based position in the video / sequence)
  BgrView image;           // valid until the next call to Next()
};

struct VideoSourceOptions {
  double fps_override = 0.0;          // > 0: use this frame rate (1/s) instead of the container's
  double sequence_fps = 30.0;         // frame rate of an image sequence (1/s) unless overridden
  int max_consecutive_failures = 25;  // a video stops after this many undecodable frames in a row
  bool IsValid(std::string* why) const;
};

class VideoSource {
 public:
  // Opens a video file or an image-sequence pattern. Throws InputError naming the input when it
  // cannot be opened (missing file, no matching image, unreadable container).
  explicit VideoSource(const std::string& input, const VideoSourceOptions& options = {});
  ~VideoSource();
  VideoSource(const VideoSource&) = delete;
  VideoSource& operator=(const VideoSource&) = delete;

  // Decodes the next readable frame; false at the end.
  bool Next(VideoFrame* frame);
  // Starts again at the first frame (the input is opened anew; counters and warnings reset).
  void Rewind();
  // Continues at frame `frame` (0-based; clamped at 0): exact for image sequences; for videos
  // FFmpeg's seek, which lands on the frame or near it in codecs with inter frames (the next
  // frame's `index` says where). False when the source cannot seek (then it stays where it was).
  bool Seek(std::int64_t frame);

  bool is_sequence() const;
  double fps() const;                     // frames per second
  std::int64_t frame_count_hint() const;  // container's frame count; -1 when unknown
  int width() const;
  int height() const;
  std::int64_t frames_read() const;                  // frames delivered so far
  std::int64_t decode_failures() const;              // frames skipped because they failed to decode
  const std::vector<std::string>& warnings() const;  // one line per skipped frame (capped)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// True if `input` looks like an image-sequence pattern (printf conversion or glob characters).
bool IsSequencePattern(const std::string& input);

}  // namespace tumbler::imaging
