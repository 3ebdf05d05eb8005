#pragma once
// Reading image files, the one way every command does it (ReadRaster, the chessboard views,
// image sequences): before decoding, the file must be a regular file and its header must
// declare at most kMaxImagePixels pixels (core/image_header.h); decoding failures and what the
// codec libraries print themselves (libpng, libjpeg) become one InputError line naming the file.
#include <filesystem>

#include "tumbler/calibration/raster.h"
#include "tumbler/core/image_header.h"

namespace tumbler::calibration {

enum class ImageMode { kColor, kGrey };  // BGR, 3 channels / grey, 1 channel

// Reads and decodes `file`. Throws InputError: not a regular file, a header over the pixel
// limit, or not decodable (with the codec's own message).
Raster ReadImage(const std::filesystem::path& file, ImageMode mode);

}  // namespace tumbler::calibration
