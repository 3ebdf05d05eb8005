#pragma once
// What an image file declares, read from its header without decoding (PNG, JPEG, BMP), and the
// one pixel limit of every command that reads images (band, section, calibrate, track's image
// sequences, compare's section photos): a small file that declares a 20000 x 20000 image is
// refused with the estimate instead of taking gigabytes to decode.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace tumbler {

// 100 million pixels: 300 MB decoded as BGR; a 12000 x 8000 photo fits.
inline constexpr std::int64_t kMaxImagePixels = 100'000'000;

struct ImageSize {
  std::int64_t width = 0, height = 0;  // px, as the header declares them
  std::string format;                  // "PNG", "JPEG", "BMP"
};

// The size a PNG, JPEG or BMP header declares; nullopt for other formats (or no header found).
std::optional<ImageSize> ReadImageSize(const std::filesystem::path& file);

// Throws InputError "<file>: the PNG header declares W x H = N million pixels (about G GB
// decoded); images of at most 100 million pixels are read" when the header declares more.
void CheckImagePixels(const std::filesystem::path& file);

}  // namespace tumbler
