#pragma once
// The band-edge rule shared by the gelatin section photos (imaging/src/section.cpp) and the
// simulated sections (sim/measure/src/section_cut.cpp), so both sides draw the band's edges the same way.
//
// On a 1-D profile f (a smoothed light fraction along one row of a yz section), searched over
// the index range [first, last]:
//   level = max f (the first maximum, at index `peak`); no band when level < min_level or
//           no sample is > 0;
//   walking out from the peak while f >= level / 2 gives a (left) and b (right), the first
//   samples below half the level; when a walk reaches the end of the range still at or above
//   half the level the band runs into the range's end (found = false, level_ok = true);
//   left  = a + (h - f[a]) / (f[a+1] - f[a])          (linear interpolation, h = level / 2)
//   right = (b - 1) + (f[b-1] - h) / (f[b-1] - f[b])
// in fractional indices of f. Arithmetic is done in T (float for the imaging rows), exactly as
// imaging/src/section.cpp did before the rule moved here.
#include <span>

namespace tumbler::core {

struct HalfLevelEdges {
  bool level_ok = false;  // some sample > 0 and level >= min_level
  bool found = false;     // level_ok and both half-level crossings inside [first, last]
  int peak = -1;          // index of the first maximum (-1 when no sample > 0)
  double level = 0.0;     // the maximum
  int left_index = 0;     // a: first index left of the peak below half the level
  int right_index = 0;    // b: first index right of the peak below half the level
  double left = 0.0;      // fractional index of the left crossing
  double right = 0.0;     // fractional index of the right crossing
};

template <typename T>
HalfLevelEdges FindHalfLevelEdges(std::span<const T> f, int first, int last, double min_level) {
  HalfLevelEdges e;
  if (first < 0 || last >= static_cast<int>(f.size()) || last < first) return e;
  int xm = -1;
  T level = 0;
  for (int x = first; x <= last; ++x) {
    if (f[x] > level) {
      level = f[x];
      xm = x;
    }
  }
  e.peak = xm;
  e.level = level;
  if (xm < 0 || level < min_level) return e;
  e.level_ok = true;
  const T h = static_cast<T>(0.5) * level;
  int a = xm;
  while (a > first && f[a] >= h) --a;
  int b = xm;
  while (b < last && f[b] >= h) ++b;
  e.left_index = a;
  e.right_index = b;
  if (f[a] >= h || f[b] >= h) return e;  // runs into the end of the range
  e.found = true;
  e.left = a + (h - f[a]) / (f[a + 1] - f[a]);
  e.right = (b - 1) + (f[b - 1] - h) / (f[b - 1] - f[b]);
  return e;
}

}  // namespace tumbler::core
