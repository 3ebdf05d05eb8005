#include "tumbler/imaging/video_source.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <regex>

#include <fmt/format.h>
#include <fnmatch.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "tumbler/calibration/image_file.h"
#include "tumbler/core/captured_stderr.h"
#include "tumbler/core/error.h"

namespace tumbler::imaging {

namespace fs = std::filesystem;

namespace {
const std::regex& PrintfPattern() {
  static const std::regex re("%0?[0-9]*d");
  return re;
}
constexpr std::size_t kMaxWarnings = 100;
}  // namespace

bool IsSequencePattern(const std::string& input) {
  const std::string name = fs::path(input).filename().string();
  return std::regex_search(name, PrintfPattern()) || name.find_first_of("*?[") != std::string::npos;
}

bool VideoSourceOptions::IsValid(std::string* why) const {
  if (!(fps_override >= 0) || !std::isfinite(fps_override)) {
    if (why) *why = "--fps: expected a frame rate >= 0 (1/s; 0 = from the video)";
    return false;
  }
  if (!(sequence_fps > 0)) {
    if (why) *why = "sequence fps must be > 0 (1/s)";
    return false;
  }
  if (max_consecutive_failures < 1) {
    if (why) *why = "max_consecutive_failures must be >= 1";
    return false;
  }
  return true;
}

struct VideoSource::Impl {
  std::string input;
  VideoSourceOptions options;
  bool sequence = false;
  // Video.
  cv::VideoCapture cap;
  // Sequence: either a printf pattern (next index) or a sorted list of names.
  std::string pattern;
  std::int64_t next_index = 0;   // printf: file index; list: position in files
  std::int64_t first_index = 0;  // printf: the index of frame 0
  std::vector<std::string> files;
  bool use_list = false;

  cv::Mat frame;
  calibration::Raster raster;  // sequence: the pixels `frame` points into
  std::int64_t position = 0;   // frame number of the next frame to read
  std::int64_t frames_read = 0;
  std::int64_t failures = 0;
  std::int64_t count_hint = -1;
  double fps = 0;
  int width = 0, height = 0;
  std::vector<std::string> warnings;

  void Warn(const std::string& w) {
    if (warnings.size() < kMaxWarnings) warnings.push_back(w);
  }

  std::string Format(std::int64_t i) const {
    char buf[4096];
    std::snprintf(buf, sizeof buf, pattern.c_str(), static_cast<int>(i));
    return buf;
  }

  void OpenSequence() {
    const fs::path p(input);
    const std::string name = p.filename().string();
    if (std::regex_search(name, PrintfPattern())) {
      // Keep one conversion; escape other '%' for snprintf.
      std::smatch m;
      std::regex_search(name, m, PrintfPattern());
      std::string esc_pre, esc_post;
      for (char c : std::string(m.prefix())) esc_pre += (c == '%') ? std::string("%%") : std::string(1, c);
      for (char c : std::string(m.suffix())) esc_post += (c == '%') ? std::string("%%") : std::string(1, c);
      pattern = (p.parent_path() / (esc_pre + m.str() + esc_post)).string();
      const std::string digits = m.str().substr(1, m.str().size() - 2);
      if (!digits.empty() && (digits.size() > 2 || std::stoi(digits) > 20))
        throw InputError(
            fmt::format("{}: the image number {} is wider than 20 digits (expected e.g. %04d)", input, m.str()));
      next_index = -1;
      for (int i = 0; i <= 1000; ++i) {
        std::error_code exists_ec;
        if (fs::exists(Format(i), exists_ec)) {
          next_index = i;
          break;
        }
      }
      if (next_index < 0) throw InputError(input + ": no image of the sequence exists (tried indices 0..1000)");
      first_index = next_index;
      count_hint = -1;
    } else {
      use_list = true;
      const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
      std::error_code ec;
      if (!fs::is_directory(dir, ec)) throw InputError(input + ": folder " + dir.string() + " does not exist");
      for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string n = e.path().filename().string();
        if (e.is_regular_file() && fnmatch(name.c_str(), n.c_str(), 0) == 0) files.push_back(e.path().string());
      }
      std::sort(files.begin(), files.end());
      if (files.empty()) throw InputError(input + ": no file matches the pattern");
      count_hint = static_cast<std::int64_t>(files.size());
    }
    fps = options.fps_override > 0 ? options.fps_override : options.sequence_fps;
  }

