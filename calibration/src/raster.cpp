#include "tumbler/calibration/raster.h"

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"

namespace tumbler::calibration {

Raster ReadRaster(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) throw InputError(file.string() + ": no such image file");
  const cv::Mat m = cv::imread(file.string(), cv::IMREAD_COLOR);
  if (m.empty()) throw InputError(file.string() + ": cannot decode image (expected PNG, JPEG, TIFF, ...)");
  Raster r;
  r.width = m.cols;
  r.height = m.rows;
  r.channels = 3;
  r.data.resize(static_cast<size_t>(m.cols) * m.rows * 3);
  for (int y = 0; y < m.rows; ++y)
    std::copy(m.ptr<std::uint8_t>(y), m.ptr<std::uint8_t>(y) + m.cols * 3, r.row(y));
  return r;
}

void WritePng(const Raster& image, const std::filesystem::path& file) {
  if (image.empty() || (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * image.channels)
    throw InputError(file.string() + ": cannot write an empty or malformed image");
  const cv::Mat m(image.height, image.width, CV_8UC(image.channels),
                  const_cast<std::uint8_t*>(image.data.data()));
  std::vector<std::uint8_t> buffer;
  if (!cv::imencode(".png", m, buffer)) throw InputError(file.string() + ": PNG encoding failed");
  AtomicFile af(file);
  {
    std::ofstream f(af.temp_path(), std::ios::binary);
    if (!f) throw InputError(file.string() + ": cannot write (folder missing or not writable?)");
    f.write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(buffer.size()));
    if (!f) throw InputError(file.string() + ": write failed");
  }
  af.Commit();
}

}  // namespace tumbler::calibration
