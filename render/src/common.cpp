// Palette, effects, tile bins and the 8-bit finish shared by the three views.
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.h"
#include "tumbler/core/species.h"

namespace tumbler::render {

Bgr Palette::ColorOf(int species) const {
  switch (species) {
    case kSpeciesDark:
      return dark;
    case kSpeciesLight:
      return light;
    case kSpeciesTracer:
      return TracerColor(0);
    default:
      return IsWallSpecies(species) ? wall_bead : dark;
  }
}

bool Effects::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(vignetting >= 0 && vignetting < 1)) return fail("vignetting: expected a fraction in [0, 1)");
  // A Gaussian kernel is ~6 sigma wide: a sigma of 1e6 px would take hours on any image.
  if (!(blur_px >= 0 && blur_px <= 100)) return fail("blur: expected a Gaussian sigma in [0, 100] px");
  if (!(noise_sigma >= 0) || !std::isfinite(noise_sigma))
    return fail("noise: expected a sigma >= 0 (8-bit grey levels)");
  return true;
}

Bgr Palette::TracerColor(int k) const {
  if (k >= 0 && k < static_cast<int>(tracers.size())) return tracers[static_cast<std::size_t>(k)];
  const std::vector<Bgr>& d = DefaultTracerColors();
  return d[static_cast<std::size_t>(std::max(0, k)) % d.size()];
}

const std::vector<Bgr>& DefaultTracerColors() {
  static const std::vector<Bgr> colors = {
      {45, 55, 215},   // red
      {60, 170, 40},   // green
      {215, 90, 40},   // blue
      {40, 200, 215},  // yellow
      {190, 50, 200},  // magenta
      {205, 190, 40},  // cyan
      {30, 130, 235},  // orange
      {200, 50, 120},  // violet
  };
  return colors;
}

std::vector<std::int64_t> FindTracers(const Frame& frame) {
  std::vector<std::int64_t> out;
  for (std::size_t i = 0; i < frame.species.size(); ++i)
    if (frame.species[i] == kSpeciesTracer) out.push_back(static_cast<std::int64_t>(i));
  return out;
}

std::int64_t FindTracer(const Frame& frame) {
  for (std::size_t i = 0; i < frame.species.size(); ++i)
    if (frame.species[i] == kSpeciesTracer) return static_cast<std::int64_t>(i);
  return -1;
}

namespace internal {

void TileBins::Build(int width, int height, const std::vector<std::array<double, 4>>& boxes) {
  tiles_x = (width + tile - 1) / tile;
  tiles_y = (height + tile - 1) / tile;
  const int nt = tiles_x * tiles_y;
  start.assign(nt + 1, 0);
  auto range = [&](const std::array<double, 4>& b, int* tx0, int* ty0, int* tx1, int* ty1) {
    if (!(b[2] >= 0 && b[3] >= 0 && b[0] <= width - 1 && b[1] <= height - 1)) return false;
    *tx0 = std::max(0, static_cast<int>(std::floor(b[0]))) / tile;
    *ty0 = std::max(0, static_cast<int>(std::floor(b[1]))) / tile;
    *tx1 = std::min(width - 1, static_cast<int>(std::ceil(b[2]))) / tile;
    *ty1 = std::min(height - 1, static_cast<int>(std::ceil(b[3]))) / tile;
    return true;
  };
  int tx0, ty0, tx1, ty1;
  for (const auto& b : boxes) {
    if (!range(b, &tx0, &ty0, &tx1, &ty1)) continue;
    for (int ty = ty0; ty <= ty1; ++ty)
      for (int tx = tx0; tx <= tx1; ++tx) ++start[ty * tiles_x + tx + 1];
  }
  for (int i = 0; i < nt; ++i) start[i + 1] += start[i];
  items.assign(start[nt], 0);
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    if (!range(boxes[k], &tx0, &ty0, &tx1, &ty1)) continue;
    for (int ty = ty0; ty <= ty1; ++ty)
      for (int tx = tx0; tx <= tx1; ++tx) items[fill[ty * tiles_x + tx]++] = static_cast<int>(k);
  }
}

calibration::Raster Finish(Canvas& canvas, const Effects& e, std::int64_t frame_index) {
  cv::Mat m(canvas.height, canvas.width, CV_32FC3, canvas.data.data());
  if (e.vignetting > 0) {
    const double cx = 0.5 * (canvas.width - 1), cy = 0.5 * (canvas.height - 1);
    const double r2c = cx * cx + cy * cy;
    for (int y = 0; y < canvas.height; ++y) {
      float* row = m.ptr<float>(y);
      for (int x = 0; x < canvas.width; ++x) {
        const float f = static_cast<float>(1.0 - e.vignetting * ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / r2c);
        row[3 * x] *= f;
        row[3 * x + 1] *= f;
        row[3 * x + 2] *= f;
      }
    }
  }
  if (e.blur_px > 0) cv::GaussianBlur(m, m, cv::Size(0, 0), e.blur_px, e.blur_px, cv::BORDER_REFLECT);
  if (e.noise_sigma > 0) {
    cv::Mat n(m.size(), CV_32FC3);
    cv::RNG rng(static_cast<std::uint64_t>(e.seed) * 1000003ull + static_cast<std::uint64_t>(frame_index) + 1);
    rng.fill(n, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(e.noise_sigma));
    m += n;
  }
  calibration::Raster r;
  r.width = canvas.width;
  r.height = canvas.height;
  r.channels = 3;
  r.data.resize(static_cast<std::size_t>(r.width) * r.height * 3);
  cv::Mat out(r.height, r.width, CV_8UC3, r.data.data());
  m.convertTo(out, CV_8UC3);  // rounds and saturates
  return r;
}

std::string CheckImageAndShell(int width, int height, double inner_radius, double thickness) {
  if (width < 16 || height < 16 || width > 20000 || height > 20000)
    return fmt::format("image size: expected 16..20000 px per side, got {}x{}", width, height);
  if (!(inner_radius > 0) || !std::isfinite(inner_radius)) return "inner radius: expected > 0 (m)";
  if (!(thickness >= 0) || !std::isfinite(thickness)) return "shell thickness: expected >= 0 (m)";
  return {};
}

}  // namespace internal
}  // namespace tumbler::render
