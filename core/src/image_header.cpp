// Image headers (image_header.h): the PNG IHDR chunk, the first JPEG start-of-frame marker, the
// BMP info header.
#include "tumbler/core/image_header.h"

#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "tumbler/core/error.h"

namespace tumbler {
namespace {

std::uint32_t Be32(const unsigned char* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | p[3];
}
std::uint32_t Le32(const unsigned char* p) {
  return (std::uint32_t(p[3]) << 24) | (std::uint32_t(p[2]) << 16) | (std::uint32_t(p[1]) << 8) | p[0];
}

// JPEG: the first start-of-frame marker's height and width.
std::optional<ImageSize> JpegSize(std::ifstream& in) {
  in.seekg(2);
  for (int segments = 0; segments < 10000; ++segments) {
    int c = in.get();
    while (c == 0xff) c = in.get();  // fill bytes
    if (c == EOF) return std::nullopt;
    const int marker = c;
    if (marker == 0xd8 || marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) continue;  // no length
    unsigned char len[2];
    if (!in.read(reinterpret_cast<char*>(len), 2)) return std::nullopt;
    const int length = (len[0] << 8) | len[1];
    if (length < 2) return std::nullopt;
    const bool sof = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (sof) {
      unsigned char h[5];
      if (!in.read(reinterpret_cast<char*>(h), 5)) return std::nullopt;
      return ImageSize{(h[3] << 8) | h[4], (h[1] << 8) | h[2], "JPEG"};
    }
    in.seekg(length - 2, std::ios::cur);
  }
  return std::nullopt;
}

}  // namespace

std::optional<ImageSize> ReadImageSize(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char h[26] = {};
  if (!in.read(reinterpret_cast<char*>(h), 26)) in.clear();
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(h, kPng, 8) == 0 && std::memcmp(h + 12, "IHDR", 4) == 0)
    return ImageSize{Be32(h + 16), Be32(h + 20), "PNG"};
  if (h[0] == 0xff && h[1] == 0xd8) return JpegSize(in);
  if (h[0] == 'B' && h[1] == 'M') {
    const std::int64_t w = static_cast<std::int32_t>(Le32(h + 18));
    const std::int64_t hh = static_cast<std::int32_t>(Le32(h + 22));
    return ImageSize{w < 0 ? -w : w, hh < 0 ? -hh : hh, "BMP"};
  }
  return std::nullopt;
}

void CheckImagePixels(const std::filesystem::path& file) {
  const std::optional<ImageSize> size = ReadImageSize(file);
  if (!size) return;
  const double pixels = static_cast<double>(size->width) * static_cast<double>(size->height);
  if (pixels > static_cast<double>(kMaxImagePixels))
    throw InputError(
        fmt::format("{}: the {} header declares {} x {} = {:.4g} million pixels (about {:.3g} GB "
                    "decoded); images of at most {} million pixels are read",
                    file.string(), size->format, size->width, size->height, pixels / 1e6, 3.0 * pixels / 1e9,
                    kMaxImagePixels / 1000000));
}

}  // namespace tumbler
