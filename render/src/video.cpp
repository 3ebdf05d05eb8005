#include "tumbler/render/video.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sys/statvfs.h>

#include "tumbler/core/atomic_file.h"
#include "tumbler/core/captured_stderr.h"
#include "tumbler/core/cleanup.h"
#include "tumbler/core/error.h"

namespace tumbler::render {

namespace fs = std::filesystem;

namespace {
std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
bool IsPattern(const std::string& s) { return s.find('%') != std::string::npos; }

cv::Mat AsMat(const calibration::Raster& r) {
  return cv::Mat(r.height, r.width, CV_8UC(r.channels), const_cast<std::uint8_t*>(r.data.data()));
}
}  // namespace

std::string EncodeImage(const calibration::Raster& image, const std::string& file) {
  if (image.empty()) throw InputError(file + ": cannot write an empty image");
  const std::string ext = Lower(fs::path(file).extension().string());
  std::vector<std::uint8_t> buffer;
  bool ok;
  if (ext == ".jpg" || ext == ".jpeg")
    ok = cv::imencode(".jpg", AsMat(image), buffer, {cv::IMWRITE_JPEG_QUALITY, 95});
  else if (ext == ".png")
    ok = cv::imencode(".png", AsMat(image), buffer);
  else
    throw InputError(fmt::format("{}: expected an image name ending in .png or .jpg", file));
  if (!ok) throw InputError(file + ": image encoding failed");
  return std::string(reinterpret_cast<const char*>(buffer.data()), buffer.size());
}

void WriteImage(const calibration::Raster& image, const std::string& file) {
  WriteFileAtomically(file, EncodeImage(image, file));
}

struct VideoOutput::Impl {
  std::string target;
  int width = 0, height = 0;
  bool sequence = false;
  std::string codec;
  bool lossless = false;
  std::unique_ptr<AtomicFile> atomic;
  fs::path temp;               // the writer's temporary (with the extension FFmpeg needs)
  ScopedTemporary temp_guard;  // removed if a signal stops the command
  OutputBatch sequence_files;  // an image sequence: every frame, renamed by Commit()
  cv::VideoWriter writer;
  std::int64_t frames = 0;
  bool committed = false;
  ~Impl() {
    if (writer.isOpened()) writer.release();
    if (!committed && !temp.empty()) {
      std::error_code ec;
      fs::remove(temp, ec);
    }
  }
};

VideoOutput::VideoOutput(const std::string& target, double fps, int width, int height)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.target = target;
  m.width = width;
  m.height = height;
  if (!(fps > 0)) throw InputError(fmt::format("{}: frame rate must be > 0 frames/s", target));
  if (IsPattern(target)) {
    const std::string ext = Lower(fs::path(target).extension().string());
    if (ext != ".png" && ext != ".jpg" && ext != ".jpeg")
      throw InputError(fmt::format("{}: an image-sequence pattern must end in .png or .jpg", target));
    char probe[4096];
    std::snprintf(probe, sizeof probe, target.c_str(), 0);
    if (std::string(probe) == target)
      throw InputError(fmt::format("{}: expected one integer conversion such as %04d", target));
    m.sequence = true;
    m.codec = ext == ".png" ? "png" : "jpg";
    m.lossless = ext == ".png";
    return;
  }
  const fs::path p(target);
  const std::string ext = Lower(p.extension().string());
  std::vector<std::string> codecs;
  if (ext == ".mkv")
    codecs = {"FFV1"};
  else if (ext == ".avi")
    codecs = {"MJPG"};
  else if (ext == ".mp4")
    codecs = {"avc1", "mp4v"};
  else
    throw InputError(
        fmt::format("{}: expected a video name ending in .mkv (FFV1, lossless), .avi (MJPG) or "
                    ".mp4 (H.264), or an image pattern like frames_%04d.png",
                    target));
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) throw InputError(fmt::format("{}: folder {} does not exist", target, dir.string()));
  m.atomic = std::make_unique<AtomicFile>(target);
  m.temp = m.atomic->temp_path();
  m.temp += ext;  // FFmpeg picks the container from the name
  m.temp_guard = ScopedTemporary(m.temp);
  std::string ffmpeg_text;
  for (const std::string& c : codecs) {
    CapturedStderr captured;  // FFmpeg and OpenCV say why a codec is missing on stderr themselves
    try {
      m.writer.open(m.temp.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]), fps,
                    cv::Size(width, height), true);
    } catch (const cv::Exception& e) {
      ffmpeg_text += e.err;
    }
    const std::string t = captured.Text();
    if (!t.empty()) ffmpeg_text += (ffmpeg_text.empty() ? "" : "; ") + t;
    if (m.writer.isOpened()) {
      m.codec = c;
      m.lossless = c == "FFV1";
      break;
    }
  }
  if (!m.writer.isOpened())
    throw InputError(fmt::format("{}: cannot open a video writer for {} (OpenCV's FFmpeg backend lacks the codec?{})",
                                 target, fmt::join(codecs, "/"), ffmpeg_text.empty() ? "" : " " + ffmpeg_text));
}

VideoOutput::~VideoOutput() = default;

void VideoOutput::Write(const calibration::Raster& frame) {
  Impl& m = *impl_;
  if (frame.width != m.width || frame.height != m.height || frame.channels != 3)
    throw InputError(fmt::format("{}: frame {} is {}x{}x{}, expected {}x{} BGR", m.target, m.frames, frame.width,
                                 frame.height, frame.channels, m.width, m.height));
  if (m.sequence) {
    char name[4096];
    std::snprintf(name, sizeof name, m.target.c_str(), static_cast<int>(m.frames));
    m.sequence_files.Add(name, EncodeImage(frame, name));
  } else {
    CapturedStderr captured;  // an encoder error would print its own line
    m.writer.write(AsMat(frame));
  }
  ++m.frames;
}

void VideoOutput::Commit() {
  Impl& m = *impl_;
  if (m.committed) return;
  if (m.sequence) {
    m.sequence_files.Commit();
    m.committed = true;
    return;
  }
  {
    CapturedStderr captured;
    m.writer.release();
  }
  // OpenCV's writer reports no write error (a full disk leaves a short or empty file): the file
  // is read back, and every frame must be there.
  std::int64_t readable = 0;
  {
    CapturedStderr captured;
    cv::VideoCapture check;
    try {
      if (check.open(m.temp.string(), cv::CAP_FFMPEG))
        while (readable <= m.frames && check.grab()) ++readable;
    } catch (const cv::Exception&) {
    }
  }
  if (readable != m.frames) {
    struct statvfs sv {};
    const bool full =
        ::statvfs(m.temp.parent_path().empty() ? "." : m.temp.parent_path().c_str(), &sv) == 0 && sv.f_bavail == 0;
    throw InputError(fmt::format("{}: cannot finish writing ({}; {} of {} frames readable)", m.target,
                                 full ? "No space left on device" : "the video writer failed", readable, m.frames));
  }
  std::error_code ec;
  fs::rename(m.temp, m.atomic->temp_path(), ec);
  if (ec) throw InputError(fmt::format("{}: cannot finish the video: {}", m.target, ec.message()));
  m.temp.clear();
  m.atomic->Commit();
  m.committed = true;
}

std::int64_t VideoOutput::frames() const { return impl_->frames; }
const std::string& VideoOutput::codec() const { return impl_->codec; }
bool VideoOutput::lossless() const { return impl_->lossless; }

}  // namespace tumbler::render
