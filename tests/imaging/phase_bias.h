#pragma once
// Test support: the localisation error of the tracker against a bead's GEOMETRIC centre as a
// function of the sub-pixel phase (used by tests/imaging/subpixel_test.cpp and
// bench/track_accuracy.cpp). kBins x kBins beads of radius 7 px (14 px across), the phase
// (i + 0.5) / kBins in x and (j + 0.5) / kBins in y, each alone on a 64 x 64 frame of the
// synthetic wall (synthetic_wall_video.h: the grey packing behind it shifts with the frame).
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "synthetic_wall_video.h"
#include "tumbler/imaging/tracker.h"

namespace tumbler::testing {

struct PhaseStats {
  int found = 0, total = 0;
  double rms = 0;         // per axis, px
  double worst_bias = 0;  // largest |mean error| over the x phase bins (x error) and y phase bins (y error), px
  double max_error = 0;   // largest |error| on one axis, px
};

inline PhaseStats MeasurePhaseBias(imaging::LocalizeMethod m, const SyntheticWallOptions& base, unsigned seed,
                                   int bins = 10) {
  SyntheticWallOptions so = base;
  so.width = 64;
  so.height = 64;
  imaging::TrackerOptions to;
  to.tracer_colors = {{210, 50, 40}};
  to.localize.method = m;
  to.localize.half_window = 0;
  to.min_radius = 3.0;
  imaging::Tracker tracker(to);
  std::mt19937 rng(seed);
  PhaseStats st;
  std::vector<double> bx(bins, 0), by(bins, 0);
  std::vector<int> nx(bins, 0), ny(bins, 0);
  double se = 0;
  for (int i = 0; i < bins; ++i)
    for (int j = 0; j < bins; ++j) {
      SyntheticTracer t;
      t.radius = 7.0;
      t.bgr = cv::Vec3d(40, 50, 210);
      t.x = 31 + (i + 0.5) / bins;
      t.y = 32 + (j + 0.5) / bins;
      const cv::Mat img = RenderWallFrame(so, 7 * i + 3 * j, {t}, &rng);
      const auto d = tracker.Detect(0, {img.cols, img.rows, img.step[0], img.data});
      ++st.total;
      if (d.size() != 1) continue;
      ++st.found;
      const double ex = d[0].x - t.x, ey = d[0].y - t.y;
      se += ex * ex + ey * ey;
      st.max_error = std::max({st.max_error, std::abs(ex), std::abs(ey)});
      bx[i] += ex;
      ++nx[i];
      by[j] += ey;
      ++ny[j];
    }
  st.rms = st.found ? std::sqrt(se / (2.0 * st.found)) : NAN;
  for (int k = 0; k < bins; ++k) {
    if (nx[k]) st.worst_bias = std::max(st.worst_bias, std::abs(bx[k] / nx[k]));
    if (ny[k]) st.worst_bias = std::max(st.worst_bias, std::abs(by[k] / ny[k]));
  }
  return st;
}

// Shaded beads (0.55 + 0.45 cos) of radius 7 px with a specular highlight (0.6 of the way to
// white, 0.35 radii up-left), supersampled 6 x 6.
inline SyntheticWallOptions ShadedBeadsWithHighlight() {
  SyntheticWallOptions so;
  so.bead_radius = 7.0;
  so.supersample = 6;
  so.highlight = 0.6;
  return so;
}

}  // namespace tumbler::testing
