#pragma once
// A fixed pseudo-random number in [0, 1) for a pair of integers (a splitmix-style mix): the same
// value on every run and machine, for synthetic images whose every bead keeps its own shade
// (tests/imaging/synthetic_wall_video.h, bench/make_wall_video.cpp).
#include <cstdint>

namespace tumbler {

inline double Hash01(std::int64_t i, std::int64_t j) {
  std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                    (static_cast<std::uint64_t>(j) + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<double>(h % 1000003) / 1000003.0;
}

}  // namespace tumbler