  void OpenVideo() {
    std::error_code ec;
    if (!fs::exists(input, ec)) throw InputError(input + ": no such video file");
    if (fs::is_directory(input, ec))
      throw InputError(input + ": is a folder (expected a video file or an image pattern)");
    if (!fs::is_regular_file(input, ec))
      throw InputError(input + ": not a regular file (a FIFO or device?); expected a video file");
    CheckImagePixels(input);  // one image given as the video: its header's size, before FFmpeg decodes it
    bool opened = false;
    std::string ffmpeg_text;
    {
      CapturedStderr captured;  // FFmpeg prints its own errors ("moov atom not found")
      try {
        opened = cap.open(input, cv::CAP_FFMPEG) && cap.isOpened();
      } catch (const cv::Exception& e) {
        opened = false;
        ffmpeg_text = e.err;
      }
      const std::string t = captured.Text();
      if (!t.empty()) ffmpeg_text = ffmpeg_text.empty() ? t : ffmpeg_text + "; " + t;
    }
    if (!opened)
      throw InputError(input + ": cannot open as a video (expected a container FFmpeg reads: AVI, MKV, MP4, ...)" +
                       (ffmpeg_text.empty() ? std::string() : " (FFmpeg: " + ffmpeg_text + ")"));
    const double f = cap.get(cv::CAP_PROP_FPS);
    fps = options.fps_override > 0 ? options.fps_override : (f > 0 && std::isfinite(f) ? f : 30.0);
    const double n = cap.get(cv::CAP_PROP_FRAME_COUNT);
    count_hint = n > 0 && std::isfinite(n) ? static_cast<std::int64_t>(n) : -1;
    width = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH));
    height = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT));
  }

  // Accepts a decoded image as the next frame; false if unusable.
  bool Accept(const cv::Mat& m, const std::string& what) {
    if (m.empty()) {
      ++failures;
      Warn(fmt::format("{}: frame {} failed to decode, skipped", what, position));
      return false;
    }
    if (m.type() != CV_8UC3) {
      ++failures;
      Warn(fmt::format("{}: frame {} is not 8-bit colour, skipped", what, position));
      return false;
    }
    if (width == 0 && height == 0) {
      width = m.cols;
      height = m.rows;
    } else if (m.cols != width || m.rows != height) {
      ++failures;
      Warn(
          fmt::format("{}: frame {} is {}x{}, expected {}x{}; skipped", what, position, m.cols, m.rows, width, height));
      return false;
    }
    return true;
  }

  bool NextSequence() {
    for (;;) {
      std::string file;
      if (use_list) {
        if (next_index >= static_cast<std::int64_t>(files.size())) return false;
        file = files[static_cast<std::size_t>(next_index)];
      } else {
        file = Format(next_index);
        std::error_code ec;
        if (!fs::exists(file, ec)) return false;
      }
      ++next_index;
      CheckImagePixels(file);  // an over-large frame is refused, not skipped
      cv::Mat m;
      try {
        raster = calibration::ReadImage(file, calibration::ImageMode::kColor);
        m = cv::Mat(raster.height, raster.width, CV_8UC3, raster.data.data());
      } catch (const InputError& e) {
        ++failures;
        Warn(std::string(e.what()) + "; frame " + std::to_string(position) + " skipped");
        ++position;
        continue;
      }
      const bool ok = Accept(m, file);
      const std::int64_t here = position++;
      if (!ok) continue;
      frame = m;
      (void)here;
      return true;
    }
  }

  bool NextVideo() {
    int consecutive = 0;
    for (;;) {
      bool got = false;
      std::string ffmpeg_text;
      {
        CapturedStderr captured;  // FFmpeg's own decoder messages
        try {
          got = cap.read(frame);
        } catch (const cv::Exception& e) {
          got = false;
          ffmpeg_text = e.err;
        }
        if (!got) ffmpeg_text += captured.Text();
      }
      if (got) {
        const bool ok = Accept(frame, input);
        ++position;
        if (ok) return true;
        if (++consecutive >= options.max_consecutive_failures) return false;
        continue;
      }
      // End of stream, or a frame the decoder refused: only the latter when the container
      // says more frames follow.
      if (count_hint < 0 || position >= count_hint - 1) return false;
      ++failures;
      Warn(fmt::format("{}: frame {} failed to decode, skipped{}", input, position,
                       ffmpeg_text.empty() ? "" : " (FFmpeg: " + ffmpeg_text + ")"));
      ++position;
      if (++consecutive >= options.max_consecutive_failures) return false;
    }
  }
};

VideoSource::VideoSource(const std::string& input, const VideoSourceOptions& options)
    : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  impl_->input = input;
  impl_->options = options;
  impl_->sequence = IsSequencePattern(input);
  if (impl_->sequence) {
    impl_->OpenSequence();
  } else {
    impl_->OpenVideo();
  }
}

VideoSource::~VideoSource() = default;

void VideoSource::Rewind() {
  auto fresh = std::make_unique<Impl>();
  fresh->input = impl_->input;
  fresh->options = impl_->options;
  fresh->sequence = impl_->sequence;
  impl_ = std::move(fresh);
  if (impl_->sequence) {
    impl_->OpenSequence();
  } else {
    impl_->OpenVideo();
  }
}

bool VideoSource::Seek(std::int64_t frame) {
  Impl& m = *impl_;
  frame = std::max<std::int64_t>(frame, 0);
  if (m.sequence) {
    m.next_index = m.use_list ? frame : m.first_index + frame;
    m.position = frame;
    return true;
  }
  bool ok = false;
  {
    CapturedStderr captured;  // FFmpeg's seek messages
    try {
      ok = m.cap.set(cv::CAP_PROP_POS_FRAMES, static_cast<double>(frame));
    } catch (const cv::Exception&) {
      ok = false;
    }
  }
  if (!ok) return false;
  const double at = m.cap.get(cv::CAP_PROP_POS_FRAMES);
  m.position = at >= 0 && std::isfinite(at) ? static_cast<std::int64_t>(std::llround(at)) : frame;
  return true;
}

bool VideoSource::Next(VideoFrame* out) {
  const bool ok = impl_->sequence ? impl_->NextSequence() : impl_->NextVideo();
  if (!ok) return false;
  const cv::Mat& m = impl_->frame;
  out->index = impl_->position - 1;
  out->image.width = m.cols;
  out->image.height = m.rows;
  out->image.stride = m.step[0];
  out->image.data = m.data;
  ++impl_->frames_read;
  return true;
}

bool VideoSource::is_sequence() const { return impl_->sequence; }
double VideoSource::fps() const { return impl_->fps; }
std::int64_t VideoSource::frame_count_hint() const { return impl_->count_hint; }
int VideoSource::width() const { return impl_->width; }
int VideoSource::height() const { return impl_->height; }
std::int64_t VideoSource::frames_read() const { return impl_->frames_read; }
std::int64_t VideoSource::decode_failures() const { return impl_->failures; }
const std::vector<std::string>& VideoSource::warnings() const { return impl_->warnings; }

}  // namespace tumbler::imaging
