#include "tumbler/render/video.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "tumbler/core/atomic_file.h"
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

void WriteImage(const calibration::Raster& image, const std::string& file) {
  if (image.empty()) throw InputError(file + ": cannot write an empty image");
  const std::string ext = Lower(fs::path(file).extension().string());
  std::vector<std::uint8_t> buffer;
  bool ok;
  if (ext == ".jpg" || ext == ".jpeg") ok = cv::imencode(".jpg", AsMat(image), buffer, {cv::IMWRITE_JPEG_QUALITY, 95});
  else if (ext == ".png") ok = cv::imencode(".png", AsMat(image), buffer);
  else throw InputError(fmt::format("{}: expected an image name ending in .png or .jpg", file));
  if (!ok) throw InputError(file + ": image encoding failed");
  AtomicFile af(file);
  {
    std::ofstream f(af.temp_path(), std::ios::binary);
    if (!f) throw InputError(file + ": cannot write (folder missing or not writable?)");
    f.write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(buffer.size()));
    if (!f) throw InputError(file + ": write failed");
  }
  af.Commit();
}

struct VideoOutput::Impl {
  std::string target;
  int width = 0, height = 0;
  bool sequence = false;
  std::string codec;
  bool lossless = false;
  std::unique_ptr<AtomicFile> atomic;
  fs::path temp;  // the writer's temporary (with the extension FFmpeg needs)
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
  if (ext == ".mkv") codecs = {"FFV1"};
  else if (ext == ".avi") codecs = {"MJPG"};
  else if (ext == ".mp4") codecs = {"avc1", "mp4v"};
  else
    throw InputError(fmt::format("{}: expected a video name ending in .mkv (FFV1, lossless), .avi (MJPG) or "
                                 ".mp4 (H.264), or an image pattern like frames_%04d.png", target));
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) throw InputError(fmt::format("{}: folder {} does not exist", target, dir.string()));
  m.atomic = std::make_unique<AtomicFile>(target);
  m.temp = m.atomic->temp_path();
  m.temp += ext;  // FFmpeg picks the container from the name
  for (const std::string& c : codecs) {
    m.writer.open(m.temp.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]), fps,
                  cv::Size(width, height), true);
    if (m.writer.isOpened()) {
      m.codec = c;
      m.lossless = c == "FFV1";
      break;
    }
  }
  if (!m.writer.isOpened())
    throw InputError(fmt::format("{}: cannot open a video writer for {} (OpenCV's FFmpeg backend lacks the codec?)",
                                 target, fmt::join(codecs, "/")));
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
    WriteImage(frame, name);
  } else {
    m.writer.write(AsMat(frame));
  }
  ++m.frames;
}

void VideoOutput::Commit() {
  Impl& m = *impl_;
  if (m.sequence || m.committed) {
    m.committed = true;
    return;
  }
  m.writer.release();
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
