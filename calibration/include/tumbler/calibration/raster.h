#pragma once
// A plain 8-bit image for the public APIs of calibration/ and imaging/ (no OpenCV in public
// headers). Pixels row-major, channels interleaved in OpenCV's order (BGR for colour).
// Pixel convention (OpenCV): x to the right, y down, the centre of the top-left pixel at (0, 0).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace tumbler::calibration {

struct Raster {
  int width = 0;                   // px
  int height = 0;                  // px
  int channels = 0;                // 1 (grey) or 3 (BGR)
  std::vector<std::uint8_t> data;  // (height x width x channels)

  bool empty() const { return width == 0 || height == 0; }
  std::uint8_t* row(int y) { return data.data() + static_cast<size_t>(y) * width * channels; }
  const std::uint8_t* row(int y) const { return data.data() + static_cast<size_t>(y) * width * channels; }
};

// Reads an image file as BGR (any format OpenCV reads). Throws InputError naming the file.
Raster ReadRaster(const std::filesystem::path& file);
// Encodes as PNG (grey or BGR) and writes atomically (AtomicFile). Throws InputError.
void WritePng(const Raster& image, const std::filesystem::path& file);
// The PNG bytes WritePng writes (`file` names the image in an InputError).
std::string EncodePng(const Raster& image, const std::filesystem::path& file);

}  // namespace tumbler::calibration
