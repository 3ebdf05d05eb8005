#include "tumbler/calibration/raster.h"

#include <cstring>
#include <fstream>
#include <optional>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "tumbler/calibration/image_file.h"
#include "tumbler/core/atomic_file.h"
#include "tumbler/core/captured_stderr.h"
#include "tumbler/core/error.h"
#include "tumbler/core/input_file.h"

namespace tumbler::calibration {

namespace {

namespace fs = std::filesystem;

}  // namespace

Raster ReadImage(const std::filesystem::path& file, ImageMode mode) {
  const std::string name = file.string();
  CheckInputFile(file, "an image file (PNG, JPEG, ...)");
  CheckImagePixels(file);  // from the header, before decoding
  cv::Mat m;
  std::string library_text, exception_text;
  {
    CapturedStderr captured;  // libpng / libjpeg print their own errors
    try {
      m = cv::imread(name, mode == ImageMode::kGrey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
      exception_text = e.err;
    }
    library_text = captured.Text();
  }
  if (m.empty()) {
    std::string why;
    for (const std::string& t : {library_text, exception_text})
      if (!t.empty()) why += (why.empty() ? "" : "; ") + t;
    throw InputError(fmt::format("{}: cannot decode the image{} (expected PNG, JPEG, TIFF, ...)", name,
                                 why.empty() ? "" : " (" + why + ")"));
  }
  Raster r;
  r.width = m.cols;
  r.height = m.rows;
  r.channels = m.channels();
  r.data.resize(static_cast<size_t>(m.cols) * m.rows * r.channels);
  for (int y = 0; y < m.rows; ++y)
    std::copy(m.ptr<std::uint8_t>(y), m.ptr<std::uint8_t>(y) + m.cols * r.channels, r.row(y));
  return r;
}

Raster ReadRaster(const std::filesystem::path& file) { return ReadImage(file, ImageMode::kColor); }

std::string EncodePng(const Raster& image, const std::filesystem::path& file) {
  if (image.empty() || (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * image.channels)
    throw InputError(file.string() + ": cannot write an empty or malformed image");
  const cv::Mat m(image.height, image.width, CV_8UC(image.channels), const_cast<std::uint8_t*>(image.data.data()));
  std::vector<std::uint8_t> buffer;
  if (!cv::imencode(".png", m, buffer)) throw InputError(file.string() + ": PNG encoding failed");
  return std::string(reinterpret_cast<const char*>(buffer.data()), buffer.size());
}

void WritePng(const Raster& image, const std::filesystem::path& file) {
  WriteFileAtomically(file, EncodePng(image, file));
}

}  // namespace tumbler::calibration
