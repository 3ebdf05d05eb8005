#pragma once
// Writing rendered frames: a video file or an image sequence, atomically (nothing half-written:
// frames go to a temporary beside the target, renamed onto it by Commit(); destroyed without
// Commit(), the temporary is removed).
//
// The container/codec follow the target's extension:
//   .mkv  FFV1 (lossless)            .avi  MJPG (high-quality JPEG frames)
//   .mp4  H.264 ('avc1', falls back to 'mp4v' when libx264 is missing; lossy 4:2:0)
//   a printf pattern with one integer conversion ("frames/img_%04d.png"): one PNG (or .jpg)
//   per frame, numbered from 0; they all appear at Commit() (or, after an error, none).
// Commit() reads the video back and throws InputError unless every frame is there (OpenCV's
// writer reports no write error: a full disk would leave a short file).
#include <cstdint>
#include <memory>
#include <string>

#include "tumbler/calibration/raster.h"

namespace tumbler::render {

class VideoOutput {
 public:
  // Throws InputError naming the target (unknown extension, folder missing, codec unavailable).
  VideoOutput(const std::string& target, double fps, int width, int height);
  ~VideoOutput();
  VideoOutput(const VideoOutput&) = delete;
  VideoOutput& operator=(const VideoOutput&) = delete;

  void Write(const calibration::Raster& frame);  // BGR, the size given at construction
  void Commit();
  std::int64_t frames() const;
  const std::string& codec() const;  // "FFV1", "MJPG", "avc1", "mp4v", "png", "jpg"
  bool lossless() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes one image (PNG, or JPEG for .jpg/.jpeg at quality 95) atomically. Throws InputError.
void WriteImage(const calibration::Raster& image, const std::string& file);
// The bytes WriteImage writes (the format from the extension of `file`).
std::string EncodeImage(const calibration::Raster& image, const std::string& file);

}  // namespace tumbler::render
