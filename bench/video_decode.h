#pragma once
// The decode-only baseline of the tracking benches: CPU seconds to read every frame of a video
// through imaging::VideoSource and touch it (the cost tracking is compared against).
#include <cstdint>
#include <cstdio>
#include <string>

#include "cpu_clock.h"
#include "tumbler/imaging/video_source.h"

namespace tumbler::bench {

inline double DecodeOnlySeconds(const std::string& file, std::int64_t* frames) {
  imaging::VideoSource src(file);
  imaging::VideoFrame f;
  const double a = CpuSeconds();
  std::int64_t k = 0;
  std::uint64_t sink = 0;
  while (src.Next(&f)) {
    sink += f.image.data[0];
    ++k;
  }
  const double s = CpuSeconds() - a;
  if (sink == 1234567) std::printf(" ");  // keeps the reads from being optimised away
  *frames = k;
  return s;
}

}  // namespace tumbler::bench
